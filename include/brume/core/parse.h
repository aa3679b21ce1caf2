// Parsing of the small textual values used on the command line ("1,2,3", "1280x720").
#pragma once
#include <array>
#include <string>
#include <vector>

namespace brume {

// Each throws UsageError naming `what` (the option) when the text is not a valid value.
double parseNumber(const std::string& text, const std::string& what);
long parseInteger(const std::string& text, const std::string& what, long lo, long hi);
std::vector<double> parseList(const std::string& text, const std::string& what);
std::array<double, 3> parseVec3(const std::string& text, const std::string& what);
// "R,G,B" or one number meaning grey.
std::array<double, 3> parseColor(const std::string& text, const std::string& what);
std::array<int, 2> parseResolution(const std::string& text, const std::string& what);

} // namespace brume
