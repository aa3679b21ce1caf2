// Motion blur from a velocity grid (docs/production.md, "Motion blur"): at time dt (seconds from the frame)
// a moving layer's value at x is its stored value at x - v(x) dt, v the velocity grid's trilinear value at x
// (as Cycles and Arnold move their samples). That field is no longer one trilinear cubic per cell, so the
// camera rays are marched: fixed steps over the ray's crossing of each layer's box grown by the farthest
// any point moves (the largest speed times |dt|), every layer sampled at its own moved point, and single
// scattering at each sample from every light through the layers as stored, starting at the moved point:
// exact for a uniform velocity (the field translates as one), an approximation where it shears.
#pragma once
#include "brume/render/layered.h"

#include <glm/glm.hpp>

namespace brume {

struct VelocityGrid {
    // The positive parts of x, y, z, then the negative parts negated (loadVectorComponents' signed parts):
    // v = part[k] - part[k + 3]. World units per second.
    const Volume* part[6] = {nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
    glm::dvec3 at(const glm::dvec3& world) const;  // trilinear, 0 outside the grid
    // A bound on |v| everywhere: each axis's largest value, combined.
    double maxSpeed() const;
};

// The march of o + t d, 0 <= t <= tmax, through every layer of lc at time dt (seconds): layer v is read at
// x - velocity[v](x) dt (velocity[v] null: it does not move). Step `stepVoxels` of the smallest voxel of
// any layer, samples at (k + jitter) h; emission, absorption and (when `scatter`) single scattering per
// sample, composited in closed form over each step like marchLayers.
RayResult marchMoving(const LayeredContext& lc, const std::vector<const VelocityGrid*>& velocity, const glm::dvec3& o,
                      const glm::dvec3& d, double stepVoxels, double jitter, double dt, bool scatter, WalkCounters& counters,
                      double tmax);

} // namespace brume
