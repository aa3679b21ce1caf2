// Multiple scattering by random walk: delta tracking for free paths and ratio tracking for transmittance,
// both with majorants from the providers' bounds over the per-node maxima the traversal keeps (a majorant
// per leaf-sized slot, never one global maximum), next-event estimation to every light with exact shadow transmittance.
#pragma once
#include "brume/render/layered.h"

#include <cstdint>

namespace brume {

// PCG32 (O'Neill): a small generator with independent streams, one per (seed, pixel, sample).
class Rng {
public:
    Rng(uint64_t seed, uint64_t stream);
    uint32_t next();
    double uniform();  // in [0, 1)

private:
    uint64_t mState, mInc;
};

struct WalkSettings {
    int bounces = 0;                // scattering events a path may have
    glm::dvec3 environment{0.0};    // constant environment radiance
    int channel = -1;               // -1: grey medium, all channels at once; else the channel this path carries
};

// Light scattered towards the camera along o + t d (one sample) through every absorbing layer: up to
// `bounces` scattering events, the first collision the nearest of each layer's own, each with next-event
// estimation to the lights (through each layer's cache or shadow rays) and the environment. What is seen
// through the medium (the background times the transmittance) is not included: the caller adds it from
// the exact transmittance. `direct`, when given, receives the part that scattered once (the first
// collision's next-event estimates): the rest is indirect light.
glm::dvec3 walkRadiance(const LayeredContext& lc, const WalkSettings& ws, const glm::dvec3& o, const glm::dvec3& d, Rng& rng,
                        WalkCounters& counters, glm::dvec3* direct = nullptr);

// Delta tracking: samples the distance to the first real collision along o + t d, t in [0, tmax], in
// `channel` of the provider's extinction (-1: a grey medium, the first), and the grid value there. Returns
// false when the ray leaves without one.
bool deltaTrack(const RayContext& ctx, int channel, const glm::dvec3& o, const glm::dvec3& d, double tmax, Rng& rng,
                double& t, double& value, WalkCounters& counters);

// Ratio tracking: an unbiased estimate of the transmittance along o + t d over [0, tmax], per channel.
glm::dvec3 ratioTracking(const RayContext& ctx, const glm::dvec3& o, const glm::dvec3& d, double tmax, Rng& rng,
                         WalkCounters& counters);

} // namespace brume
