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
inline double cellIntegral(const CellRay& r, bool trilinear, double t0, double t1, const Coord& ijk,
                           const float* c)
{
    if (!trilinear) return double(c[0]) * (t1 - t0);
    glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
    double tm = 0.5 * (t0 + t1);
    double f0 = lerp3(c, base + t0 * r.d), fm = lerp3(c, base + tm * r.d), f1 = lerp3(c, base + t1 * r.d);
    return (t1 - t0) * (f0 + 4.0 * fm + f1) / 6.0;
}

// Composites one segment whose density integral is `rhoInt` onto the running result.
inline void composite(RayResult& res, const MediumCoeffs& m, double rhoInt)
{
    for (int c = 0; c < 3; ++c) {
        double tau = m.sigmaA[c] * rhoInt;
        double seg = m.sigmaA[c] > 0.0 ? m.emission[c] / m.sigmaA[c] * -std::expm1(-tau) : m.emission[c] * rhoInt;
        res.L[c] += res.T[c] * seg;
        res.T[c] *= std::exp(-tau);
    }
}

inline double maxOf(const glm::dvec3& v) { return std::max(v.x, std::max(v.y, v.z)); }

struct ExactVisitor {
    const CellRay& r;
    bool trilinear;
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
        composite(res, m, cellIntegral(r, trilinear, t0, t1, ijk, c));
        return maxOf(res.T) >= threshold;
    }
};

struct IntegralVisitor {
    const CellRay& r;
    bool trilinear;
    double sum = 0.0;
    bool constant(double t0, double t1, float v)
    {
        sum += double(v) * (t1 - t0);
        return true;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        sum += cellIntegral(r, trilinear, t0, t1, ijk, c);
        return true;
    }
};

// Remembers the last leaf so that a march's neighbouring samples skip the root lookup.
class CachedAccess {
public:
    explicit CachedAccess(const DensityTree& t) : mTree(t) {}
    const LeafNode* leaf(const Coord& ijk)
    {
        Coord o{ijk.x & ~7, ijk.y & ~7, ijk.z & ~7};
        if (mValid && o == mOrigin) return mLeaf;
        mOrigin = o;
        mValid = true;
        mLeaf = mTree.leafAt(ijk);
        return mLeaf;
    }
    double sample(Filter filter, const glm::dvec3& q)
    {
        Coord i{int32_t(std::floor(q.x)), int32_t(std::floor(q.y)), int32_t(std::floor(q.z))};
        const LeafNode* l = leaf(i);
        if (filter == Filter::Nearest) return l ? l->at(i.x & 7, i.y & 7, i.z & 7) : mTree.valueAt(i);
        float c[8];
        for (int k = 0; k < 8; ++k) {
            int dx = k >> 2, dy = (k >> 1) & 1, dz = k & 1;
            c[k] = l ? l->at((i.x & 7) + dx, (i.y & 7) + dy, (i.z & 7) + dz)
                     : mTree.valueAt({i.x + dx, i.y + dy, i.z + dz});
        }
        return lerp3(c, q - glm::dvec3(i.x, i.y, i.z));
    }

private:
    const DensityTree& mTree;
    Coord mOrigin;
    bool mValid = false;
    const LeafNode* mLeaf = nullptr;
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
    ExactVisitor vis{r, tri, m, threshold, {}};
    TreeWalker<ExactVisitor> walker(vol.tree, tri, vis, counters);
    walker.walk(r, tmin, tmax);
    return vis.res;
}

double densityIntegral(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, double tmin,
                       double tmax, WalkCounters* counters)
{
    CellRay r = toCellRay(vol, filter, o, d);
    bool tri = filter == Filter::Trilinear;
    IntegralVisitor vis{r, tri};
    WalkCounters local;
    TreeWalker<IntegralVisitor> walker(vol.tree, tri, vis, counters ? *counters : local);
    walker.walk(r, tmin, tmax);
    return vis.sum;
}

double sampleDensity(const DensityTree& tree, Filter filter, const glm::dvec3& q)
{
    CachedAccess acc(tree);
    return acc.sample(filter, q);
}

RayResult integrateMarch(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, double stepVoxels,
                         double jitter, WalkCounters& counters)
{
    RayResult res;
    if (!vol.tree.hasDensity()) return res;
    CellRay r = toCellRay(vol, filter, o, d);
    const Coord& a = vol.tree.densityMin;
    const Coord& b = vol.tree.densityMax;
    double reach = filter == Filter::Trilinear ? 1.0 : 0.0;
    glm::dvec3 lo(a.x - reach, a.y - reach, a.z - reach), hi(b.x + 1.0, b.y + 1.0, b.z + 1.0);
    double ta = tmin, tb = tmax;
    if (!clipToBox(r, lo, hi, ta, tb)) return res;
    double h = stepVoxels / glm::length(r.d);  // world length of one step
    CachedAccess acc(vol.tree);
    for (double k = 0.0;; k += 1.0) {
        double t = ta + (k + jitter) * h;
        if (!(t < tb)) break;
        ++counters.cells;
        double rho = acc.sample(filter, r.o + t * r.d);
        if (rho <= 0.0) continue;
        composite(res, m, rho * h);
        if (maxOf(res.T) < threshold) break;
    }
    return res;
}

} // namespace brume
