// The options that say how an input file is read, shared by render, info and convert.
#pragma once
#include "brume/volume/input.h"

#include <CLI/CLI.hpp>

namespace brume {

// Declares them on `app`, reading into `in`; *given (when not null) becomes true once any is given.
void addInputOptions(CLI::App& app, InputOptions& in, bool* given = nullptr);

} // namespace brume
