// The layers a frame writes beside RGBA (FilmDesc::aovs), named as Nuke and Houdini read them
// (docs/production.md): depth.Z, N.X/Y/Z, P.X/Y/Z, samples.Y, and R, G, B of transmittance, emission,
// direct, indirect and albedo. beauty and alpha are the main layer's R, G, B and A.
#pragma once
#include "brume/io/image.h"
#include "brume/render/layered.h"

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace brume {

// What one camera sample adds to the averaged layers (sums over a pixel's samples, then scaled).
struct AovSample {
    glm::dvec3 T{0.0}, emission{0.0}, direct{0.0}, indirect{0.0}, albedo{0.0};
    void scale(double k)
    {
        T *= k;
        emission *= k;
        direct *= k;
        indirect *= k;
        albedo *= k;
    }
};

class AovFrame {
public:
    // Throws ValueError for a name that is not a layer (scene.h's kAovNames).
    AovFrame(const std::vector<std::string>& names, size_t pixels);
    bool depth = false, normal = false, position = false, samples = false;
    bool transmittance = false, emission = false, direct = false, indirect = false, albedo = false;
    bool empty() const { return mChannels.empty(); }
    bool averaged() const { return transmittance || emission || direct || indirect || albedo; }
    // Pixel i: its averaged layers, the distance t along the centre ray to its depth point (infinite: none),
    // that point's depth along the view direction z and world position p, the normal there, and the
    // segments and samples its rays took.
    void store(size_t i, const AovSample& s, double t, double z, const glm::dvec3& p, const glm::dvec3& n, double count);
    std::vector<ImageChannel> take() { return std::move(mChannels); }

private:
    std::vector<ImageChannel> mChannels;
    size_t mDepth = 0, mNormal = 0, mPosition = 0, mSamples = 0, mT = 0, mEmission = 0, mDirect = 0, mIndirect = 0, mAlbedo = 0;
};

// The depth of a volume along o + t d: the t where the mean of the transmittance's channels through every
// absorbing layer falls to kDepthTransmittance (bisection on the exact transmittance, to 1e-9 of the range),
// or tSurface where the ray reaches a surface first; infinite where neither.
constexpr double kDepthTransmittance = 0.5;
double volumeDepth(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, double tSurface, WalkCounters& counters);

} // namespace brume
