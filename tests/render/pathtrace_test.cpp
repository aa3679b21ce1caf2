// Random walks against exact answers, with statistical tests of stated confidence: ratio tracking and delta
// tracking against the exact transmittance through a heterogeneous grid, and a furnace.
#include "brume/render/pathtrace.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace brume;
using namespace brume::test;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

RayContext contextFor(const Volume& vol, glm::dvec3 sigmaT, glm::dvec3 sigmaS, double g, Filter f)
{
    RayContext ctx;
    ctx.vol = &vol;
    ctx.filter = f;
    ctx.m.sigmaT = sigmaT;
    ctx.m.sigmaS = sigmaS;
    ctx.m.g = g;
    ctx.medium = densityMedium(ctx.m);
    ctx.proportional = true;
    ctx.threshold = 0.0;
    return ctx;
}

} // namespace

TEST(RandomWalk, RatioTrackingAveragesToTheExactTransmittance)
{
    Volume vol = heterogeneous();
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        RayContext ctx = contextFor(vol, {0.05, 0.1, 0.2}, glm::dvec3(0.0), 0.0, f);
        glm::dvec3 o(-8, -3.3, -2.1), d = glm::normalize(glm::dvec3(1, 0.25, 0.15));
        WalkCounters c;
        glm::dvec3 exact = transmittance(ctx, o, d, kInf, c);
        Rng rng(7, 1);
        const int n = 20000;
        glm::dvec3 sum(0.0), sum2(0.0), lo(kInf), hi(-kInf);
        for (int i = 0; i < n; ++i) {
            glm::dvec3 t = ratioTracking(ctx, o, d, kInf, rng, c);
            sum += t;
            sum2 += t * t;
            lo = glm::min(lo, t);
            hi = glm::max(hi, t);
        }
        // Against a majorant of every channel each collision multiplies by 1 - sigma_t(x) / rate in [0, 1]
        // (exactly, in floating point too), so every estimate is a transmittance: a rate below some
        // channel's extinction stays unbiased but gives estimates below 0 or above 1.
        for (int k = 0; k < 3; ++k) {
            EXPECT_GE(lo[k], 0.0) << k;
            EXPECT_LE(hi[k], 1.0) << k;
        }
        for (int k = 0; k < 3; ++k) {
            double mean = sum[k] / n, var = sum2[k] / n - mean * mean;
            // 4.5 standard errors: a false failure about once in 150000 runs.
            EXPECT_NEAR(mean, exact[k], 4.5 * std::sqrt(var / n) + 1e-12) << k;
        }
        EXPECT_GT(exact.z, 0.01);  // the test means something: neither 0 nor 1
        EXPECT_LT(exact.x, 0.9);
    }
}

TEST(RandomWalk, DeltaTrackingEscapesWithTheExactTransmittance)
{
    Volume vol = heterogeneous();
    RayContext ctx = contextFor(vol, glm::dvec3(0.15), glm::dvec3(0.15), 0.0, Filter::Trilinear);
    glm::dvec3 o(-8, 1.3, -0.4), d = glm::normalize(glm::dvec3(1, -0.1, 0.05));
    WalkCounters c;
    double exact = transmittance(ctx, o, d, kInf, c).x;
    Rng rng(3, 9);
    const int n = 40000;
    int escaped = 0;
    for (int i = 0; i < n; ++i) {
        double t, value;
        escaped += !deltaTrack(ctx, -1, o, d, kInf, rng, t, value, c);
    }
    double p = double(escaped) / n;
    // Binomial: 4.5 standard errors.
    EXPECT_NEAR(p, exact, 4.5 * std::sqrt(exact * (1 - exact) / n));
    EXPECT_GT(exact, 0.05);
    EXPECT_LT(exact, 0.95);
}

TEST(RandomWalk, FurnaceReturnsTheEnvironment)
{
    // A sphere of albedo 1 under a constant white environment: every path ends by escaping, so what the
    // camera sees is the environment's radiance, 1, wherever it looks.
    GridBuilder b(1.0);
    for (int x = -10; x <= 10; ++x)
        for (int y = -10; y <= 10; ++y)
            for (int z = -10; z <= 10; ++z)
                if (x * x + y * y + z * z <= 100) b.setVoxel({x, y, z}, 1.0f);
    Volume vol = b.build();
    for (double g : {0.0, 0.7, -1.0, 1.0}) {
        RayContext ctx = contextFor(vol, glm::dvec3(0.4), glm::dvec3(0.4), g, Filter::Nearest);
        LayeredContext lc;
        lc.layers = {ctx};
        lc.threshold = 0.0;
        WalkSettings ws;
        ws.bounces = 1000;
        ws.environment = glm::dvec3(1.0);
        Rng rng(11, uint64_t(g * 100 + 500));
        const int n = 20000;
        double sum = 0, sum2 = 0;
        WalkCounters c;
        for (int i = 0; i < n; ++i) {
            glm::dvec3 o(rng.uniform() * 8 - 4, rng.uniform() * 8 - 4, -30), d(0, 0, 1);
            double v = walkRadiance(lc, ws, o, d, rng, c).x + transmittance(ctx, o, d, kInf, c).x;
            ASSERT_TRUE(std::isfinite(v));
            sum += v;
            sum2 += v * v;
        }
        double mean = sum / n, var = std::max(0.0, sum2 / n - mean * mean);
        EXPECT_NEAR(mean, 1.0, 4.5 * std::sqrt(var / n) + 1e-3) << "g=" << g;
    }
}

TEST(RandomWalk, ImageIsTheSameForAnyThreadCount)
{
    Volume vol = heterogeneous();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    m.sigmaS = glm::dvec3(0.5, 0.6, 0.7);  // not grey: one channel per path
    LightDesc sun;
    sun.direction = {0.3, -1, -0.2};
    IntegratorDesc integ;
    integ.bounces = 4;
    integ.spp = 4;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {sun}, integ));
    ASSERT_TRUE(plan.multipleScattering);
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, CameraType::Perspective, 40, 24, 16);
    cam.prepare();
    RenderStats s1, s2;
    Image a = renderFrame(cam, plan, FilmDesc{}, {1, false}, s1);
    Image b2 = renderFrame(cam, plan, FilmDesc{}, {2, false}, s2);
    EXPECT_EQ(a.rgba, b2.rgba);
    EXPECT_GT(s1.shadowRays, 0u);
    for (float v : a.rgba) ASSERT_TRUE(std::isfinite(v));
}
