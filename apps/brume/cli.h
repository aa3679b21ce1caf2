// Command lines through CLI11: each option is declared once (name, value, help, default, what it sets), and
// --help is generated from the declarations.
#pragma once
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace brume {

// A command's parser with brume's help layout.
void setUpCommand(CLI::App& app);
// Parses args (without the program and command names). Prints the help and returns false for -h/--help;
// any other parse error becomes UsageError("CMD: message").
bool parseCommand(CLI::App& app, const std::string& cmd, const std::vector<std::string>& args);

} // namespace brume
