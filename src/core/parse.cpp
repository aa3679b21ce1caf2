#include "brume/core/parse.h"
#include "brume/core/error.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace brume {

double parseNumber(const std::string& text, const std::string& what)
{
    const char* s = text.c_str();
    char* end = nullptr;
    errno = 0;
    double v = std::strtod(s, &end);
    if (text.empty() || end != s + text.size() || errno == ERANGE || !std::isfinite(v))
        throw UsageError(what + ": '" + text + "' is not a finite number");
    return v;
}

long parseInteger(const std::string& text, const std::string& what, long lo, long hi)
{
    const char* s = text.c_str();
    char* end = nullptr;
    errno = 0;
    long v = std::strtol(s, &end, 10);
    if (text.empty() || end != s + text.size() || errno == ERANGE)
        throw UsageError(what + ": '" + text + "' is not an integer");
    if (v < lo || v > hi)
        throw UsageError(what + ": " + text + " is out of range [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
    return v;
}

std::vector<double> parseList(const std::string& text, const std::string& what)
{
    std::vector<double> out;
    size_t start = 0;
    while (true) {
        size_t comma = text.find(',', start);
        out.push_back(parseNumber(text.substr(start, comma - start), what));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

std::array<double, 3> parseVec3(const std::string& text, const std::string& what)
{
    auto v = parseList(text, what);
    if (v.size() != 3) throw UsageError(what + ": expected X,Y,Z, got '" + text + "'");
    return {v[0], v[1], v[2]};
}

std::array<double, 3> parseColor(const std::string& text, const std::string& what)
{
    auto v = parseList(text, what);
    if (v.size() == 1) return {v[0], v[0], v[0]};
    if (v.size() != 3) throw UsageError(what + ": expected R,G,B or one number, got '" + text + "'");
    return {v[0], v[1], v[2]};
}

std::array<int, 2> parseResolution(const std::string& text, const std::string& what)
{
    size_t x = text.find('x');
    if (x == std::string::npos) throw UsageError(what + ": expected WxH, got '" + text + "'");
    long w = parseInteger(text.substr(0, x), what, 1, 32768);
    long h = parseInteger(text.substr(x + 1), what, 1, 32768);
    return {int(w), int(h)};
}

} // namespace brume
