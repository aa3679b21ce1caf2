// What accuracy costs, as values: the --quality presets and the settings of the accuracy-versus-time
// frontier (docs/accuracy.md), each a change to the integrator. `brume render --error` and `brume bench`
// measure the same settings; bench hands them to a child `brume render` as options (args()).
#pragma once
#include "brume/scene/scene.h"

#include <optional>
#include <string>
#include <vector>

namespace brume {

// Integrator knobs to set; the others keep their values.
struct IntegratorChange {
    std::optional<IntegratorType> type;
    std::optional<Filter> filter;
    std::optional<double> step, threshold, shadowStep;
    std::optional<bool> shadowCache;
    std::optional<int> shadowCacheStride, spp;
    std::optional<uint64_t> seed;

    void apply(IntegratorDesc& g) const;
    // The same change as `brume render` options.
    std::vector<std::string> args() const;
};

// Sets every knob of the preset draft, preview, final or reference (docs/accuracy.md), over the scene's;
// the draft's filter depends on whether the scene has lights. Throws UsageError for another name.
void applyQualityPreset(const std::string& preset, SceneDesc& scene);

// One point of the frontier.
struct Setting {
    std::string method;  // one curve of the plot: "exact trilinear", "march trilinear", "transmittance cache", ...
    std::string label;   // this point: "trilinear", "step 0.5", ...
    double effort = 1;   // larger is more work, for ordering along the curve
    IntegratorChange change;
    bool effortInBuild = false;  // the effort is in a build before the frame (a cache), not per pixel
};

// The settings of the frontier for what a frame computes (its plan's effects), cheapest method first;
// maxSpp caps the random-walk curve.
std::vector<Setting> frontierSettings(bool scattering, bool multipleScattering, int layers, int maxSpp);

} // namespace brume
