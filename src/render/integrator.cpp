#include "brume/render/integrator.h"

#include <cmath>

namespace brume {
namespace {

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

// Composites one segment whose density integral is `rhoInt` onto the running result. exp(-tau) is taken as
// 1 + expm1(-tau), one transcendental per channel, and channels with the same sigma_a share it.
inline void composite(RayResult& res, const MediumCoeffs& m, double rhoInt)
{
    double e1[3];
    e1[0] = std::expm1(-m.sigmaA[0] * rhoInt);
    e1[1] = m.sigmaA[1] == m.sigmaA[0] ? e1[0] : std::expm1(-m.sigmaA[1] * rhoInt);
    e1[2] = m.sigmaA[2] == m.sigmaA[0] ? e1[0] : m.sigmaA[2] == m.sigmaA[1] ? e1[1] : std::expm1(-m.sigmaA[2] * rhoInt);
    for (int c = 0; c < 3; ++c) {
        double seg = m.sigmaA[c] > 0.0 ? m.emission[c] / m.sigmaA[c] * -e1[c] : m.emission[c] * rhoInt;
        res.L[c] += res.T[c] * seg;
        res.T[c] *= 1.0 + e1[c];
    }
}

inline double maxOf(const glm::dvec3& v) { return std::max(v.x, std::max(v.y, v.z)); }

struct ExactVisitor {
    const CellRay& r;
    const MediumCoeffs& m;
    double threshold;
    RayResult res;
    bool constant(double t0, double t1, float v)
    {
        composite(res, m, double(v) * (t1 - t0));
        return maxOf(res.T) >= threshold;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        composite(res, m, cellIntegral(r, t0, t1, ijk, c));
        return maxOf(res.T) >= threshold;
    }
};

struct IntegralVisitor {
    const CellRay& r;
    double sum = 0.0;
    bool constant(double t0, double t1, float v)
    {
        sum += double(v) * (t1 - t0);
        return true;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        sum += cellIntegral(r, t0, t1, ijk, c);
        return true;
    }
};

// The classic fixed-step march: samples at t = tOrigin + (k + jitter) h, each standing for a step of length h.
// It takes its samples inside the segments the traversal hands out, which is the same as marching the whole
// ray (a sample anywhere else has density 0) without paying for empty space.
struct MarchVisitor {
    const CellRay& r;
    const MediumCoeffs& m;
    double threshold;
    double h, jitter, tOrigin;
    RayResult res;
    WalkCounters& counters;

    template <class Density>
    bool run(double t0, double t1, Density&& rho)
    {
        double k = std::ceil((t0 - tOrigin) / h - jitter);
        double t = tOrigin + (k + jitter) * h;
        if (t < t0) t = tOrigin + (++k + jitter) * h;
        for (; t < t1; t = tOrigin + (++k + jitter) * h) {
            ++counters.samples;
            composite(res, m, rho(t) * h);
            if (maxOf(res.T) < threshold) return false;
        }
        return true;
    }
    bool constant(double t0, double t1, float v)
    {
        return run(t0, t1, [&](double) { return double(v); });
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
        return run(t0, t1, [&](double t) { return lerp3(c, base + t * r.d); });
    }
};

} // namespace

CellRay toCellRay(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d)
{
    CellRay r;
    double shift = filter == Filter::Nearest ? 0.5 : 0.0;
    r.o = glm::dvec3(vol.indexFromWorld * glm::dvec4(o, 1.0)) + shift;
    r.d = glm::dvec3(vol.indexFromWorld * glm::dvec4(d, 0.0));
    return r;
}

RayResult integrateExact(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, WalkCounters& counters)
{
    CellRay r = toCellRay(vol, filter, o, d);
    bool tri = filter == Filter::Trilinear;
    ExactVisitor vis{r, m, threshold, {}};
    TreeWalker<ExactVisitor> walker(vol.tree, tri, vis, counters);
    walker.walk(r, tmin, tmax);
    return vis.res;
}

double densityIntegral(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, double tmin,
                       double tmax, WalkCounters* counters)
{
    CellRay r = toCellRay(vol, filter, o, d);
    bool tri = filter == Filter::Trilinear;
    IntegralVisitor vis{r};
    WalkCounters local;
    TreeWalker<IntegralVisitor> walker(vol.tree, tri, vis, counters ? *counters : local);
    walker.walk(r, tmin, tmax);
    return vis.sum;
}

RayResult integrateMarch(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, double stepVoxels,
                         double jitter, WalkCounters& counters)
{
    CellRay r = toCellRay(vol, filter, o, d);
    bool tri = filter == Filter::Trilinear;
    MarchVisitor vis{r, m, threshold, stepVoxels / glm::length(r.d), jitter, tmin, {}, counters};
    TreeWalker<MarchVisitor> walker(vol.tree, tri, vis, counters);
    walker.walk(r, tmin, tmax);
    return vis.res;
}

} // namespace brume
