// What a frame builds before its first pixel: each layer's context, the lights' transmittance caches
// (kept in the plan's store, so that a turntable's later frames find them built) and the pre-integration
// table.
#include "plan_parts.h"
#include "brume/render/preintegrate.h"

#include <chrono>

namespace brume {

LayeredContext frameContext(const RenderPlan& plan)
{
    const IntegratorDesc& integ = plan.integrator;
    LayeredContext lc;
    lc.lights = plan.lights;
    lc.filter = integ.filter;
    lc.threshold = integ.threshold;
    lc.backToFront = integ.backToFront;
    lc.shading = plan.shading;
    lc.slice = plan.slice ? &*plan.slice : nullptr;
    for (const Layer& layer : plan.layers) {
        RayContext c = layerContext(layer, integ.filter, integ.threshold);
        c.shadowStep = integ.shadowStep;
        c.globalMajorant = integ.globalMajorant;
        c.lights = plan.lights;
        c.occluders = plan.surfaces.get();
        lc.layers.push_back(c);
    }
    return lc;
}

FrameResources::FrameResources(const RenderPlan& plan, RenderStats& stats) : lc(frameContext(plan))
{
    const IntegratorDesc& integ = plan.integrator;
    // One transmittance cache per light and absorbing layer, kept in the plan's store for its later frames
    // (a plan made by hand, without one, keeps them for this frame).
    if (plan.shadowCache) {
        auto cacheStart = std::chrono::steady_clock::now();
        WalkCounters built;
        ShadowCacheStore& store = plan.shadowCaches ? *plan.shadowCaches : ownCaches;
        bool builtAny = false;
        std::lock_guard<std::mutex> lock(store.mutex);
        for (RayContext& c : lc.layers) {
            if (!c.medium->absorbs() || !c.proportional) continue;  // the cache stores density integrals
            for (Light& l : c.lights) {
                const bool directional = l.type == Light::Type::Directional;
                const glm::dvec3 where = directional ? l.direction : l.position;
                const ShadowCache* found = nullptr;
                for (const ShadowCacheStore::Entry& e : store.entries)
                    if (e.vol == c.vol && e.occluders == c.occluders && e.filter == c.filter && e.directional == directional && e.where == where &&
                        e.stride == integ.shadowCacheStride && e.build == integ.shadowCacheBuild)
                        found = e.cache.get();
                if (!found) {
                    builtAny = true;
                    auto made = std::make_unique<ShadowCache>(c, l, integ.shadowCacheStride, integ.shadowCacheBuild, built);
                    found = made.get();
                    store.entries.push_back({c.vol, c.occluders, c.filter, directional, where, integ.shadowCacheStride, integ.shadowCacheBuild,
                                             std::move(made)});
                }
                l.cache = found;
            }
        }
        stats.cacheRays += built.shadowRays;
        if (builtAny) stats.cacheSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - cacheStart).count();
    }
    // Pre-integration: segments of a fixed world length, `step` of the layer's smallest voxel side.
    if (plan.kernel == RayKernel::PreIntegrated) {
        const auto tableStart = std::chrono::steady_clock::now();
        const RayContext& one = lc.layers.at(0);
        const Volume& v = *one.vol;
        const double voxel = std::min(v.voxelSize.x, std::min(v.voxelSize.y, v.voxelSize.z));
        table = std::make_unique<PreIntegrationTable>(*one.medium, v.tree.valueRange().hi, integ.step * voxel, integ.tableSize);
        tableSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tableStart).count();
    }
}

} // namespace brume
