// Private to src/render: the trilinear density in one dual cell and its exact integral along a ray.
#pragma once
#include "brume/core/types.h"
#include "brume/traverse/hdda.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

namespace brume {

// The fixed-step march's sample points in [t0, t1): t = origin + (k + jitter) h for whole k, the first at
// or after t0 (the rounding of the first guess corrected), each handed to f; f returns false to stop, and
// then so does this. Every stepped kernel (march, march shadows, motion, layers, the stepped isosurface
// search) takes its steps here, so that each samples the points the others would.
template <class F>
inline bool forEachStep(double t0, double t1, double origin, double h, double jitter, F&& f)
{
    // From origin 0 without adding it: the compiler may not fold 0 + x (-0 + 0 is +0), and t's values are
    // the same either way.
    const bool zero = origin == 0.0;
    auto at = [&](double k) { return zero ? (k + jitter) * h : origin + (k + jitter) * h; };
    double k = std::ceil((t0 - origin) / h - jitter);
    double t = at(k);
    if (t < t0) t = at(++k);
    for (; t < t1; t = at(++k))
        if (!f(t)) return false;
    return true;
}

// Trilinear interpolation of corners c (index dx*4 + dy*2 + dz) at local position u in [0, 1]^3.
inline double lerp3(const float* c, const glm::dvec3& u)
{
    double c00 = c[0] + (c[1] - c[0]) * u.z, c01 = c[2] + (c[3] - c[2]) * u.z;
    double c10 = c[4] + (c[5] - c[4]) * u.z, c11 = c[6] + (c[7] - c[6]) * u.z;
    double c0 = c00 + (c01 - c00) * u.y, c1 = c10 + (c11 - c10) * u.y;
    return c0 + (c1 - c0) * u.x;
}

// The trilinear value along a ray through one cell, f(u) for u = t - t0 in [0, len], as the cubic
// f0 + d1 u + d2 u (u - h) + d3 u (u - h) (u - 2h), h = len / 3 (Newton's form through four samples).
struct CellCubic {
    double len = 0, h = 0, f0 = 0, d1 = 0, d2 = 0, d3 = 0;
    CellCubic(const float* c, const glm::dvec3& base, const glm::dvec3& d, double t0, double t1) : len(t1 - t0), h(len / 3.0)
    {
        auto f = [&](double u) { return lerp3(c, base + (t0 + u) * d); };
        const double f1 = f(h), f2 = f(2.0 * h), f3 = f(len);
        f0 = f(0.0);
        d1 = (f1 - f0) / h;
        d2 = (f2 - 2.0 * f1 + f0) / (2.0 * h * h);
        d3 = (f3 - 3.0 * f2 + 3.0 * f1 - f0) / (6.0 * h * h * h);
    }
    double at(double u) const { return f0 + d1 * u + d2 * u * (u - h) + d3 * u * (u - h) * (u - 2.0 * h); }
    // f'(u) = A u^2 + B u + C.
    double A() const { return 3.0 * d3; }
    double B() const { return 2.0 * d2 - 6.0 * d3 * h; }
    double C() const { return d1 - d2 * h + 2.0 * d3 * h * h; }
    double slope(double u) const { return (A() * u + B()) * u + C(); }
    // The u in (0, len) where f' = 0, in order; returns how many (0 to 2).
    int critical(double out[2]) const
    {
        const double a = A(), b = B(), c = C();
        int n = 0;
        if (a != 0.0) {
            const double disc = b * b - 4.0 * a * c;
            if (disc > 0.0) {
                const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
                double r1 = q / a, r2 = q != 0.0 ? c / q : r1;
                if (r1 > r2) std::swap(r1, r2);
                if (r1 > 0.0 && r1 < len) out[n++] = r1;
                if (r2 > 0.0 && r2 < len && r2 != r1) out[n++] = r2;
            }
        } else if (b != 0.0) {
            const double r1 = -c / b;
            if (r1 > 0.0 && r1 < len) out[n++] = r1;
        }
        return n;
    }
};

// The exact gradient of the trilinear interpolant of corners c (index dx*4 + dy*2 + dz) at local u, in
// index units: each partial derivative is the bilinear blend of the corner differences along it.
template <class T>
inline glm::dvec3 lerp3Gradient(const T* c, const glm::dvec3& u)
{
    auto bilerp = [](double a, double b, double cc, double d, double s, double t) {
        return (1 - s) * ((1 - t) * a + t * b) + s * ((1 - t) * cc + t * d);
    };
    return {bilerp(double(c[4]) - c[0], double(c[5]) - c[1], double(c[6]) - c[2], double(c[7]) - c[3], u.y, u.z),
            bilerp(double(c[2]) - c[0], double(c[3]) - c[1], double(c[6]) - c[4], double(c[7]) - c[5], u.x, u.z),
            bilerp(double(c[1]) - c[0], double(c[3]) - c[2], double(c[5]) - c[4], double(c[7]) - c[6], u.x, u.y)};
}

// The u in [u0, u1] where the cubic, monotone there with values g0 at u0 and g1 at u1, equals k (k strictly
// between g0 and g1): Newton kept inside the bracket, bisection where a step would leave it, to 1e-14 of
// the cell's crossing.
inline double crossingIn(const CellCubic& cubic, double u0, double u1, double g0, double g1, double k)
{
    double lo = u0, hi = u1, u = u0 + (u1 - u0) * (k - g0) / (g1 - g0);
    const bool rising = g1 > g0;
    for (int it = 0; it < 64 && hi - lo > 1e-14 * cubic.len; ++it) {
        const double fu = cubic.at(u) - k;
        if (fu == 0.0) break;
        ((fu < 0.0) == rising ? lo : hi) = u;
        const double slope = cubic.slope(u);
        const double next = slope != 0.0 ? u - fu / slope : 0.5 * (lo + hi);
        const double moved = next > lo && next < hi ? next : 0.5 * (lo + hi);
        const bool done = std::abs(moved - u) <= 1e-14 * cubic.len;
        u = moved;
        if (done) break;
    }
    return u;
}

// The cubic's monotone pieces on [0, len]: cuts[0] = 0 < ... < cuts[n - 1] = len; returns n (2 to 4).
inline int monotonePieces(const CellCubic& cubic, double cuts[4])
{
    double inner[2];
    const int m = cubic.critical(inner);
    int n = 0;
    cuts[n++] = 0.0;
    for (int q = 0; q < m; ++q) cuts[n++] = inner[q];
    cuts[n++] = cubic.len;
    return n;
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


} // namespace brume
