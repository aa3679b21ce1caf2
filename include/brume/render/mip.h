// Projections, VTK's blend modes other than composite: the largest value of the reconstructed field along
// each ray (maximum intensity projection), the smallest, or the average over the data the ray crosses.
// All exact: a constant segment's value; in a trilinear cell the cubic's extremes at its ends and where
// its derivative vanishes, and its integral by Simpson's rule (exact for cubics). For the maximum
// (minimum) the walk passes over every node whose value range (with the filter's halo) cannot raise
// (lower) what it has found, and the maximum stops once it reaches the grid's largest value. Empty space
// (no value) is not part of the data: the minimum and the average are over the segments the walk meets.
#pragma once
#include "brume/core/filter.h"
#include "brume/scene/scene.h"
#include "brume/scene/transfer.h"
#include "brume/traverse/hdda.h"

#include <glm/glm.hpp>

#include <optional>

namespace brume {

struct Volume;
struct WalkCounters;
struct RayResult;

// How the projected value m becomes a pixel: through a transfer function (colour C(m), opacity a(m)
// clamped to [0, 1], associated: L = C a, T = 1 - a), or opaque grey (L = m * scale, T = 0) where the ray
// meets data.
struct ProjectionMapping {
    Blend blend = Blend::Maximum;  // Maximum, Minimum or Average
    std::optional<TransferFunction> transfer;
    double scale = 1.0;  // 1 / the grid's largest value
};

// The projected value along o + t d, t >= 0; false where the ray meets no data.
bool projectAlong(const Volume& vol, Filter filter, Blend blend, const glm::dvec3& o, const glm::dvec3& d, double& value,
                  TraversalCounters& counters);

RayResult projectRay(const Volume& vol, Filter filter, const ProjectionMapping& map, const glm::dvec3& o, const glm::dvec3& d,
                     WalkCounters& counters);

} // namespace brume
