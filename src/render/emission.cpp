#include "brume/render/emission.h"
#include "brume/render/blackbody.h"
#include "cell_math.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

namespace brume {
namespace {

struct EmissionVisitor {
    const EmissionGrid& eg;
    const CellRay& r;  // in the emission grid's cell space
    const glm::dvec3& sigmaT;
    const OpticalDepthProfile& profile;
    const CellRay& densityRay;
    double cellsPerT;
    WalkCounters& counters;
    glm::dvec3 L{0.0};

    glm::dvec3 emitted(double value) const
    {
        if (!eg.temperature) return eg.color * (eg.scale * value);
        return eg.color * blackbodyRgbFast(value * eg.scale + eg.offset);
    }

    template <class Value>
    void integrate(double t0, double t1, Value&& value)
    {
        auto node = [&](double, double, double tn, double w) {
            double v = value(tn);
            if (v <= 0.0) return;
            ++counters.emissionLookups;
            L += w * glm::exp(-sigmaT * profile.to(tn, densityRay)) * emitted(v);
        };
        gaussPieces(t0, t1, cellsPerT, node, [](double, double) { return true; });
    }
    bool constant(double t0, double t1, float v)
    {
        integrate(t0, t1, [&](double) { return double(v); });
        return true;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        glm::dvec3 base = r.o - glm::dvec3(ijk.x, ijk.y, ijk.z);
        integrate(t0, t1, [&](double t) { return lerp3(c, base + t * r.d); });
        return true;
    }
};

struct ProfileVisitor {
    const CellRay& r;
    OpticalDepthProfile& profile;
    double stopAt;
    double sum = 0.0;
    bool constant(double t0, double t1, float v)
    {
        profile.addConstant(t0, t1, v);
        sum += double(v) * (t1 - t0);
        return sum < stopAt;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        profile.addCell(t0, t1, ijk, c, r);
        sum += cellIntegral(r, t0, t1, ijk, c);
        return sum < stopAt;
    }
};

} // namespace

void recordProfile(const RayContext& ctx, const CellRay& r, OpticalDepthProfile& profile, WalkCounters& counters)
{
    profile.clear();
    double sigmaMin = std::min(ctx.m.sigmaT.x, std::min(ctx.m.sigmaT.y, ctx.m.sigmaT.z));
    double stopAt = ctx.threshold > 0.0 && sigmaMin > 0.0 ? -std::log(ctx.threshold) / sigmaMin
                                                            : std::numeric_limits<double>::infinity();
    ProfileVisitor vis{r, profile, stopAt};
    TreeWalker<ProfileVisitor> walker(ctx.vol->tree, ctx.filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, std::numeric_limits<double>::infinity());
}

void OpticalDepthProfile::add(const Seg& s)
{
    mSegs.push_back(s);
    if (mSegs.size() > 1) mSegs.back().before = mSegs[mSegs.size() - 2].before + mSegs[mSegs.size() - 2].total;
}

void OpticalDepthProfile::addConstant(double t0, double t1, float v)
{
    Seg s{t0, t1, 0.0, double(v) * (t1 - t0), true, v, {}, {}};
    add(s);
}

void OpticalDepthProfile::addCell(double t0, double t1, const Coord& ijk, const float* c, const CellRay& r)
{
    Seg s{t0, t1, 0.0, 0.0, false, 0.f, ijk, {}};
    std::copy(c, c + 8, s.c);
    s.total = cellIntegral(r, t0, t1, ijk, c);
    add(s);
}

double OpticalDepthProfile::to(double t, const CellRay& r) const
{
    // The last segment starting before t; segments are in order and do not overlap.
    auto it = std::upper_bound(mSegs.begin(), mSegs.end(), t, [](double v, const Seg& s) { return v < s.t0; });
    if (it == mSegs.begin()) return 0.0;
    const Seg& s = *(it - 1);
    if (t >= s.t1) return s.before + s.total;
    return s.before + (s.constant ? double(s.v) * (t - s.t0) : cellIntegral(r, s.t0, t, s.ijk, s.c));
}

double OpticalDepthProfile::density(double t, const CellRay& r) const
{
    auto it = std::upper_bound(mSegs.begin(), mSegs.end(), t, [](double v, const Seg& s) { return v < s.t0; });
    if (it == mSegs.begin()) return 0.0;
    const Seg& s = *(it - 1);
    if (t > s.t1) return 0.0;
    if (s.constant) return s.v;
    return lerp3(s.c, r.o + t * r.d - glm::dvec3(s.ijk.x, s.ijk.y, s.ijk.z));
}

void OpticalDepthProfile::boundaries(std::vector<double>& out) const
{
    for (const Seg& s : mSegs) {
        out.push_back(s.t0);
        out.push_back(s.t1);
    }
}

glm::dvec3 gridEmission(const EmissionGrid& eg, Filter filter, const glm::dvec3& sigmaT, const OpticalDepthProfile& profile,
                        const CellRay& densityRay, const glm::dvec3& o, const glm::dvec3& d, double tmax,
                        WalkCounters& counters)
{
    CellRay r = toCellRay(*eg.grid, filter, o, d);
    EmissionVisitor vis{eg, r, sigmaT, profile, densityRay, glm::length(r.d), counters};
    TreeWalker<EmissionVisitor> walker(eg.grid->tree, filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, tmax);
    return vis.L;
}

glm::dvec3 blackbodyRgbFast(double kelvin)
{
    // 10 K steps, linearly interpolated: the colour changes by under 0.1% between entries above 1000 K.
    static std::vector<glm::dvec3> table;
    static std::once_flag once;
    const int kSteps = 5000;
    const double kStep = 10.0;
    std::call_once(once, [&] {
        table.resize(kSteps + 1);
        for (int k = 0; k <= kSteps; ++k) table[size_t(k)] = blackbodyRgb(k * kStep);
    });
    if (!(kelvin > 0.0)) return glm::dvec3(0.0);
    double k = std::min(kelvin / kStep, double(kSteps));
    int i = std::min(int(k), kSteps - 1);
    double f = k - i;
    return table[size_t(i)] * (1.0 - f) + table[size_t(i) + 1] * f;
}

} // namespace brume
