// Emission, absorption and single scattering along one ray through one volume.
//
// Model: dL/dt = -sigma_t rho L + e rho + sigma_s rho S, with rho the density (times the medium's density
// scale), sigma_t = sigma_a + sigma_s the extinction (per unit density per world unit, RGB), e the emitted
// radiance per unit density per world unit (RGB), and S the light scattered towards the camera: the sum
// over lights of phase * light radiance * transmittance to the light.
// Emission proportional to density makes its segment integral closed form: over a segment of optical
// depth tau the medium adds e / sigma_t * (1 - exp(-tau)) and multiplies what lies behind by exp(-tau).
// The transmittance to a light is exact too (the same per-cell closed forms). The in-scattered term is
// integrated over pieces of at most one cell in the camera's optical depth, with the camera transmittance
// exact and the light's source interpolated exponentially between exact shadow rays: exact where the
// shadow depth is linear along a piece of constant density, refined adaptively elsewhere (inscatter.h).
#pragma once
#include "brume/core/filter.h"
#include "brume/render/light.h"
#include "brume/render/medium.h"
#include "brume/traverse/hdda.h"
#include "brume/volume/volume.h"

#include <glm/glm.hpp>

#include <memory>
#include <vector>

namespace brume {

class Surfaces;

// What a frame's rays count, per thread, summed at the end: the walk's own counts and the integrators'.
struct WalkCounters : TraversalCounters {
    uint64_t samples = 0;     // density samples taken by a marching visitor (not by the walk)
    uint64_t shadowRays = 0;  // transmittance rays towards lights
    uint64_t inscatter = 0;   // points where light scattered towards the camera was evaluated
    uint64_t cacheLookups = 0;  // light transmittances read from a transmittance cache
    uint64_t emissionLookups = 0;  // emission or temperature grid values read
    uint64_t colorLookups = 0;     // colour grid values read
    uint64_t inscatterLimited = 0; // in-scattering pieces accepted at the refinement limit
    void add(const WalkCounters& o)
    {
        nodes += o.nodes;
        cells += o.cells;
        samples += o.samples;
        shadowRays += o.shadowRays;
        inscatter += o.inscatter;
        cacheLookups += o.cacheLookups;
        emissionLookups += o.emissionLookups;
        colorLookups += o.colorLookups;
        inscatterLimited += o.inscatterLimited;
    }
};

struct RayResult {
    glm::dvec3 L{0.0};  // radiance added by the medium (associated colour)
    glm::dvec3 T{1.0};  // transmittance through the medium: how much of the background shows
    glm::dvec3 H{0.0};  // how much a holdout hides (the transmittance up to it): neither background nor alpha
};

// How finely single scattering refines a piece of a camera ray where its closed form does not hold
// (src/render/inscatter.h).
struct InscatterSettings {
    double tolerance = 1e-3;  // in ln of the source: the largest deviation from the line at the middle
    int maxLevel = 12;        // halvings of a one-cell piece at most
};

// Everything one kernel needs besides the ray, fixed for a frame: one layer (a grid and its provider).
struct RayContext {
    const Volume* vol = nullptr;
    std::shared_ptr<const Medium> medium;
    const ColorGrid* color = nullptr;  // the provider's colour grid, which multiplies sigma_s
    Filter filter = Filter::Trilinear;
    MediumCoeffs m;  // the provider's coefficients where it is proportional (the closed-form kernels use them)
    bool proportional = false;
    bool shaded = false;  // the layer's emission is shaded (LayeredContext::shading)
    const GradientOpacity* gradientOpacity = nullptr;  // the layer's, if any (sample-based integrators only)
    const std::vector<IsoSurface>* isosurfaces = nullptr;  // surfaces composited where the value crosses them
    std::vector<double> isoValues;  // their values, for the crossing searches
    std::vector<double> knots;  // the provider's knots (medium.h), asked once
    std::vector<Light> lights;  // only lights that contribute
    double threshold = 1e-6;
    double shadowStep = 0.0;  // voxels: shadow rays by a jittered fixed-step march; 0: exact
    bool globalMajorant = false;  // random walks: one majorant over the grid's box (an ablation)
    const Surfaces* occluders = nullptr;  // meshes that block light on its way to a point (render/surfaces.h)
    InscatterSettings inscatter;
};

// The context of one layer: vol, medium, its colour grid and (for a proportional provider) coefficients.
RayContext layerContext(const Layer& layer, Filter filter, double threshold);

// The provider's extinction at value v and its bound over [0, hi], without a virtual call where it is
// proportional (the per-sample path of delta and ratio tracking).
inline glm::dvec3 extinctionAt(const RayContext& ctx, double v)
{
    return ctx.proportional ? ctx.m.sigmaT * v : ctx.medium->extinction(v);
}
inline glm::dvec3 maxExtinctionAt(const RayContext& ctx, double hi)
{
    return ctx.proportional ? ctx.m.sigmaT * hi : ctx.medium->maxExtinction(0.0, hi);
}

// An exact kernel specialised for the effects a frame needs (see chooseExactKernel).
using ExactKernel = RayResult (*)(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmin,
                                  double tmax, WalkCounters& counters);
// The kernel that computes exactly what is asked: emission or not, single scattering from ctx.lights or not,
// scattering coloured by ctx.color or not.
ExactKernel chooseExactKernel(bool emission, bool scattering, bool colored = false);

// Exact transmittance from o along d over [0, tmax] (a shadow ray), per channel with ctx.m.sigmaT; it stops
// once every channel is below ctx.threshold.
glm::dvec3 transmittance(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax,
                         WalkCounters& counters);
// Where light `l` comes from as seen from world point x: the unit direction to it, the distance (infinite
// for directional lights) and what arrives before attenuation (irradiance, or intensity / r^2). False when
// x is on a point light.
bool lightGeometry(const Light& l, const glm::dvec3& x, glm::dvec3& toLight, double& dist, glm::dvec3& radiance);
// The transmittance from x to light `l`: 0 where ctx.occluders has a surface on the way; else from its
// transmittance cache where it has one and x (indexPoint in index space) lies in a leaf, otherwise by an
// exact shadow ray. Counts either.
glm::dvec3 lightTransmittance(const RayContext& ctx, const Light& l, const glm::dvec3& x, const glm::dvec3& indexPoint,
                              const glm::dvec3& toLight, double dist, WalkCounters& counters);
// A marched shadow ray's jitter in [0, 1), from its origin: the same for any thread count or tile order.
double shadowJitter(const glm::dvec3& o);
// The density integral behind that transmittance (capped where every channel is below the threshold).
// With ctx.shadowStep > 0 the shadow ray is marched: samples at (k + shadowJitter(o)) h inside leaves, h the
// world length of shadowStep cells, while constant ranges (tiles, constant nodes) are integrated whole.
double shadowDensityIntegral(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax,
                             WalkCounters& counters);


// The world ray o + t d (|d| = 1) in the volume's cell space for the given filter.
CellRay toCellRay(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d);

// Exact emission-absorption (no scattering): closed-form integration cell by cell along the hierarchical
// DDA. Stops once every channel of the transmittance is below `threshold`.
RayResult integrateExact(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, WalkCounters& counters);

// Classic fixed-step ray march: samples at t = tmin + (k + jitter) * h, h the world length of `stepVoxels`
// cells, each sample standing for one step. Samples are taken only where the traversal finds density,
// which gives the same result as marching the whole ray, since everywhere else the density is 0.
RayResult integrateMarch(const Volume& vol, Filter filter, const MediumCoeffs& m, const glm::dvec3& o,
                         const glm::dvec3& d, double tmin, double tmax, double threshold, double stepVoxels,
                         double jitter, WalkCounters& counters);

// The filtered density at a cell-space point.
double densityAtCell(const DensityTree& tree, Filter filter, const glm::dvec3& q);

// Integral of the (unscaled) density along the ray over [tmin, tmax], by the exact traversal without early
// termination. Used by tests and tools.
double densityIntegral(const Volume& vol, Filter filter, const glm::dvec3& o, const glm::dvec3& d, double tmin,
                       double tmax, WalkCounters* counters = nullptr);

} // namespace brume
