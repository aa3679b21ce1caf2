// Private to src/render: the trilinear density in one dual cell and its exact integral along a ray.
#pragma once
#include "brume/core/types.h"
#include "brume/traverse/hdda.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

namespace brume {

// Trilinear interpolation of corners c (index dx*4 + dy*2 + dz) at local position u in [0, 1]^3.
inline double lerp3(const float* c, const glm::dvec3& u)
{
    double c00 = c[0] + (c[1] - c[0]) * u.z, c01 = c[2] + (c[3] - c[2]) * u.z;
    double c10 = c[4] + (c[5] - c[4]) * u.z, c11 = c[6] + (c[7] - c[6]) * u.z;
    double c0 = c00 + (c01 - c00) * u.y, c1 = c10 + (c11 - c10) * u.y;
    return c0 + (c1 - c0) * u.x;
}

// Integral of the density over one cell crossing [t0, t1]. Along a ray the trilinear density is a cubic in t,
// so Simpson's rule is exact.
inline double cellIntegral(const CellRay& r, double t0, double t1, const Coord& ijk, const float* c)
{
    glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
    double tm = 0.5 * (t0 + t1);
    double f0 = lerp3(c, base + t0 * r.d), fm = lerp3(c, base + tm * r.d), f1 = lerp3(c, base + t1 * r.d);
    return (t1 - t0) * (f0 + 4.0 * fm + f1) / 6.0;
}

// Cuts [t0, t1] into the fewest equal pieces of at most one cell (cellsPerT cells per unit of t) and, for
// each piece [a, b], calls node(a, b, t, w) at its two Gauss-Legendre nodes (weight w = (b - a) / 2) and
// then piece(a, b), which returns false to stop. 2-point Gauss-Legendre is exact for cubics.
template <class Node, class Piece>
inline bool gaussPieces(double t0, double t1, double cellsPerT, Node&& node, Piece&& piece)
{
    const double kNode = 0.5 / 1.7320508075688772;  // half of 1 / sqrt(3)
    int n = int(std::min(1e6, std::max(1.0, std::ceil((t1 - t0) * cellsPerT))));
    double h = (t1 - t0) / n;
    for (int i = 0; i < n; ++i) {
        double a = t0 + i * h, b = i + 1 == n ? t1 : t0 + (i + 1) * h;
        double mid = 0.5 * (a + b), off = kNode * (b - a);
        node(a, b, mid - off, 0.5 * (b - a));
        node(a, b, mid + off, 0.5 * (b - a));
        if (!piece(a, b)) return false;
    }
    return true;
}

} // namespace brume
