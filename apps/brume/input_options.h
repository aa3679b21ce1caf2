// The options that say how an input file is read, shared by info, convert and slice (render declares
// them with the rest of the scene's knobs).
#pragma once
#include "brume/volume/input.h"

#include <CLI/CLI.hpp>

namespace brume {

// Declares them on `app` (the knobs of a volume's "read", scene/knobs.h), setting `in` as they are parsed.
void addInputOptions(CLI::App& app, InputOptions& in);

} // namespace brume
