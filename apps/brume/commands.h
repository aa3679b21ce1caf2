// The subcommands of the brume program. Each returns the exit status; errors are thrown to main.
#pragma once
#include <string>
#include <vector>

namespace brume {

int renderCommand(const std::vector<std::string>& args);
int infoCommand(const std::vector<std::string>& args);
int benchCommand(const std::vector<std::string>& args);
int convertCommand(const std::vector<std::string>& args);
int sliceCommand(const std::vector<std::string>& args);
int mergeCommand(const std::vector<std::string>& args);
int farmCommand(const std::vector<std::string>& args);

} // namespace brume
