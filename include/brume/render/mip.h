// Maximum intensity projection: the largest value of the reconstructed field along each ray, exact: the
// value of a constant segment, or the largest of a trilinear cell's cubic at its ends and where its
// derivative vanishes. The walk passes over every node whose value range (with the filter's halo) cannot
// raise the maximum found so far, and stops once it reaches the grid's largest value.
#pragma once
#include "brume/core/filter.h"
#include "brume/scene/transfer.h"
#include "brume/traverse/hdda.h"

#include <glm/glm.hpp>

#include <optional>

namespace brume {

struct Volume;
struct WalkCounters;
struct RayResult;

// How the largest value m becomes a pixel: through a transfer function (colour C(m), opacity a(m) clamped
// to [0, 1], associated: L = C a, T = 1 - a), or opaque grey (L = m * scale, T = 0) where the ray meets data.
struct MaximumMapping {
    std::optional<TransferFunction> transfer;
    double scale = 1.0;  // 1 / the grid's largest value
};

// The largest value along o + t d, t >= 0 (0 where the ray meets nothing).
double maximumAlong(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, TraversalCounters& counters);

RayResult maximumIntensity(const Volume& vol, Filter filter, const MaximumMapping& map, const glm::dvec3& o, const glm::dvec3& d,
                           WalkCounters& counters);

} // namespace brume
