// Private to src/render: what makePlan's decisions found that only the explanation needs (plan.cpp decides,
// explain.cpp writes the lines from the finished plan and these facts), and the transmittance caches a
// plan keeps for its frames (frame_resources.cpp).
#pragma once
#include "brume/render/renderer.h"
#include "brume/render/preintegrate.h"
#include "brume/render/shadow_cache.h"

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace brume {

// One volume of a composite plan.
struct VolumeFacts {
    std::string tag;         // "volume[i] " in a scene of several, else empty
    bool density = false;    // it has density and density_scale > 0
    bool fromGrids = false;  // emission from an emission or temperature grid
    bool colored = false;    // a colour grid multiplies sigma_s
    glm::dvec3 emission{0.0};  // emission proportional to density (already times density_scale)
    std::optional<TransferFunction> placed;  // its transfer function in stored values
    int preClassifiedColours = -1;  // pre-classification: the colour grids beside the extinction grid (-1: post)
    std::shared_ptr<const std::vector<IsoSurface>> isosurfaces;  // inside the transfer function (stored values)
    bool gradientOpacity = false, shaded = false;
    double gradientScale = 0;  // shaded: its own
};

struct PlanFacts {
    std::vector<VolumeFacts> volumes;
    bool scatters = false;  // some layer with density has sigma_s > 0
    bool moving = false;    // some layer moves with a velocity grid
    int unusedLights = 0;   // lights of zero colour or intensity
};

// The plan's lines, from the finished plan and the facts (a composite frame), or the one line of an
// isosurface or projection frame.
std::vector<std::string> explainComposite(const LoadedScene& scene, const RenderPlan& plan, const PlanFacts& facts);
std::string explainIsosurfaces(const RenderPlan& plan, const Volume* vol);
std::string explainProjection(const RenderPlan& plan);

struct ShadowCacheStore {
    struct Entry {
        const Volume* vol;
        const Surfaces* occluders;  // its leaves' "a surface may block" flags
        Filter filter;
        bool directional;
        glm::dvec3 where;  // directional: the direction; point: the position
        int stride;
        CacheBuild build;
        std::unique_ptr<ShadowCache> cache;
    };
    std::mutex mutex;
    std::vector<Entry> entries;
};

// What a frame builds before its pixels (frame_resources.cpp): the layers' contexts with their lights'
// transmittance caches and the pre-integration table; their time is part of the frame's.
struct FrameResources {
    LayeredContext lc;
    ShadowCacheStore ownCaches;  // the caches of a plan made without a store (kept for this frame)
    std::unique_ptr<PreIntegrationTable> table;
    double tableSeconds = 0.0;
    FrameResources(const RenderPlan& plan, RenderStats& stats);
};

} // namespace brume
