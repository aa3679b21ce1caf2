#include "brume/render/motion.h"
#include "brume/render/phase.h"
#include "cell_math.h"
#include "composite.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace brume {

glm::dvec3 VelocityGrid::at(const glm::dvec3& world) const
{
    glm::dvec3 v(0.0);
    for (int k = 0; k < 6; ++k) {
        const Volume& g = *part[k];
        const glm::dvec3 q(g.indexFromWorld * glm::dvec4(world, 1.0));
        const double value = densityAtCell(g.tree, Filter::Trilinear, q);
        v[k % 3] += k < 3 ? value : -value;
    }
    return v;
}

double VelocityGrid::maxSpeed() const
{
    double s2 = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double m = std::max(double(part[k]->tree.valueRange().hi), double(part[k + 3]->tree.valueRange().hi));
        s2 += m * m;
    }
    return std::sqrt(s2);
}

RayResult marchMoving(const LayeredContext& lc, const std::vector<const VelocityGrid*>& velocity, const glm::dvec3& o,
                      const glm::dvec3& d, double stepVoxels, double jitter, double dt, bool scatter, WalkCounters& counters,
                      double tmax)
{
    const double inf = std::numeric_limits<double>::infinity();
    const size_t n = lc.layers.size();
    // The ray's crossing of every layer's box, grown by how far its points move.
    double ta = inf, tb = -inf, voxel = inf;
    for (size_t v = 0; v < n; ++v) {
        const RayContext& c = lc.layers[v];
        glm::dvec3 lo, hi;
        c.vol->densityBoundsWorld(true, lo, hi);
        const double grow = velocity[v] ? velocity[v]->maxSpeed() * std::abs(dt) : 0.0;
        lo -= grow;
        hi += grow;
        double t0 = 0.0, t1 = tmax;
        if (clipToBox(o, d, lo, hi, t0, t1)) {
            ta = std::min(ta, t0);
            tb = std::max(tb, t1);
        }
        voxel = std::min({voxel, c.vol->voxelSize.x, c.vol->voxelSize.y, c.vol->voxelSize.z});
    }
    Compositor out(false, lc.threshold);  // front to back: motion blur takes no back-to-front order
    if (!(tb > ta)) return out.result();
    const double h = stepVoxels * voxel;
    thread_local std::vector<double> values;
    thread_local std::vector<glm::dvec3> moved;
    values.assign(n, 0.0);
    moved.assign(n, glm::dvec3(0.0));
    forEachStep(ta, tb, 0.0, h, jitter, [&](double t) {
        const glm::dvec3 x = o + t * d;
        bool any = false;
        for (size_t v = 0; v < n; ++v) {
            const RayContext& c = lc.layers[v];
            moved[v] = velocity[v] ? x - velocity[v]->at(x) * dt : x;
            glm::dvec3 q(c.vol->indexFromWorld * glm::dvec4(moved[v], 1.0));
            if (c.filter == Filter::Nearest) q += 0.5;
            values[v] = densityAtCell(c.vol->tree, c.filter, q);
            any = any || values[v] > 0.0;
        }
        if (!any) return true;
        ++counters.samples;
        SampleOptics s = sampleOptics(lc, values.data(), x, d, counters);
        if (scatter)
            for (size_t v = 0; v < n; ++v) {
                const Medium& med = *lc.layers[v].medium;
                if (values[v] <= 0.0 || !med.scatters()) continue;
                const glm::dvec3 sigmaS = med.scattering(values[v], moved[v], lc.filter, counters);
                ++counters.inscatter;
                for (size_t k = 0; k < lc.lights.size(); ++k) {
                    glm::dvec3 toLight, radiance;
                    double dist;
                    if (!lightGeometry(lc.lights[k], moved[v], toLight, dist, radiance)) continue;
                    const double phase = hgPhase(glm::dot(-toLight, -d), med.g());
                    if (phase <= 0.0) continue;
                    s.source += sigmaS * phase * radiance * transmittanceToLight(lc, k, moved[v], toLight, dist, counters);
                }
            }
        glm::dvec3 own, Tp;
        closeStep(s, h, own, Tp);
        out.add(own, Tp);
        return !out.opaque();
    });
    return out.result();
}

} // namespace brume
