#include "brume/render/mip.h"
#include "brume/render/integrator.h"
#include "cell_math.h"

#include <algorithm>
#include <limits>

namespace brume {
namespace {

struct MaxVisitor {
    const CellRay& r;
    float ceiling;  // the grid's largest value: nothing can beat it
    double best = 0.0;
    bool skip(const Range& range) const { return double(range.hi) <= best; }
    bool constant(double, double, float v)
    {
        best = std::max(best, double(v));
        return best < ceiling;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        float hi = c[0];
        for (int k = 1; k < 8; ++k) hi = std::max(hi, c[k]);
        if (double(hi) <= best) return true;  // the cubic stays within its corners' range
        const CellCubic cubic(c, r.o - glm::dvec3(ijk.x, ijk.y, ijk.z), r.d, t0, t1);
        double inner[2];
        const int n = cubic.critical(inner);
        best = std::max(best, std::max(cubic.at(0.0), cubic.at(cubic.len)));
        for (int k = 0; k < n; ++k) best = std::max(best, cubic.at(inner[k]));
        return best < ceiling;
    }
};

} // namespace

double maximumAlong(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, TraversalCounters& counters)
{
    const CellRay r = toCellRay(vol, filter, o, d);
    MaxVisitor vis{r, vol.tree.valueRange().hi};
    TreeWalker<MaxVisitor> walker(vol.tree, filter == Filter::Trilinear, vis, counters);
    walker.walk(r, 0.0, std::numeric_limits<double>::infinity());
    return vis.best;
}

RayResult maximumIntensity(const Volume& vol, Filter filter, const MaximumMapping& map, const glm::dvec3& o, const glm::dvec3& d,
                           WalkCounters& counters)
{
    const double m = maximumAlong(vol, filter, o, d, counters);
    RayResult res;
    if (!(m > 0.0)) return res;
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
