// Isosurfaces (surface-shaded display): where the reconstructed field along a ray equals a value V.
// Trilinear: in each dual cell the value along the ray is a cubic; its roots are found exactly on its
// monotone pieces (Newton kept in the bracket, to 1e-14 of the crossing; Marmitt et al. 2004 take the same
// pieces), with no step size. Nearest: each voxel is a constant cube, so the surface is the voxel faces
// where the value passes V. The walk passes over every node whose value range (with the trilinear halo)
// holds no isovalue. Normals: the trilinear interpolant's exact gradient at the hit (in the cell the ray
// is in), or the crossed face's; shading is Blinn-Phong (shading.h) with the scene's lights or a headlight.
#pragma once
#include "brume/core/filter.h"
#include "brume/render/shading.h"
#include "brume/scene/scene.h"

#include <glm/glm.hpp>

#include <functional>
#include <vector>

namespace brume {

struct Volume;
struct TraversalCounters;
struct WalkCounters;
struct RayResult;

struct IsoHit {
    double t = 0.0;        // along o + t d
    size_t surface = 0;    // which isovalue
    glm::dvec3 normal{0};  // world space, unit, facing the ray (against d)
};

// Every crossing of the isovalues (positive, increasing) along o + t d, t >= 0, in order; visit returns
// false to stop.
void isoCrossings(const Volume& vol, Filter filter, const std::vector<double>& values, const glm::dvec3& o,
                  const glm::dvec3& d, const std::function<bool(const IsoHit&)>& visit, TraversalCounters& counters);

// The first crossing of `value`, or false.
bool firstIsoHit(const Volume& vol, Filter filter, double value, const glm::dvec3& o, const glm::dvec3& d, IsoHit& hit,
                 TraversalCounters& counters);

// The stepped search of a fixed-step ray caster, for comparison (trilinear): samples at t = (k + jitter)
// step in the cells the walk visits, a crossing placed by the secant between two samples on opposite sides;
// it misses surfaces crossed twice between samples.
void isoCrossingsStepped(const Volume& vol, const std::vector<double>& values, const glm::dvec3& o, const glm::dvec3& d,
                         double step, double jitter, const std::function<bool(const IsoHit&)>& visit, TraversalCounters& counters);

// The surfaces shaded and composited front to back (an opaque one ends the ray; the ray stops below
// `threshold` transmittance). `first`, when given, gets the first hit with the normal it was shaded with
// (t infinite where there is none). step > 0: the stepped search instead of the exact crossings.
RayResult traceIsosurfaces(const Volume& vol, Filter filter, const std::vector<IsoSurface>& surfaces, const DvrShading& shading,
                           const glm::dvec3& o, const glm::dvec3& d, double threshold, WalkCounters& counters,
                           IsoHit* first = nullptr, double step = 0.0, double jitter = 0.0);

} // namespace brume
