#include "brume/render/slices.h"
#include "brume/core/progress.h"
#include "brume/render/renderer.h"
#include "brume/traverse/hdda.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

namespace brume {
namespace {

struct PixelRay {
    glm::dvec3 o, d;
    double perDepth = 1.0;  // ray length per unit of depth along the view direction (1 / cos)
    double t0 = 0.0, t1 = -1.0;  // inside the layers' box
    RayResult acc;  // back to front: L over what lies behind, T the product of the slices so far
};

// The ray's parameter range inside the box [lo, hi) (t1 < t0: it misses), by the walker's own clip.
void clipPixelRay(PixelRay& p, const glm::dvec3& lo, const glm::dvec3& hi)
{
    p.t0 = 0.0;
    p.t1 = std::numeric_limits<double>::infinity();
    if (!clipToBox(p.o, p.d, lo, hi, p.t0, p.t1)) p.t1 = -1.0;
}

} // namespace

Image renderSlices(const Camera& camera, const RenderPlan& plan, const FilmDesc& film, const RenderOptions& opts,
                   RenderStats& stats, double jitter)
{
    auto start = std::chrono::steady_clock::now();
    const LayeredContext lc = frameContext(plan);
    const glm::dvec3 f = camera.forward();
    glm::dvec3 lo(1e300), hi(-1e300);
    double cellsPerDepth = 0.0;  // cells of the finest layer per unit depth along f
    for (const Layer& l : plan.layers) {
        glm::dvec3 a, b;
        l.vol->densityBoundsWorld(plan.integrator.filter == Filter::Trilinear, a, b);
        lo = glm::min(lo, a);
        hi = glm::max(hi, b);
        cellsPerDepth = std::max(cellsPerDepth, glm::length(glm::dmat3(l.vol->indexFromWorld) * f));
    }
    const double spacing = plan.integrator.step / cellsPerDepth;
    // The slices' depth range: the box's corners along f, from the camera plane.
    double zmin = 1e300, zmax = -1e300;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p((c & 4) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 1) ? hi.z : lo.z);
        const double z = glm::dot(p - camera.eye, f);
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
    }
    const long kFirst = long(std::ceil(std::max(0.0, zmin) / spacing - jitter)), kLast = long(std::floor(zmax / spacing - jitter));

    const int W = camera.width, H = camera.height, band = 8;
    std::vector<RayResult> result(size_t(W) * size_t(H));
    const int bands = (H + band - 1) / band;
    Progress progress("slicing", bands, opts.progress);
    WalkCounters total;
    std::mutex totalMutex;
    tbb::task_arena arena(opts.threads > 0 ? opts.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(0, bands, [&](int bi) {
            WalkCounters counters;
            const int y0 = bi * band, y1 = std::min(H, y0 + band);
            std::vector<PixelRay> px(size_t(W) * size_t(y1 - y0));
            for (int y = y0; y < y1; ++y)
                for (int x = 0; x < W; ++x) {
                    PixelRay& p = px[size_t(y - y0) * size_t(W) + size_t(x)];
                    camera.ray(x + 0.5, y + 0.5, p.o, p.d);
                    p.perDepth = 1.0 / glm::dot(p.d, f);
                    clipPixelRay(p, lo, hi);
                }
            std::vector<double> values(plan.layers.size());
            // Object order: each slice, far to near, adds its contribution to every pixel of the band.
            for (long k = kLast; k >= kFirst; --k) {
                const double depth = (double(k) + jitter) * spacing;
                for (PixelRay& p : px) {
                    const double t = depth * p.perDepth;
                    if (t < p.t0 || t > p.t1) continue;
                    const glm::dvec3 x = p.o + t * p.d;
                    for (size_t v = 0; v < plan.layers.size(); ++v) {
                        const Volume& vol = *plan.layers[v].vol;
                        glm::dvec3 q = glm::dvec3(vol.indexFromWorld * glm::dvec4(x, 1.0));
                        if (lc.filter == Filter::Nearest) q += 0.5;
                        values[v] = densityAtCell(vol.tree, lc.filter, q);
                    }
                    ++counters.samples;
                    const SampleOptics s = sampleOptics(lc, values.data(), x, p.d, counters);
                    glm::dvec3 own, Tp;
                    closeStep(s, spacing * p.perDepth, own, Tp);
                    p.acc.L = own + Tp * p.acc.L;
                    p.acc.T *= Tp;
                }
            }
            for (int y = y0; y < y1; ++y)
                for (int x = 0; x < W; ++x) result[size_t(y) * size_t(W) + size_t(x)] = px[size_t(y - y0) * size_t(W) + size_t(x)].acc;
            progress.advance();
            std::lock_guard<std::mutex> lock(totalMutex);
            total.add(counters);
        });
    });
    progress.finish();
    stats.samples += total.samples;
    stats.emissionLookups += total.emissionLookups;
    stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    RenderOptions quiet = opts;
    quiet.progress = false;
    return renderTiles(W, H, plan.environment, film, quiet, stats,
                       [&](int x, int y, WalkCounters&) { return result[size_t(y) * size_t(W) + size_t(x)]; });
}

} // namespace brume
