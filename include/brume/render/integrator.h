// Emission-absorption along one ray through one volume.
//
// Model: dL/dt = -sigma_a rho L + e rho, with rho the density (times the medium's density scale), sigma_a
// (per unit density per world unit, RGB) and e the emitted radiance per unit density per world unit (RGB).
// Emission proportional to density makes the whole segment integral closed form: over a segment of optical
// depth tau the medium adds e / sigma_a * (1 - exp(-tau)) and multiplies what lies behind by exp(-tau).
#pragma once
#include "brume/traverse/hdda.h"
#include "brume/volume/volume.h"

#include <glm/glm.hpp>

namespace brume {

enum class Filter { Nearest, Trilinear };

struct MediumCoeffs {
    glm::dvec3 sigmaA{1.0};    // already multiplied by the density scale
    glm::dvec3 emission{0.0};  // already multiplied by the density scale
};

struct RayResult {
    glm::dvec3 L{0.0};  // radiance added by the medium (associated colour)
    glm::dvec3 T{1.0};  // transmittance through the medium
};

// The world ray o + t d (|d| = 1) in the volume's cell space for the given filter.
CellRay toCellRay(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d);

// Exact: closed-form integration cell by cell along the hierarchical DDA. Stops once every channel of the
// transmittance is below `threshold`.
RayResult integrateExact(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, WalkCounters& counters);

// Classic fixed-step ray march: samples at t = tmin + (k + jitter) * h, h the world length of `stepVoxels`
// cells, each sample standing for one step. Samples are taken only where the traversal finds density,
// which gives the same result as marching the whole ray, since everywhere else the density is 0.
RayResult integrateMarch(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, double stepVoxels,
                         double jitter, WalkCounters& counters);

// Integral of the (unscaled) density along the ray over [tmin, tmax], by the exact traversal without early
// termination. Used by tests and tools.
double densityIntegral(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, double tmin,
                       double tmax, WalkCounters* counters = nullptr);

} // namespace brume
