#include "brume/render/aov.h"
#include "brume/core/error.h"
#include "brume/scene/scene.h"

#include <cmath>
#include <limits>

namespace brume {

AovFrame::AovFrame(const std::vector<std::string>& names, size_t pixels)
{
    const float inf = std::numeric_limits<float>::infinity();
    auto add = [&](bool& flag, size_t& at, const std::string& layer, const char* channels, float fill) {
        if (flag) return;
        flag = true;
        at = mChannels.size();
        for (const char* c = channels; *c; ++c) mChannels.push_back({layer + "." + *c, std::vector<float>(pixels, fill)});
    };
    for (const std::string& n : names) {
        if (!knownAov(n)) throw ValueError("--aov: expected one of " + std::string(kAovNames) + ", got '" + n + "'");
        if (n == "depth") add(depth, mDepth, "depth", "Z", inf);
        else if (n == "normal") add(normal, mNormal, "N", "XYZ", 0.f);
        else if (n == "position") add(position, mPosition, "P", "XYZ", 0.f);
        else if (n == "samples") add(samples, mSamples, "samples", "Y", 0.f);
        else if (n == "transmittance") add(transmittance, mT, "transmittance", "RGB", 1.f);
        else if (n == "emission") add(emission, mEmission, "emission", "RGB", 0.f);
        else if (n == "direct") add(direct, mDirect, "direct", "RGB", 0.f);
        else if (n == "indirect") add(indirect, mIndirect, "indirect", "RGB", 0.f);
        else if (n == "albedo") add(albedo, mAlbedo, "albedo", "RGB", 0.f);
        // beauty and alpha: the main layer's R, G, B and A
    }
}

void AovFrame::store(size_t i, const AovSample& s, double t, double z, const glm::dvec3& p, const glm::dvec3& n, double count)
{
    auto put3 = [&](bool on, size_t at, const glm::dvec3& v) {
        if (on)
            for (int k = 0; k < 3; ++k) mChannels[at + size_t(k)].values[i] = float(v[k]);
    };
    if (depth && std::isfinite(t)) mChannels[mDepth].values[i] = float(z);
    put3(position && std::isfinite(t), mPosition, p);
    put3(normal, mNormal, n);
    if (samples) mChannels[mSamples].values[i] = float(count);
    put3(transmittance, mT, s.T);
    put3(emission, mEmission, s.emission);
    put3(direct, mDirect, s.direct);
    put3(indirect, mIndirect, s.indirect);
    put3(albedo, mAlbedo, s.albedo);
}

double volumeDepth(const LayeredContext& lc, const glm::dvec3& o, const glm::dvec3& d, double tSurface, WalkCounters& counters)
{
    // The far end of every absorbing layer's box along the ray.
    double far = 0.0;
    bool any = false;
    for (const RayContext& c : lc.layers) {
        if (!c.medium->absorbs()) continue;
        glm::dvec3 lo, hi;
        c.vol->densityBoundsWorld(c.filter == Filter::Trilinear, lo, hi);
        double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
        if (clipToBox(o, d, lo, hi, t0, t1)) {
            far = std::max(far, t1);
            any = true;
        }
    }
    if (!any) return tSurface;
    far = std::min(far, tSurface);
    auto meanT = [&](double t) {
        glm::dvec3 T(1.0);
        for (const RayContext& c : lc.layers)
            if (c.medium->absorbs()) T *= transmittance(c, o, d, t, counters);
        return (T.x + T.y + T.z) / 3.0;
    };
    if (meanT(far) > kDepthTransmittance) return tSurface;
    double a = 0.0, b = far;  // T(a) > level >= T(b)
    while (b - a > 1e-9 * far) {
        const double m = 0.5 * (a + b);
        (meanT(m) > kDepthTransmittance ? a : b) = m;
    }
    return b;
}

} // namespace brume
