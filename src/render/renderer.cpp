#include "brume/render/renderer.h"
#include "plan_parts.h"
#include "brume/core/error.h"
#include "brume/core/progress.h"
#include "brume/render/aov.h"
#include "brume/render/layered.h"
#include "brume/render/motion.h"
#include "brume/render/surfaces.h"
#include "brume/render/pathtrace.h"
#include "brume/render/shadow_cache.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <cstdio>

namespace brume {

double pixelJitter(uint64_t seed, int x, int y)
{
    // splitmix64 of (seed, x, y): well mixed, and the same for any thread schedule.
    uint64_t z = seed * 0x9E3779B97F4A7C15ull + (uint64_t(uint32_t(y)) << 32 | uint32_t(x)) + 0x632BE59BD9B4E019ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * 0x1.0p-53;
}

Image renderFrame(const Camera& camera, const LoadedScene& scene, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats)
{
    return renderFrame(camera, makePlan(scene), film, opts, stats);
}

Image renderFrame(const Camera& camera, const RenderPlan& plan, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats)
{
    const IntegratorDesc& integ = plan.integrator;
    FrameResources resources(plan, stats);
    const LayeredContext& lc = resources.lc;
    const auto [y0, y1] = opts.rows(camera.height);
    if (plan.kernel == RayKernel::Slices && !film.aovs.empty())
        throw UsageError("--aov: the layers come from camera rays; --integrator slices composites in object order (use exact or march)");
    if (plan.kernel == RayKernel::Slices) {  // object order: the whole frame, then the rows asked for
        Image whole = renderSlices(camera, plan, film, opts, stats);
        return y0 == 0 && y1 == camera.height ? whole : cropRows(whole, y0, y1);
    }
    const size_t nPixels = size_t(camera.width) * size_t(std::max(0, y1 - y0));
    AovFrame aov(film.aovs, nPixels);
    const RayContext* one = lc.layers.size() == 1 ? &lc.layers[0] : nullptr;
    const bool singleScatter = plan.scattering && !plan.multipleScattering;
    const ExactKernel kernel = plan.kernel == RayKernel::ClosedForm
                                   ? chooseExactKernel(plan.emission, singleScatter, plan.colored)
                                   : nullptr;
    // The same ray without in-scattering (the emission AOV).
    const ExactKernel unlitKernel = plan.kernel == RayKernel::ClosedForm ? chooseExactKernel(plan.emission, false, false) : nullptr;
    const double inf = std::numeric_limits<double>::infinity();
    // Emission, transmittance and (without random walks) single scattering along one camera ray, up to tmax.
    auto camera1 = [&](const glm::dvec3& o, const glm::dvec3& d, bool scatter, double jitter, double tmax, double dt,
                       WalkCounters& counters) {
        switch (plan.kernel) {
        case RayKernel::Background: return RayResult{};
        case RayKernel::ClosedForm: return (scatter ? kernel : unlitKernel)(*one, o, d, 0.0, tmax, counters);
        case RayKernel::Layered: return traceLayers(lc, o, d, scatter, counters, tmax);
        case RayKernel::March:
            return integrateMarch(*one->vol, integ.filter, one->m, o, d, 0.0, tmax, integ.threshold, integ.step, jitter, counters);
        case RayKernel::LayeredMarch: return marchLayers(lc, o, d, integ.step, jitter, scatter, counters, tmax);
        case RayKernel::Projection: return projectRay(*one->vol, integ.filter, plan.projection, o, d, counters);
        case RayKernel::PreIntegrated: return preintegratedMarch(lc, *resources.table, o, d, jitter, counters);
        case RayKernel::MotionMarch:
            return marchMoving(lc, plan.velocities, o, d, integ.step, jitter, dt, scatter, counters, tmax);
        case RayKernel::Slices: break;  // object order: renderSlices
        case RayKernel::Isosurface: break;  // with its layers, below
        }
        return RayResult{};
    };
    // Multiple scattering: spp stratified samples per pixel; each takes the emission and the transmittance
    // from the camera kernel and the scattered light from one random walk.
    bool grey = true;
    glm::dvec3 albedo(0.0);  // the absorbing layers' mean sigma_s / sigma_t (the albedo AOV of the volumes)
    int absorbing = 0;
    for (const RayContext& c : lc.layers) {
        if (!c.medium->absorbs()) continue;
        const glm::dvec3 &t = c.m.sigmaT, &s = c.m.sigmaS;
        grey = grey && t.x == t.y && t.x == t.z && s.x == s.y && s.x == s.z;
        if (c.proportional) albedo += glm::dvec3(t.x > 0 ? s.x / t.x : 0.0, t.y > 0 ? s.y / t.y : 0.0, t.z > 0 ? s.z / t.z : 0.0);
        ++absorbing;
    }
    if (absorbing) albedo /= double(absorbing);
    WalkSettings walk;
    walk.bounces = integ.bounces;
    walk.environment = plan.environment;
    const Surfaces* surfaces = plan.surfaces.get();
    LayeredContext exactLc = lc;  // the depth AOV's transmittance: exact shadow-style rays
    for (RayContext& c : exactLc.layers) c.shadowStep = 0.0;
    // One camera ray: the volumes up to the first surface, then the surface (its radiance, or a holdout);
    // with `rng`, one random walk. Adds its share to the AOVs in `a`.
    auto trace = [&](const glm::dvec3& o, const glm::dvec3& d, bool scatter, double jitter, Rng* rng, WalkCounters& counters,
                     AovSample* a, double dt) {
        MeshHit hit;
        if (surfaces) hit = surfaces->intersect(o, d, 0.0, inf);
        RayResult r = camera1(o, d, scatter, jitter, hit.t, dt, counters);
        if (a) {
            if (scatter && plan.emission && (aov.emission || aov.direct)) {
                const RayResult e = camera1(o, d, false, jitter, hit.t, dt, counters);
                a->emission += e.L;
                a->direct += r.L - e.L;
            } else if (scatter) {
                a->direct += r.L;
            } else {
                a->emission += r.L;
            }
        }
        if (rng) {
            WalkSettings ws = walk;
            ws.channel = grey ? -1 : int(rng->next() % 3u);
            glm::dvec3 first(0.0);
            const glm::dvec3 w = walkRadiance(lc, ws, o, d, *rng, counters, a ? &first : nullptr);
            r.L += w;
            if (a) {
                a->direct += first;
                a->indirect += w - first;
            }
        }
        if (a) {
            a->T += r.T;
            a->albedo += (1.0 - r.T) * albedo;
        }
        if (std::isfinite(hit.t)) {
            const SurfaceMaterial& m = surfaces->materials[size_t(hit.material)];
            if (m.holdout) {
                r.H += r.T;
            } else {
                const glm::dvec3 S = r.T * meshRadiance(*surfaces, hit, lc, o + hit.t * d, d, plan.environment, counters);
                r.L += S;
                if (a) {
                    a->direct += S;
                    a->albedo += r.T * m.color;
                }
            }
            r.T = glm::dvec3(0.0);
        }
        return r;
    };
    Image img = renderTiles(camera.width, camera.height, plan.environment, film, opts, stats,
                            [&](int x, int y, WalkCounters& counters) {
        const bool marched = plan.kernel == RayKernel::March || plan.kernel == RayKernel::LayeredMarch ||
                             plan.kernel == RayKernel::PreIntegrated || plan.kernel == RayKernel::MotionMarch;
        const double jitter = marched ? pixelJitter(integ.seed, x, y) : 0.0;
        const size_t i = size_t(y - y0) * size_t(camera.width) + size_t(x);
        const uint64_t before = counters.cells + counters.samples;
        AovSample sum;
        AovSample* a = aov.averaged() ? &sum : nullptr;
        RayResult res;
        glm::dvec3 o, d;
        camera.ray(x + 0.5, y + 0.5, o, d);
        IsoHit iso;
        if (plan.multipleScattering) {
            res = stratifiedPixel(camera, integ, x, y, [&](const glm::dvec3& so, const glm::dvec3& sd, Rng& rng) {
                return trace(so, sd, false, jitter, &rng, counters, a, 0.0);
            });
            if (a) sum.scale(1.0 / integ.spp);
        } else if (plan.kernel == RayKernel::Isosurface) {
            const Volume& v = *one->vol;
            const double step = integ.type == IntegratorType::March
                                    ? integ.step * std::min(v.voxelSize.x, std::min(v.voxelSize.y, v.voxelSize.z))
                                    : 0.0;
            res = traceIsosurfaces(v, integ.filter, plan.isosurfaces, plan.shading, o, d, integ.threshold, counters, &iso, step,
                                   pixelJitter(integ.seed, x, y));
            if (a) {
                sum.T = res.T;
                sum.direct = res.L;
            }
        } else if (plan.motionBlur) {
            // Times stratified over the shutter, shifted per pixel (one shift for all strata); each sample
            // with the camera and the volumes at its time.
            const MotionBlurDesc& mb = *plan.motionBlur;
            const double shift = pixelJitter(integ.seed ^ 0x6d6f74696f6eull, x, y);
            res.T = glm::dvec3(0.0);
            for (int s = 0; s < mb.samples; ++s) {
                const double tf = mb.open + (s + shift) / mb.samples * (mb.close - mb.open);  // frames
                glm::dvec3 so = o, sd = d;
                if (opts.cameraAt) opts.cameraAt(tf).ray(x + 0.5, y + 0.5, so, sd);
                const RayResult r = trace(so, sd, singleScatter, jitter, nullptr, counters, a, tf / mb.fps);
                res.L += r.L;
                res.T += r.T;
                res.H += r.H;
            }
            res.L /= double(mb.samples);
            res.T /= double(mb.samples);
            res.H /= double(mb.samples);
            if (a) sum.scale(1.0 / mb.samples);
        } else {
            res = trace(o, d, singleScatter, jitter, nullptr, counters, a, 0.0);
        }
        if (!aov.empty()) {
            // Depth, normal and position from the pixel's centre ray.
            double t = inf;
            glm::dvec3 normal(0.0);
            if (plan.kernel == RayKernel::Isosurface) {
                t = iso.t;
                normal = iso.normal;
            } else if (aov.depth || aov.normal || aov.position) {
                MeshHit hit;
                if (surfaces) hit = surfaces->intersect(o, d, 0.0, inf);
                t = volumeDepth(exactLc, o, d, hit.t, counters);
                if (std::isfinite(hit.t) && t >= hit.t) normal = hit.normal;
            }
            aov.store(i, sum, t, t * glm::dot(d, camera.forward()), o + t * d, normal, double(counters.cells + counters.samples - before));
        }
        return res;
    });
    stats.seconds += stats.cacheSeconds + resources.tableSeconds;
    img.channels = aov.take();
    return img;
}

Image cropRows(const Image& frame, int y0, int y1)
{
    Image part(frame.width, y1 - y0);
    part.displayWidth = frame.width;
    part.displayHeight = frame.height;
    part.originY = y0;
    const size_t row = size_t(frame.width);
    std::copy(frame.rgba.begin() + ptrdiff_t(4 * row * size_t(y0)), frame.rgba.begin() + ptrdiff_t(4 * row * size_t(y1)), part.rgba.begin());
    for (const ImageChannel& c : frame.channels)
        part.channels.push_back({c.name, std::vector<float>(c.values.begin() + ptrdiff_t(row * size_t(y0)), c.values.begin() + ptrdiff_t(row * size_t(y1)))});
    part.attributes = frame.attributes;
    part.worldToCamera = frame.worldToCamera;
    return part;
}

RayResult stratifiedPixel(const Camera& camera, const IntegratorDesc& integ, int x, int y, const SampleFn& sample)
{
    const int spp = integ.spp, n = int(std::ceil(std::sqrt(double(spp))));
    const double rows = std::ceil(double(spp) / n);
    RayResult sum;
    sum.T = glm::dvec3(0.0);
    for (int s = 0; s < spp; ++s) {
        Rng rng(integ.seed, (uint64_t(uint32_t(y)) << 32 | uint32_t(x)) * 4096u + uint64_t(s));
        double jx = (s % n + rng.uniform()) / n, jy = (s / n + rng.uniform()) / rows;
        glm::dvec3 o, d;
        camera.ray(x + jx, y + jy, o, d);
        RayResult r = sample(o, d, rng);
        sum.L += r.L;
        sum.T += r.T;
        sum.H += r.H;
    }
    sum.L /= double(spp);
    sum.T /= double(spp);
    sum.H /= double(spp);
    return sum;
}

Image renderTiles(int width, int height, const glm::dvec3& environment, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats, const PixelFn& pixel)
{
    auto start = std::chrono::steady_clock::now();
    const auto [y0, y1] = opts.rows(height);
    Image img(width, std::max(0, y1 - y0));
    if (y0 != 0 || y1 != height) {
        img.displayWidth = width;
        img.displayHeight = height;
        img.originY = y0;
    }
    const glm::dvec4& bg = film.background;
    const int tile = 16;
    const int tilesX = (width + tile - 1) / tile, tileY0 = y0 / tile, tilesY = (y1 + tile - 1) / tile;
    Progress progress("rendering", long(tilesX) * std::max(0, tilesY - tileY0), opts.progress);
    const int step = std::max(1, opts.pixelStep);
    WalkCounters total;
    std::mutex totalMutex;
    auto body = [&](const tbb::blocked_range2d<int>& r) {
        WalkCounters counters;
        for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty) {
            for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx) {
                for (int y = std::max(y0, ty * tile); y < std::min(y1, (ty + 1) * tile); ++y) {
                    if (step > 1 && y % step != step / 2) continue;
                    for (int x = tx * tile; x < std::min(width, (tx + 1) * tile); ++x) {
                        if (step > 1 && x % step != step / 2) continue;
                        RayResult res = pixel(x, y, counters);
                        float* p = img.pixel(x, y - y0);
                        // What a holdout hides (H) shows neither the background nor alpha.
                        const double tAvg = (res.T.x + res.T.y + res.T.z) / 3.0, hAvg = (res.H.x + res.H.y + res.H.z) / 3.0;
                        for (int c = 0; c < 3; ++c) p[c] = float(res.L[c] + res.T[c] * (environment[c] + bg[c] * bg.w));
                        p[3] = float(1.0 - tAvg - hAvg + tAvg * bg.w);
                    }
                }
                progress.advance();
            }
        }
        std::lock_guard<std::mutex> lock(totalMutex);
        total.add(counters);
    };
    const auto pixelStart = std::chrono::steady_clock::now();
    tbb::task_arena arena(opts.threads > 0 ? opts.threads : tbb::task_arena::automatic);
    if (y1 > y0) arena.execute([&] { tbb::parallel_for(tbb::blocked_range2d<int>(tileY0, tilesY, 1, 0, tilesX, 1), body); });
    stats.pixelSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - pixelStart).count();
    progress.finish();
    stats.rays += step > 1 ? uint64_t((width - step / 2 + step - 1) / step) * uint64_t((height - step / 2 + step - 1) / step)
                           : uint64_t(width) * uint64_t(std::max(0, y1 - y0));
    stats.cells += total.cells;
    stats.nodes += total.nodes;
    stats.samples += total.samples;
    stats.shadowRays += total.shadowRays;
    stats.inscatter += total.inscatter;
    stats.cacheLookups += total.cacheLookups;
    stats.emissionLookups += total.emissionLookups;
    stats.colorLookups += total.colorLookups;
    stats.inscatterLimited += total.inscatterLimited;
    stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return img;
}

} // namespace brume
