// Any number of layers along one ray (density volumes, overlapping or not, and the emission and temperature
// grids their media name), each with its own provider, tree and transform. Each layer's values along the
// camera ray are recorded with its own hierarchical DDA (profile.h); the ends of every layer's segments cut
// the ray into intervals inside which every layer's value is one cubic (or constant).
//
// Exact (traceLayers): per interval, cut into pieces of at most one cell of the finest layer where light
// scatters or a grid emits, the optical depth sum_v sigma_t,v I_v is exact (absorbing providers are
// proportional to their value). Emission proportional to density adds E (1 - exp(-tau)) / tau with
// E = sum_v e_v I_v: exact where one volume is present or the volumes' e / sigma_t agree. Emission from a
// grid is integrated by 3-point Gauss-Legendre per piece against the exact transmittance, pieces halved
// while their depth exceeds 0.6: below 2.3e-8 relative. Single scattering per piece as in the one-volume kernel (inscatter.h), with the
// mixture's albedo at each point and the light's transmittance through every absorbing layer (from that
// layer's transmittance cache, or a shadow ray: exact or marched).
//
// March (marchLayers): samples at t = (k + jitter) h inside the intervals where some layer has a segment,
// each standing for one step: the sum of the layers' extinction, emission and in-scattered light at the
// sample, composited in closed form over the step, as a classic ray marcher does.
#pragma once
#include "brume/render/integrator.h"
#include "brume/render/shading.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <vector>

namespace brume {

// A slice plane inside a frame (scene.h's SlicePlaneDesc) and how its values become colour: through a
// transfer function's colour, or grey from 0 to the largest value; values are those of `vol`.
struct SlicePaint {
    glm::dvec3 point{0.0}, normal{0, 0, 1};  // normal unit
    double opacity = 1.0;
    const Volume* vol = nullptr;
    std::optional<TransferFunction> transfer;  // in stored values
    double greyScale = 1.0;                    // 1 / the largest value
    glm::dvec3 lo{0.0}, hi{0.0};               // the plane is drawn inside the volume's box only
    glm::dvec3 colorAt(double v) const { return transfer ? transfer->color(v) : glm::dvec3(std::clamp(v * greyScale, 0.0, 1.0)); }
};

struct LayeredContext {
    std::vector<RayContext> layers;  // one per layer; each holds the frame's lights with its own caches
    std::vector<Light> lights;       // the lights that contribute (no caches)
    Filter filter = Filter::Trilinear;
    double threshold = 1e-6;
    InscatterSettings inscatter;
    bool backToFront = false;  // composite the pieces from the far end (no early termination)
    DvrShading shading;        // for the layers marked shaded
    const SlicePaint* slice = nullptr;  // a slice plane drawn inside the frame
};

// The exact composite of every layer along o + t d, 0 <= t <= tmax (a surface there ends it); in-scattering
// only when `scatter`.
RayResult traceLayers(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, bool scatter, WalkCounters& counters,
                      double tmax = std::numeric_limits<double>::infinity());

// The fixed-step march through every layer, step `stepVoxels` cells of the finest layer, jitter in [0, 1),
// over 0 <= t <= tmax.
RayResult marchLayers(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, double stepVoxels, double jitter,
                      bool scatter, WalkCounters& counters, double tmax = std::numeric_limits<double>::infinity());

// Pre-integrated march through one layer: segments of the table's length h from t = jitter h, each read
// from the table at its two ends' values (preintegrate.h).
class PreIntegrationTable;
RayResult preintegratedMarch(const LayeredContext& lc, const PreIntegrationTable& table, const glm::dvec3& o, const glm::dvec3& d,
                             double jitter, WalkCounters& counters);

// What one march sample sees: the layers' extinction and emission at their values (values[v] <= 0: that
// layer has nothing there), and composited in closed form over a step of length h (the light the step
// adds in front of what lies behind it, and its transmittance). The march and the object-order renderer
// (slices.h) share them, so that they agree to rounding.
struct SampleOptics {
    glm::dvec3 sigmaT{0.0}, source{0.0};
};
// x = o + t d is the sample's world point (where shaded layers take their gradient).
SampleOptics sampleOptics(const LayeredContext& lc, const double* values, const glm::dvec3& x, const glm::dvec3& d,
                          WalkCounters& counters);
void closeStep(const SampleOptics& s, double h, glm::dvec3& own, glm::dvec3& Tp);

// The transmittance along o + t d over [0, tmax] through one layer whose provider is not proportional:
// its values recorded by the walk, cut at its segments' ends and knot crossings, the provider's optical
// depth summed piece by piece (exact for a transfer function with opacity as extinction).
glm::dvec3 shapedTransmittance(const RayContext& c, const glm::dvec3& o, const glm::dvec3& d, double tmax, WalkCounters& counters);

// The transmittance from world point x to light k through every absorbing layer.
glm::dvec3 transmittanceToLight(const LayeredContext& lc, size_t k, const glm::dvec3& x, const glm::dvec3& toLight,
                                double dist, WalkCounters& counters);

} // namespace brume
