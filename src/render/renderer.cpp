#include "brume/render/renderer.h"
#include "brume/core/progress.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>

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

Image renderFrame(const Camera& camera, const Volume* vol, const MediumDesc& medium, const IntegratorDesc& integ,
                  const FilmDesc& film, const RenderOptions& opts, RenderStats& stats)
{
    auto start = std::chrono::steady_clock::now();
    Image img(camera.width, camera.height);
    MediumCoeffs m;
    m.sigmaA = medium.sigmaA * medium.densityScale;
    m.emission = medium.emission * medium.densityScale;
    const glm::dvec4& bg = film.background;
    const int tile = 16;
    const int tilesX = (img.width + tile - 1) / tile, tilesY = (img.height + tile - 1) / tile;
    Progress progress("rendering", long(tilesX) * tilesY, opts.progress);
    std::atomic<uint64_t> cells{0}, nodes{0}, samples{0};

    auto body = [&](const tbb::blocked_range2d<int>& r) {
        WalkCounters counters;
        for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty) {
            for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx) {
                for (int y = ty * tile; y < std::min(img.height, (ty + 1) * tile); ++y) {
                    for (int x = tx * tile; x < std::min(img.width, (tx + 1) * tile); ++x) {
                        RayResult res;
                        if (vol) {
                            glm::dvec3 o, d;
                            camera.ray(x + 0.5, y + 0.5, o, d);
                            const double inf = std::numeric_limits<double>::infinity();
                            if (integ.type == IntegratorType::Exact)
                                res = integrateExact(*vol, integ.filter, m, o, d, 0.0, inf, integ.threshold, counters);
                            else
                                res = integrateMarch(*vol, integ.filter, m, o, d, 0.0, inf, integ.threshold, integ.step,
                                                     pixelJitter(integ.seed, x, y), counters);
                        }
                        float* p = img.pixel(x, y);
                        double tAvg = (res.T.x + res.T.y + res.T.z) / 3.0;
                        for (int c = 0; c < 3; ++c) p[c] = float(res.L[c] + res.T[c] * bg[c] * bg.w);
                        p[3] = float(1.0 - tAvg + tAvg * bg.w);
                    }
                }
                progress.advance();
            }
        }
        cells += counters.cells;
        nodes += counters.nodes;
        samples += counters.samples;
    };
    tbb::task_arena arena(opts.threads > 0 ? opts.threads : tbb::task_arena::automatic);
    arena.execute([&] { tbb::parallel_for(tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1), body); });
    progress.finish();
    stats.rays += uint64_t(img.width) * uint64_t(img.height);
    stats.cells += cells;
    stats.nodes += nodes;
    stats.samples += samples;
    stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return img;
}

} // namespace brume
