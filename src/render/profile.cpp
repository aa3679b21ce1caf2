#include "brume/render/profile.h"
#include "brume/render/integrator.h"
#include "cell_math.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace brume {
namespace {

struct ProfileVisitor {
    const CellRay& r;
    RayProfile& profile;
    double stopAt;
    double sum = 0.0, stoppedAt = std::numeric_limits<double>::infinity();
    bool constant(double t0, double t1, float v)
    {
        profile.addConstant(t0, t1, v);
        sum += double(v) * (t1 - t0);
        return keepGoing(t1);
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        profile.addCell(t0, t1, ijk, c, r);
        sum += cellIntegral(r, t0, t1, ijk, c);
        return keepGoing(t1);
    }
    bool keepGoing(double t1)
    {
        if (sum < stopAt) return true;
        stoppedAt = t1;
        return false;
    }
};

} // namespace

double recordProfile(const Volume& vol, Filter filter, const CellRay& r, double stopAt, double tmin, double tmax,
                     RayProfile& profile, WalkCounters& counters)
{
    profile.clear();
    ProfileVisitor vis{r, profile, stopAt};
    TreeWalker<ProfileVisitor> walker(vol.tree, filter == Filter::Trilinear, vis, counters);
    walker.walk(r, tmin, tmax);
    return vis.stoppedAt;
}

void RayProfile::add(const Seg& s)
{
    mSegs.push_back(s);
    if (mSegs.size() > 1) mSegs.back().before = mSegs[mSegs.size() - 2].before + mSegs[mSegs.size() - 2].total;
}

void RayProfile::addConstant(double t0, double t1, float v)
{
    Seg s{t0, t1, 0.0, double(v) * (t1 - t0), true, v, {}, {}};
    add(s);
}

void RayProfile::addCell(double t0, double t1, const Coord& ijk, const float* c, const CellRay& r)
{
    Seg s{t0, t1, 0.0, 0.0, false, 0.f, ijk, {}};
    std::copy(c, c + 8, s.c);
    s.total = cellIntegral(r, t0, t1, ijk, c);
    add(s);
}

const RayProfile::Seg* RayProfile::segmentBefore(double t, size_t& cursor) const
{
    // Segments are in order and do not overlap.
    if (mSegs.empty()) return nullptr;
    size_t i = std::min(cursor, mSegs.size() - 1);
    while (i + 1 < mSegs.size() && mSegs[i + 1].t0 <= t) ++i;
    while (i > 0 && mSegs[i].t0 > t) --i;
    cursor = i;
    return mSegs[i].t0 <= t ? &mSegs[i] : nullptr;
}

double RayProfile::to(double t, const CellRay& r, size_t& cursor) const
{
    const Seg* s = segmentBefore(t, cursor);
    if (!s) return 0.0;
    if (t >= s->t1) return s->before + s->total;
    return s->before + (s->constant ? double(s->v) * (t - s->t0) : cellIntegral(r, s->t0, t, s->ijk, s->c));
}

double RayProfile::value(double t, const CellRay& r, size_t& cursor) const
{
    const Seg* s = segmentBefore(t, cursor);
    if (!s || t > s->t1) return 0.0;
    if (s->constant) return s->v;
    return lerp3(s->c, r.o + t * r.d - glm::dvec3(s->ijk.x, s->ijk.y, s->ijk.z));
}

double RayProfile::valueIn(double t, double inside, const CellRay& r, size_t& cursor) const
{
    const Seg* s = segmentBefore(inside, cursor);
    if (!s || !(inside < s->t1)) return 0.0;
    if (s->constant) return s->v;
    return lerp3(s->c, r.o + t * r.d - glm::dvec3(s->ijk.x, s->ijk.y, s->ijk.z));
}

bool RayProfile::covers(double t, size_t& cursor) const
{
    const Seg* s = segmentBefore(t, cursor);
    return s && t < s->t1;
}

bool RayProfile::constantAt(double t, size_t& cursor) const
{
    const Seg* s = segmentBefore(t, cursor);
    return s && t < s->t1 && s->constant;
}

void RayProfile::crossings(const std::vector<double>& knots, const CellRay& r, std::vector<double>& out) const
{
    for (const Seg& s : mSegs) {
        if (s.constant) continue;
        const CellCubic cubic(s.c, r.o - glm::dvec3(s.ijk.x, s.ijk.y, s.ijk.z), r.d, s.t0, s.t1);
        double cuts[4];
        const int n = monotonePieces(cubic, cuts);
        // On each monotone piece, each knot strictly between its end values is crossed once.
        for (int p = 0; p + 1 < n; ++p) {
            const double u0 = cuts[p], u1 = cuts[p + 1];
            const double g0 = cubic.at(u0), g1 = cubic.at(u1);
            for (double k : knots) {
                if (!((k > g0 && k < g1) || (k < g0 && k > g1))) continue;
                const double u = crossingIn(cubic, u0, u1, g0, g1, k);
                out.push_back(s.t0 + u);
            }
        }
    }
}

void RayProfile::boundaries(std::vector<double>& out) const
{
    for (const Seg& s : mSegs) {
        out.push_back(s.t0);
        out.push_back(s.t1);
    }
}

} // namespace brume
