// A transmittance cache for one directional light: the density integral from every voxel centre of every
// leaf towards the light, computed once with the exact traversal, in parallel. Light reaching any point is
// then exp(-sigma_t * D) with D interpolated trilinearly between the eight surrounding voxel centres: an
// interpolation error instead of one exact shadow ray per point. Points outside leaves fall back to exact
// shadow rays. Storing the density integral, not the transmittance, keeps one cache for every colour
// channel and makes the interpolation exact wherever D is linear.
#pragma once
#include "brume/render/integrator.h"

#include <vector>

namespace brume {

class ShadowCache {
public:
    // `ctx` gives the volume, filter, extinction and threshold; `direction` is the way the light travels.
    ShadowCache(const RayContext& ctx, const glm::dvec3& direction, WalkCounters& counters);

    // D at index-space point p, or -1 where p's dual cell has no leaf.
    double densityIntegral(const glm::dvec3& indexPoint) const;

private:
    const DensityTree* mTree;
    std::vector<float> mValues;  // 729 per leaf, in the leaves' order and apron layout
};

} // namespace brume
