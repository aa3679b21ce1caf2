// The options that say how an input file is read, shared by render, info and convert.
#pragma once
#include "brume/volume/input.h"

#include <string>
#include <vector>

namespace brume {

// The help lines for these options.
extern const char* kInputOptionsHelp;

// When args[i] is one of these options ("--name value" or "--name=value"), reads it (and its value) into
// `in`, advances i past it and returns true. Throws UsageError for a bad value.
bool parseInputOption(const std::vector<std::string>& args, size_t& i, InputOptions& in);

} // namespace brume
