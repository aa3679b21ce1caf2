// Command lines through CLI11: each option is declared once (name, value, help, default, what it sets), and
// --help is generated from the declarations.
#pragma once
#include "brume/scene/knobs.h"

#include <CLI/CLI.hpp>

#include <functional>

#include <string>
#include <vector>

namespace brume {

// A command's parser with brume's help layout.
void setUpCommand(CLI::App& app);
// Parses args (without the program and command names). Prints the help and returns false for -h/--help;
// any other parse error becomes UsageError("CMD: message").
bool parseCommand(CLI::App& app, const std::string& cmd, const std::vector<std::string>& args);

// Declares a knob's option (scene/knobs.h) on `app`: its names, value, help, group and default; `given`
// receives its values once parsed (each time it was given; none for a flag).
CLI::Option* addKnobOption(CLI::App& app, const Knob& knob, std::function<void(const std::vector<std::string>&)> given);

} // namespace brume
