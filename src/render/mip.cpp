#include "brume/render/mip.h"
#include "brume/render/integrator.h"
#include "cell_math.h"

#include <algorithm>
#include <limits>

namespace brume {
namespace {

struct ProjectVisitor {
    const CellRay& r;
    Blend blend;
    float ceiling;  // the grid's largest value: no maximum can beat it
    bool any = false;
    double best = 0.0;        // maximum or minimum so far
    double sum = 0.0, length = 0.0;  // average: the integral and the length of the data crossed

    bool skip(const Range& range) const
    {
        if (!any) return false;
        if (blend == Blend::Maximum) return double(range.hi) <= best;
        if (blend == Blend::Minimum) return double(range.lo) >= best;
        return false;
    }
    void take(double v)
    {
        best = !any ? v : blend == Blend::Maximum ? std::max(best, v) : std::min(best, v);
        any = true;
    }
    bool constant(double t0, double t1, float v)
    {
        if (blend == Blend::Average) {
            sum += double(v) * (t1 - t0);
            length += t1 - t0;
            any = true;
            return true;
        }
        take(v);
        return blend != Blend::Maximum || best < ceiling;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        if (blend == Blend::Average) {
            sum += cellIntegral(r, t0, t1, ijk, c);
            length += t1 - t0;
            any = true;
            return true;
        }
        float lo = c[0], hi = c[0];
        for (int k = 1; k < 8; ++k) {
            lo = std::min(lo, c[k]);
            hi = std::max(hi, c[k]);
        }
        // The cubic stays within its corners' range.
        if (any && (blend == Blend::Maximum ? double(hi) <= best : double(lo) >= best)) return true;
        const CellCubic cubic(c, r.o - glm::dvec3(ijk.x, ijk.y, ijk.z), r.d, t0, t1);
        double inner[2];
        const int n = cubic.critical(inner);
        take(cubic.at(0.0));
        take(cubic.at(cubic.len));
        for (int k = 0; k < n; ++k) take(cubic.at(inner[k]));
        return blend != Blend::Maximum || best < ceiling;
    }
};

} // namespace

bool projectAlong(const Volume& vol, Filter filter, Blend blend, const glm::dvec3& o, const glm::dvec3& d, double& value,
                  TraversalCounters& counters)
{
    const CellRay r = toCellRay(vol, filter, o, d);
    ProjectVisitor vis{r, blend, vol.tree.valueRange().hi};
    TreeWalker<ProjectVisitor> walker(vol.tree, filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, std::numeric_limits<double>::infinity());
    value = blend == Blend::Average ? (vis.length > 0.0 ? vis.sum / vis.length : 0.0) : vis.best;
    return vis.any;
}

RayResult projectRay(const Volume& vol, Filter filter, const ProjectionMapping& map, const glm::dvec3& o, const glm::dvec3& d,
                     WalkCounters& counters)
{
    double m = 0.0;
    RayResult res;
    if (!projectAlong(vol, filter, map.blend, o, d, m, counters)) return res;
    if (map.transfer) {
        const double a = std::clamp(map.transfer->opacity(m), 0.0, 1.0);
        res.L = map.transfer->color(m) * a;
        res.T = glm::dvec3(1.0 - a);
    } else {
        res.L = glm::dvec3(std::clamp(m * map.scale, 0.0, 1.0));  // opaque grey, as a radiograph
        res.T = glm::dvec3(0.0);
    }
    return res;
}

} // namespace brume
