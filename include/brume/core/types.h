// Small value types shared by every module: integer coordinates and value ranges.
#pragma once
#include <algorithm>
#include <cstdint>

namespace brume {

struct Coord {
    int32_t x = 0, y = 0, z = 0;
    constexpr Coord() = default;
    constexpr Coord(int32_t x_, int32_t y_, int32_t z_) : x(x_), y(y_), z(z_) {}
    constexpr int32_t operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    int32_t& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr bool operator==(const Coord& o) const { return x == o.x && y == o.y && z == o.z; }
    constexpr bool operator!=(const Coord& o) const { return !(*this == o); }
    constexpr Coord operator+(const Coord& o) const { return {x + o.x, y + o.y, z + o.z}; }
};

// Closed range [lo, hi] of density values; empty when lo > hi.
struct Range {
    float lo = 0.f, hi = 0.f;
    static constexpr Range empty() { return {3.4e38f, -3.4e38f}; }
    void extend(float v) { lo = std::min(lo, v); hi = std::max(hi, v); }
    void extend(const Range& r) { lo = std::min(lo, r.lo); hi = std::max(hi, r.hi); }
    bool isConstant() const { return lo == hi; }
};

} // namespace brume
