// The transmittance cache's two builds (render/shadow_cache.h) against exact shadow rays: the sweep is exact
// where the density integral is linear across the lattice planes it interpolates on (a linear field away
// from its shadow edges, a light along an axis), and its error elsewhere is of the ray build's order. Also
// the cache's lookups, its reuse across a plan's frames, and marched shadow rays.
#include "brume/render/integrator.h"
#include "brume/render/medium.h"
#include "brume/render/renderer.h"
#include "brume/render/shadow_cache.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace brume;

namespace {

RayContext contextFor(const Volume& vol, Filter filter)
{
    RayContext ctx;
    ctx.vol = &vol;
    ctx.filter = filter;
    ctx.m.sigmaT = glm::dvec3(1.0);
    ctx.m.sigmaS = glm::dvec3(0.5);
    ctx.proportional = true;
    ctx.threshold = 0.0;
    return ctx;
}

// An n^3 cube of voxels with values uniform in [lo, hi), each voxel kept with probability `keep`.
Volume randomCube(int n, uint32_t seed, float lo, float hi, float keep = 1.f)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    GridBuilder b(1.0);
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z)
                if (keep >= 1.f || u(rng) < keep) b.setVoxel({x, y, z}, lo + (hi - lo) * u(rng));
    return b.build();
}

Light sunAlong(const glm::dvec3& direction)
{
    Light l;
    l.direction = glm::normalize(direction);
    return l;
}

double exactD(const RayContext& ctx, const glm::dvec3& p, const glm::dvec3& direction)
{
    WalkCounters c;
    glm::dvec3 w = glm::dvec3(ctx.vol->worldFromIndex * glm::dvec4(p, 1.0));
    return shadowDensityIntegral(ctx, w, -glm::normalize(direction), std::numeric_limits<double>::infinity(), c);
}

} // namespace

// A box lit obliquely from above, its density linear in x and y: with the trilinear filter the density is
// that linear function, so for points whose light ray leaves through the top D(p) is linear across every
// lattice plane (at fixed z the ray's density integral is linear in x and y) and the bilinear stencil is
// exact; the sweep's chain stays exact for points whose dependency cone (it widens by one lattice step per
// leaf of light path) keeps clear of the side faces. With the nearest filter the density is piecewise
// constant, so the same holds for a constant box. 1e-4: the float storage of D (6e-8 relative of D <= 40, a
// few times along a chain of at most 7 leaves). A wrong stencil weight or a missed leaf order is off by far
// more (a weight swapped between the two lateral axes fails at the first point).
TEST(ShadowCache, SweepIsExactWhereTheDensityIntegralIsLinearAcrossTheLattice)
{
    const int n = 64;
    const glm::dvec3 dir = glm::normalize(glm::dvec3(-0.3, -0.2, -0.9));  // travelling down: the light is above +z
    const glm::dvec3 toLight = -dir;
    for (Filter f : {Filter::Trilinear, Filter::Nearest}) {
        GridBuilder b(1.0);
        for (int x = 0; x < n; ++x)
            for (int y = 0; y < n; ++y)
                for (int z = 0; z < n; ++z)
                    b.setVoxel({x, y, z}, f == Filter::Trilinear ? 0.2f + 0.01f * float(x) + 0.006f * float(y) : 0.5f);
        Volume vol = b.build();
        RayContext ctx = contextFor(vol, f);
        for (int stride : {1, 2}) {
            WalkCounters c;
            ShadowCache sweep(ctx, sunAlong(dir), stride, CacheBuild::Sweep, c);
            int checked = 0;
            for (int x = 0; x < n; x += stride)
                for (int y = 0; y < n; y += stride)
                    for (int z = 0; z < n - 8; z += stride) {
                        // Where the ray leaves through the top (z = n - 1, the last voxel centre), and how far
                        // the cone around it stays from the side faces.
                        const double t = (n - 1 - z) / toLight.z;
                        const double ex = x + t * toLight.x, ey = y + t * toLight.y, cone = t / 8.0 + 2.0 * stride + 1.0;
                        if (ex - cone < 0 || ex + cone > n - 1 || ey - cone < 0 || ey + cone > n - 1) continue;
                        const glm::dvec3 p(x, y, z);
                        ASSERT_NEAR(sweep.densityIntegral(p), exactD(ctx, p, dir), 1e-4)
                            << "stride " << stride << " filter " << int(f) << " at " << x << "," << y << "," << z;
                        ++checked;
                    }
            EXPECT_GT(checked, 1000 / (stride * stride * stride)) << stride;
        }
    }
}

// A light along a lattice axis puts q on a lattice point: no interpolation, so the sweep equals the exact
// rays on any density (a random field here) to the float storage of the values (2e-6 relative: the chain
// adds a stored float per leaf).
TEST(ShadowCache, SweepEqualsRaysForALightAlongAnAxis)
{
    Volume vol = randomCube(40, 7, 0.f, 1.f, 0.8f);
    for (const glm::dvec3 dir : {glm::dvec3(0, 0, -1), glm::dvec3(1, 0, 0), glm::dvec3(0, -1, 0)}) {
        RayContext ctx = contextFor(vol, Filter::Trilinear);
        WalkCounters c;
        ShadowCache sweep(ctx, sunAlong(dir), 1, CacheBuild::Sweep, c), rays(ctx, sunAlong(dir), 1, CacheBuild::Rays, c);
        for (int x = 0; x < 40; x += 3)
            for (int y = 0; y < 40; y += 3)
                for (int z = 0; z < 40; z += 3) {
                    const glm::dvec3 p(x, y, z);
                    const double e = rays.densityIntegral(p);
                    ASSERT_NEAR(sweep.densityIntegral(p), e, 2e-6 * std::max(1.0, e)) << x << "," << y << "," << z;
                }
    }
}

// On a random field lit obliquely the sweep interpolates at every leaf step; its error against exact rays
// stays of the order of the ray build's own interpolation error between lattice points (measured here:
// about 1.25 times it in RMS). 3x the ray build's RMS is the bound: a sweep whose chain drifted (a stencil
// weight off by a few percent) exceeds it.
TEST(ShadowCache, SweepErrorOnARandomFieldIsOfTheOrderOfTheLatticeInterpolation)
{
    std::mt19937 rng(11);
    Volume vol = randomCube(48, 11, 0.3f, 0.7f);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(-0.5, -0.35, -0.8));
    RayContext ctx = contextFor(vol, Filter::Trilinear);
    WalkCounters c;
    ShadowCache sweep(ctx, sunAlong(dir), 1, CacheBuild::Sweep, c), rays(ctx, sunAlong(dir), 1, CacheBuild::Rays, c);
    double sumSweep = 0.0, sumRays = 0.0;
    int count = 0;
    std::uniform_real_distribution<double> pos(1.0, 46.0);
    for (int k = 0; k < 4000; ++k) {
        const glm::dvec3 p(pos(rng), pos(rng), pos(rng));
        const double e = exactD(ctx, p, dir);
        sumSweep += std::pow(sweep.densityIntegral(p) - e, 2);
        sumRays += std::pow(rays.densityIntegral(p) - e, 2);
        ++count;
    }
    const double rmsSweep = std::sqrt(sumSweep / count), rmsRays = std::sqrt(sumRays / count);
    std::printf("RMS error of D: sweep %.3g, rays %.3g\n", rmsSweep, rmsRays);
    EXPECT_GT(rmsRays, 0.0);
    EXPECT_LT(rmsSweep, 3.0 * rmsRays);
}

// The lookups: densityIntegral is the trilinear blend of the lattice values around the point, and
// dualCellCorners gives the same values the frame's cached cells integrate (stride 1 and 2). 1e-5
// relative: float lattice values blended in double, against the same blend done here.
TEST(ShadowCache, LookupsAreTheTrilinearBlendOfTheLattice)
{
    std::mt19937 rng(5);
    Volume vol = randomCube(32, 5, 0.f, 1.f);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(-0.4, -0.7, -0.3));
    RayContext ctx = contextFor(vol, Filter::Trilinear);
    for (int stride : {1, 2}) {
        WalkCounters c;
        ShadowCache cache(ctx, sunAlong(dir), stride, CacheBuild::Sweep, c);
        std::uniform_real_distribution<double> pos(0.0, 30.0);
        for (int k = 0; k < 500; ++k) {
            const glm::dvec3 p(pos(rng), pos(rng), pos(rng));
            const glm::dvec3 lo = glm::floor(p / double(stride)) * double(stride), f = (p - lo) / double(stride);
            double blend = 0.0;
            for (int q = 0; q < 8; ++q) {
                const glm::dvec3 corner = lo + double(stride) * glm::dvec3(q >> 2, (q >> 1) & 1, q & 1);
                const double w = ((q >> 2) ? f.x : 1 - f.x) * (((q >> 1) & 1) ? f.y : 1 - f.y) * ((q & 1) ? f.z : 1 - f.z);
                blend += w * cache.densityIntegral(corner);
            }
            ASSERT_NEAR(cache.densityIntegral(p), blend, 1e-5 * std::max(1.0, blend)) << stride << " " << k;
            const Coord ijk{int(std::floor(p.x)), int(std::floor(p.y)), int(std::floor(p.z))};
            float corners[8];
            ASSERT_TRUE(cache.dualCellCorners(ijk, corners));
            for (int q = 0; q < 8; ++q) {
                const glm::dvec3 at(ijk.x + (q >> 2), ijk.y + ((q >> 1) & 1), ijk.z + (q & 1));
                ASSERT_NEAR(corners[q], cache.densityIntegral(at), 1e-5 * std::max(1.0, double(corners[q]))) << stride << " " << q;
            }
        }
    }
}

// Marched shadow rays: on a field with no constant range (every slot is sampled) the march is exactly the
// sum of h times the filtered density at (k + jitter) h, here summed by brute force with densityAtCell (1e-9
// relative: the same samples summed in another order); through a box of tiles (one constant range) it is
// the exact integral whatever the step (1e-12).
TEST(MarchedShadows, SampleTheLeavesAndTakeConstantRangesWhole)
{
    std::mt19937 rng(3);
    Volume vol = randomCube(24, 3, 0.1f, 1.f);
    const glm::dvec3 toLight = glm::normalize(glm::dvec3(0.4, 0.3, 0.85));
    for (Filter f : {Filter::Trilinear, Filter::Nearest}) {
        RayContext ctx = contextFor(vol, f);
        ctx.shadowStep = 2.5;
        for (int k = 0; k < 50; ++k) {
            std::uniform_real_distribution<double> pos(2.0, 20.0);
            const glm::dvec3 o(pos(rng), pos(rng), pos(rng));
            WalkCounters c;
            const double marched = shadowDensityIntegral(ctx, o, toLight, std::numeric_limits<double>::infinity(), c);
            const CellRay r = toCellRay(vol, f, o, toLight);
            const double h = ctx.shadowStep / glm::length(r.d), j = shadowJitter(o);
            double brute = 0.0;
            for (int s = 0; s < 1000; ++s) brute += h * densityAtCell(vol.tree, f, r.o + (s + j) * h * r.d);
            ASSERT_GT(c.samples, 0u);
            ASSERT_NEAR(marched, brute, 1e-9 * brute) << int(f) << " " << k;
        }
    }
    GridBuilder t(1.0);
    t.fillBox({-64, -64, -64}, {63, 63, 63}, 0.5f);
    Volume box = t.build();
    RayContext ctx = contextFor(box, Filter::Nearest);
    ctx.shadowStep = 3.0;
    WalkCounters c;
    const double D = shadowDensityIntegral(ctx, glm::dvec3(0.3, 0.2, 0.1), glm::dvec3(0, 0, 1), std::numeric_limits<double>::infinity(), c);
    EXPECT_NEAR(D, 0.5 * (63.5 - 0.1), 1e-12);
    EXPECT_EQ(c.samples, 0u);
}

// A plan's later frames reuse the caches its first frame built (a turntable: the camera moves, the grid and
// the light do not), and render the same pixels as a frame that builds its own.
TEST(ShadowCache, LaterFramesOfAPlanReuseItsCaches)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 20; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, 0.1f + 0.04f * float((x + 2 * y + 3 * z) % 7));
    Volume vol = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.05);
    m.sigmaS = glm::dvec3(0.3);
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(-0.3, -0.5, -0.8));
    IntegratorDesc integ;
    integ.shadowCache = true;
    const RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {sun}, integ));
    Camera cam = brume::test::orthoDown(8);
    RenderStats first, second, fresh;
    const Image a = renderFrame(cam, plan, FilmDesc{}, {2, false}, first);
    const Image again = renderFrame(cam, plan, FilmDesc{}, {2, false}, second);
    const Image own = renderFrame(cam, makePlan(LoadedScene::single(&vol, m, {sun}, integ)), FilmDesc{}, {2, false}, fresh);
    EXPECT_GT(first.cacheSeconds, 0.0);
    EXPECT_GT(second.cacheLookups, 0u);
    EXPECT_EQ(second.cacheRays, 0u);
    EXPECT_EQ(second.cacheSeconds, 0.0);
    EXPECT_EQ(again.rgba, a.rgba);
    EXPECT_EQ(own.rgba, a.rgba);
}

// A point light's cache (exact rays from every lattice point to the light) in a box of voxels: along a ray
// that passes at least r = 14 voxels from the light, D = rho * distance is interpolated trilinearly
// between voxel centres, off by at most rho * 3 / (8 r) (h^2 / 8 times the distance's second derivative,
// 1 / r across, on each of three axes), so the light is within sigma_t * that = 2.7e-3 relative of exact
// shadow rays' (and well below it where the light is farther). 3e-3.
TEST(ShadowCache, PointLightCacheAgreesWithExactShadowRays)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 40; ++x)
        for (int y = 0; y < 40; ++y)
            for (int z = 0; z < 40; ++z) b.setVoxel({x, y, z}, 0.4f);
    Volume vol = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.05);
    m.sigmaS = glm::dvec3(0.2);
    LightDesc bulb;
    bulb.type = LightDesc::Type::Point;
    bulb.position = {26.3, 25.1, 20.7};
    bulb.intensity = 200;
    IntegratorDesc integ;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {8.5, 12.5, 80};
    cam.lookAt = {8.5, 12.5, 0};
    cam.orthoWidth = 1e-3;  // one ray along -z at x = 8.5, y = 12.5: 21.9 voxels from the light's column
    cam.width = cam.height = 1;
    cam.prepare();
    RenderStats exactStats, cacheStats;
    const Image exact = renderFrame(cam, makePlan(LoadedScene::single(&vol, m, {bulb}, integ)), FilmDesc{}, {1, false}, exactStats);
    integ.shadowCache = true;
    const Image cached = renderFrame(cam, makePlan(LoadedScene::single(&vol, m, {bulb}, integ)), FilmDesc{}, {1, false}, cacheStats);
    EXPECT_GT(cacheStats.cacheLookups, 0u);
    EXPECT_GT(cacheStats.cacheRays, 0u);
    EXPECT_LT(cacheStats.shadowRays * 10, exactStats.shadowRays);
    const double e = exact.pixel(0, 0)[0], k = cached.pixel(0, 0)[0];
    ASSERT_GT(e, 1e-4);
    EXPECT_NEAR(k, e, 3e-3 * e);
    std::printf("point light cache: %.9g, exact shadows %.9g, relative %.2g\n", k, e, std::abs(k - e) / e);
}
