#include "brume/render/renderer.h"
#include "brume/core/error.h"
#include "brume/core/progress.h"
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

namespace {
bool positive(const glm::dvec3& v) { return v.x > 0.0 || v.y > 0.0 || v.z > 0.0; }
std::string rgb(const glm::dvec3& v)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "%g,%g,%g", v.x, v.y, v.z);
    return buf;
}
} // namespace

ChosenCoefficients chooseCoefficients(const Volume& vol, bool trilinear, bool lit)
{
    ChosenCoefficients c;
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(trilinear, lo, hi);
    c.extent = (hi.x - lo.x + hi.y - lo.y + hi.z - lo.z) / 3.0;
    c.meanDensity = vol.tree.meanDensity();
    if (!(c.extent > 0.0) || !(c.meanDensity > 0.0)) return c;
    c.sigmaT = kChosenDepth / (c.meanDensity * c.extent);
    c.sigmaS = lit ? kChosenAlbedo * c.sigmaT : 0.0;
    c.sigmaA = c.sigmaT - c.sigmaS;
    return c;
}

LightDesc defaultKeyLight(const Camera& cam)
{
    // Travelling right, down and away from the camera: lit from the upper left, the shadows falling to the
    // lower right, as a portrait's key light.
    glm::dvec3 forward = glm::normalize(cam.lookAt - cam.eye);
    glm::dvec3 right = glm::normalize(glm::cross(forward, cam.up)), up = glm::cross(right, forward);
    LightDesc l;
    l.direction = glm::normalize(0.55 * right - 0.6 * up + 0.58 * forward);
    l.color = kKeyColor;
    l.intensity = kKeyIntensity;
    return l;
}

RenderPlan makePlan(const MediumDesc& medium, const std::vector<LightDesc>& lights, const IntegratorDesc& integ,
                    bool hasDensity)
{
    RenderPlan plan;
    bool density = hasDensity && medium.densityScale > 0.0;
    int unused = 0;
    for (const LightDesc& l : lights) {
        glm::dvec3 radiance = l.color * l.intensity;
        if (!positive(radiance)) { ++unused; continue; }
        if (l.type == LightDesc::Type::Environment) { plan.environment += radiance; continue; }
        Light out;
        out.type = l.type == LightDesc::Type::Point ? Light::Type::Point : Light::Type::Directional;
        out.direction = glm::normalize(l.direction);
        out.position = l.position;
        out.radiance = radiance;
        plan.lights.push_back(out);
    }
    const bool fromGrids = !medium.emissionGrid.empty() || !medium.temperatureGrid.empty();
    plan.emission = density && positive(medium.emission) && !fromGrids;
    bool scatters = density && positive(medium.sigmaS);
    plan.scattering = scatters && !plan.lights.empty();
    plan.multipleScattering = scatters && integ.bounces > 0 && (!plan.lights.empty() || positive(plan.environment));
    auto& x = plan.explain;
    if (!density) x.push_back("volume: off (no density, or density_scale 0): every ray sees the background");
    else x.push_back(std::string("volume: on, ") + (integ.type == IntegratorType::Exact ? "exact" : "march") + " integrator, " +
                     (integ.filter == Filter::Trilinear ? "trilinear" : "nearest") + " filter");
    if (fromGrids)
        x.push_back("emission: from " +
                    (medium.emissionGrid.empty() ? std::string() : "emission grid '" + medium.emissionGrid + "'") +
                    (!medium.emissionGrid.empty() && !medium.temperatureGrid.empty() ? " and " : "") +
                    (medium.temperatureGrid.empty() ? std::string() : "temperature grid '" + medium.temperatureGrid + "' (blackbody)") +
                    ": each walked with its own DDA, 2-point Gauss-Legendre per cell against the exact transmittance");
    else
        x.push_back(plan.emission ? "emission: on (emission " + rgb(medium.emission) + ", proportional to density)"
                                  : std::string("emission: off (") + (density ? "emission is 0" : "no density") + "): no emission terms");
    if (plan.multipleScattering)
        x.push_back("multiple scattering: on (" + std::to_string(integ.bounces) + " bounces, " + std::to_string(integ.spp) +
                    " samples per pixel): delta-tracked random walks with per-node majorants, next-event estimation "
                    "with exact shadow rays to every light and the environment");
    else
        x.push_back(std::string("multiple scattering: off (") +
                    (integ.bounces == 0 ? "--bounces 0" : !scatters ? "sigma_s is 0 or no density" : "no light") +
                    "): no random walks");
    if (plan.multipleScattering)
        x.push_back("single scattering: part of the random walks");
    else if (plan.scattering)
        x.push_back("single scattering: on (sigma_s " + rgb(medium.sigmaS) + ", g " + std::to_string(medium.g) + ", " +
                    std::to_string(plan.lights.size()) + " light" + (plan.lights.size() == 1 ? "" : "s") +
                    "): in-scattering per cell exact in the camera's optical depth, the light's source exponential "
                    "between shadow rays, halved where it is not (to 1e-3 in its log), " +
                    (integ.shadowCache ? "directional lights from a transmittance cache" +
                                             (integ.shadowCacheStride > 1 ? " at every " + std::to_string(integ.shadowCacheStride) + "th voxel" : std::string()) +
                                             ", point lights by " +
                                             std::string(integ.shadowStep > 0 ? "marched" : "exact") + " shadow rays"
                     : integ.shadowStep > 0 ? "shadow rays marched at " + std::to_string(integ.shadowStep) + " voxels"
                                            : std::string("exact shadow rays")));
    else
        x.push_back(std::string("single scattering: off (") +
                    (!scatters ? "sigma_s is 0 or no density" : "no directional or point light delivers light") +
                    "): no shadow rays");
    x.push_back(positive(plan.environment)
                    ? "environment: on (" + rgb(plan.environment) + "): seen behind the volume" +
                          (plan.multipleScattering ? ", and scattered by the random walks"
                                                   : "; light scattered from it needs --bounces 1 or more")
                    : "environment: off (none): the film background is seen behind the volume");
    if (!medium.colorGrid.empty())
        x.push_back("colour: sigma_s multiplied by vec3 grid '" + medium.colorGrid + "'" +
                    (plan.scattering || plan.multipleScattering ? "" : " (unused: nothing scatters)"));
    if (unused) x.push_back("lights: " + std::to_string(unused) + " with zero colour or intensity ignored");
    if (fromGrids && integ.type == IntegratorType::March)
        throw UsageError("emission from grids is computed by the exact integrator only (use --integrator exact)");
    if ((plan.scattering || plan.multipleScattering) && integ.type == IntegratorType::March)
        throw UsageError("single scattering is computed by the exact integrator only (use --integrator exact)");
    return plan;
}

Image renderFrame(const Camera& camera, const Volume* vol, const MediumDesc& medium, const IntegratorDesc& integ,
                  const FilmDesc& film, const RenderOptions& opts, RenderStats& stats)
{
    RenderPlan plan = makePlan(medium, {}, integ, vol && vol->tree.hasDensity());
    return renderFrame(camera, vol, medium, plan, integ, film, opts, stats);
}

Image renderFrame(const Camera& camera, const Volume* vol, const MediumDesc& medium, const RenderPlan& plan,
                  const IntegratorDesc& integ, const FilmDesc& film, const RenderOptions& opts, RenderStats& stats)
{
    RayContext ctx;
    ctx.vol = vol;
    ctx.filter = integ.filter;
    ctx.threshold = integ.threshold;
    ctx.shadowStep = integ.shadowStep;
    ctx.lights = plan.lights;
    MediumCoeffs& m = ctx.m;
    m.sigmaS = medium.sigmaS * medium.densityScale;
    m.sigmaT = medium.sigmaA * medium.densityScale + m.sigmaS;
    m.emission = plan.emission ? medium.emission * medium.densityScale : glm::dvec3(0.0);
    m.g = medium.g;
    ctx.color = plan.color;
    const ExactKernel kernel =
        chooseExactKernel(plan.emission, plan.scattering && !plan.multipleScattering, plan.color != nullptr);
    std::vector<std::unique_ptr<ShadowCache>> caches;
    if (vol && plan.scattering && integ.shadowCache) {
        auto cacheStart = std::chrono::steady_clock::now();
        WalkCounters built;
        for (Light& l : ctx.lights) {
            if (l.type != Light::Type::Directional) continue;
            caches.push_back(std::make_unique<ShadowCache>(ctx, l.direction, integ.shadowCacheStride, built));
            l.cache = caches.back().get();
        }
        stats.cacheRays += built.shadowRays;
        stats.cacheSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - cacheStart).count();
    }
    // Multiple scattering: spp stratified samples per pixel; each takes the emission and the transmittance
    // from the exact kernel and the scattered light from one random walk.
    const bool grey = m.sigmaT.x == m.sigmaT.y && m.sigmaT.x == m.sigmaT.z && m.sigmaS.x == m.sigmaS.y &&
                      m.sigmaS.x == m.sigmaS.z;
    WalkSettings walk;
    walk.bounces = integ.bounces;
    walk.environment = plan.environment;
    auto emissionFromGrids = [&](const glm::dvec3& o, const glm::dvec3& d, OpticalDepthProfile& profile,
                                 WalkCounters& counters) {
        glm::dvec3 L(0.0);
        if (plan.emissionGrids.empty()) return L;
        CellRay dr = toCellRay(*vol, integ.filter, o, d);
        recordProfile(ctx, dr, profile, counters);
        for (const EmissionGrid& eg : plan.emissionGrids)
            L += gridEmission(eg, integ.filter, m.sigmaT, profile, dr, o, d, std::numeric_limits<double>::infinity(), counters);
        return L;
    };
    auto pathPixel = [&](int x, int y, OpticalDepthProfile& profile, WalkCounters& counters) {
        return stratifiedPixel(camera, integ, x, y, [&](const glm::dvec3& o, const glm::dvec3& d, Rng& rng) {
            RayResult ea = kernel(ctx, o, d, 0.0, std::numeric_limits<double>::infinity(), counters);
            ea.L += emissionFromGrids(o, d, profile, counters);
            WalkSettings ws = walk;
            ws.channel = grey ? -1 : int(rng.next() % 3u);
            ea.L += walkRadiance(ctx, ws, o, d, rng, counters);
            return ea;
        });
    };

    Image img = renderTiles(camera.width, camera.height, plan.environment, film, opts, stats,
                            [&](int x, int y, WalkCounters& counters, OpticalDepthProfile& profile) {
        RayResult res;
        if (!vol) return res;
        if (plan.multipleScattering) return pathPixel(x, y, profile, counters);
        glm::dvec3 o, d;
        camera.ray(x + 0.5, y + 0.5, o, d);
        const double inf = std::numeric_limits<double>::infinity();
        if (integ.type == IntegratorType::March)
            return integrateMarch(*vol, integ.filter, m, o, d, 0.0, inf, integ.threshold, integ.step,
                                  pixelJitter(integ.seed, x, y), counters);
        res = kernel(ctx, o, d, 0.0, inf, counters);
        res.L += emissionFromGrids(o, d, profile, counters);
        return res;
    });
    stats.seconds += stats.cacheSeconds;
    return img;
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
    }
    sum.L /= double(spp);
    sum.T /= double(spp);
    return sum;
}

Image renderTiles(int width, int height, const glm::dvec3& environment, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats, const PixelFn& pixel)
{
    auto start = std::chrono::steady_clock::now();
    Image img(width, height);
    const glm::dvec4& bg = film.background;
    const int tile = 16;
    const int tilesX = (width + tile - 1) / tile, tilesY = (height + tile - 1) / tile;
    Progress progress("rendering", long(tilesX) * tilesY, opts.progress);
    WalkCounters total;
    std::mutex totalMutex;
    auto body = [&](const tbb::blocked_range2d<int>& r) {
        WalkCounters counters;
        OpticalDepthProfile profile;  // reused by every ray of this task
        for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty) {
            for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx) {
                for (int y = ty * tile; y < std::min(height, (ty + 1) * tile); ++y) {
                    for (int x = tx * tile; x < std::min(width, (tx + 1) * tile); ++x) {
                        RayResult res = pixel(x, y, counters, profile);
                        float* p = img.pixel(x, y);
                        double tAvg = (res.T.x + res.T.y + res.T.z) / 3.0;
                        for (int c = 0; c < 3; ++c) p[c] = float(res.L[c] + res.T[c] * (environment[c] + bg[c] * bg.w));
                        p[3] = float(1.0 - tAvg + tAvg * bg.w);
                    }
                }
                progress.advance();
            }
        }
        std::lock_guard<std::mutex> lock(totalMutex);
        total.add(counters);
    };
    tbb::task_arena arena(opts.threads > 0 ? opts.threads : tbb::task_arena::automatic);
    arena.execute([&] { tbb::parallel_for(tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1), body); });
    progress.finish();
    stats.rays += uint64_t(width) * uint64_t(height);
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
