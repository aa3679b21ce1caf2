#include "brume/scene/quality.h"
#include "brume/core/error.h"

#include <cstdio>

namespace brume {

namespace {

// "step 0.5" without trailing zeros.
std::string num(double v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

// %.17g: read back bit for bit.
std::string exact(double v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

} // namespace

void IntegratorChange::apply(IntegratorDesc& g) const
{
    if (type) g.type = *type;
    if (filter) g.filter = *filter;
    if (step) g.step = *step;
    if (threshold) g.threshold = *threshold;
    if (shadowStep) g.shadowStep = *shadowStep;
    if (shadowCache) g.shadowCache = *shadowCache;
    if (shadowCacheStride) g.shadowCacheStride = *shadowCacheStride;
    if (spp) g.spp = *spp;
    if (seed) g.seed = *seed;
}

std::vector<std::string> IntegratorChange::args() const
{
    static const char* kTypes[] = {"exact", "march", "preintegrated", "slices"};
    std::vector<std::string> a;
    auto add = [&](const char* name, const std::string& value) {
        a.push_back(name);
        a.push_back(value);
    };
    if (type) add("--integrator", kTypes[int(*type)]);
    if (filter) add("--filter", *filter == Filter::Nearest ? "nearest" : "trilinear");
    if (step) add("--step", exact(*step));
    if (threshold) add("--threshold", exact(*threshold));
    if (shadowCache) a.push_back(*shadowCache ? "--shadow-cache" : "--no-shadow-cache");
    if (shadowCacheStride) add("--shadow-cache-stride", std::to_string(*shadowCacheStride));
    if (shadowStep) add("--shadow-step", exact(*shadowStep));
    if (spp) add("--spp", std::to_string(*spp));
    if (seed) add("--seed", std::to_string(*seed));
    return a;
}

void applyQualityPreset(const std::string& q, SceneDesc& s)
{
    IntegratorDesc& g = s.integrator;
    g.type = IntegratorType::Exact;
    g.shadowCacheStride = 1;
    // Draft: nearest is the cheaper filter for emission-absorption; with lights the trilinear filter's
    // cached cells are both faster and closer (docs/performance.md).
    if (q == "draft") { g.filter = s.lights.empty() ? Filter::Nearest : Filter::Trilinear; g.threshold = 1e-3; g.shadowCache = true; g.shadowCacheStride = 4; g.spp = 4; }
    else if (q == "preview") { g.filter = Filter::Trilinear; g.threshold = 1e-4; g.shadowCache = true; g.shadowCacheStride = 2; g.spp = 16; }
    else if (q == "final") { g.filter = Filter::Trilinear; g.threshold = 1e-6; g.shadowCache = false; g.spp = 256; }
    else if (q == "reference") { g.filter = Filter::Trilinear; g.threshold = 0; g.shadowCache = false; g.spp = 1024; }
    else throw UsageError("--quality: expected draft, preview, final or reference, got '" + q + "'");
}

std::vector<Setting> frontierSettings(bool scattering, bool multiple, int layers, int maxSpp)
{
    std::vector<Setting> out;
    const double steps[] = {4, 2, 1, 0.5, 0.25, 0.125};
    if (multiple) {
        for (int spp = 1; spp <= maxSpp; spp *= 4) {
            IntegratorChange c;
            c.spp = spp;
            out.push_back({"random walk", std::to_string(spp) + " spp", double(spp), c});
        }
        return out;
    }
    if (scattering) {
        // Every knob explicit: a scene file may ask for the cache or marched shadows itself.
        for (double s : steps) {
            IntegratorChange c;
            c.shadowCache = false;
            c.shadowStep = s;
            out.push_back({"marched shadows", "shadow step " + num(s), 1 / s, c});
        }
        for (int stride : {8, 4, 2, 1}) {
            IntegratorChange c;
            c.shadowCache = true;
            c.shadowCacheStride = stride;
            c.shadowStep = 0.0;
            out.push_back({"transmittance cache", stride == 1 ? "cache" : "cache stride " + std::to_string(stride),
                           1.0 / (stride * stride * stride), c, true});
        }
        IntegratorChange e;
        e.shadowCache = false;
        e.shadowStep = 0.0;
        out.push_back({"exact shadows", "exact", 1, e});
        return out;
    }
    auto integrator = [](IntegratorType t, Filter f, std::optional<double> step) {
        IntegratorChange c;
        c.type = t;
        c.filter = f;
        c.step = step;
        return c;
    };
    out.push_back({"exact nearest", "nearest", 1, integrator(IntegratorType::Exact, Filter::Nearest, std::nullopt)});
    out.push_back({"exact trilinear", "trilinear", 1, integrator(IntegratorType::Exact, Filter::Trilinear, std::nullopt)});
    for (double s : steps)
        out.push_back({"march trilinear", "step " + num(s), 1 / s, integrator(IntegratorType::March, Filter::Trilinear, s)});
    if (layers == 1)
        for (double s : steps)
            out.push_back({"pre-integrated", "step " + num(s), 1 / s, integrator(IntegratorType::PreIntegrated, Filter::Trilinear, s)});
    for (double s : steps)
        if (s <= 2)
            out.push_back({"slices (object order)", "spacing " + num(s), 1 / s, integrator(IntegratorType::Slices, Filter::Trilinear, s)});
    return out;
}

} // namespace brume
