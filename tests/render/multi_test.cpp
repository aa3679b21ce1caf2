// Several volumes: splitting one volume in two, or into two overlapping halves of its coefficients, changes
// nothing, by linearity of the density and of the optical depth.
#include "brume/core/error.h"
#include "brume/render/multi.h"
#include "brume/render/pathtrace.h"
#include "brume/render/phase.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

using namespace brume;

namespace {

Volume boxZ(int z0, int z1)
{
    GridBuilder b(0.5);
    for (int x = -6; x < 6; ++x)
        for (int y = -6; y < 6; ++y)
            for (int z = z0; z <= z1; ++z) b.setVoxel({x, y, z}, float(0.6 + 0.3 * std::sin(0.5 * x + 0.3 * y + 0.2 * z)));
    return b.build();
}

Camera view()
{
    Camera cam;
    cam.eye = {1.3, 2.1, 20};
    cam.lookAt = {0, 0, 4};
    cam.fovDeg = 30;
    cam.width = 24;
    cam.height = 16;
    cam.prepare();
    return cam;
}

void expectSameImage(const Image& a, const Image& b, double tol)
{
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    double maxErr = 0, alpha = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) maxErr = std::max(maxErr, double(std::abs(a.rgba[i] - b.rgba[i])));
    for (size_t i = 3; i < a.rgba.size(); i += 4) alpha += a.rgba[i];
    EXPECT_LT(maxErr, tol);
    EXPECT_GT(alpha, 10.0) << "the volumes must be in view";
}

} // namespace

TEST(SeveralVolumes, SplittingAVolumeInTwoChangesNothing)
{
    Volume whole = boxZ(0, 19), front = boxZ(10, 19), back = boxZ(0, 9);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.3, 0.5, 0.8);
    m.emission = glm::dvec3(0.4, 0.3, 0.2);
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        IntegratorDesc integ;
        integ.filter = f;
        RenderStats s1, s2;
        Image one = renderFrame(view(), &whole, m, integ, FilmDesc{}, {2, false}, s1);
        std::vector<VolumeLayer> layers{{&front, m}, {&back, m}};
        RenderPlan plan = makeMultiPlan(layers, {}, integ);
        Image two = renderFrameMulti(view(), layers, plan, integ, FilmDesc{}, {2, false}, s2);
        // Floats: the two sum the same exact integrals in a different order.
        expectSameImage(one, two, 1e-6);
    }
}

TEST(SeveralVolumes, OverlappingHalvesEqualTheWhole)
{
    Volume a = boxZ(0, 19), b = boxZ(0, 19);
    MediumDesc whole, half;
    whole.sigmaA = glm::dvec3(0.4);
    whole.sigmaS = glm::dvec3(0.2);
    whole.emission = glm::dvec3(0.3);
    half.sigmaA = whole.sigmaA * 0.5;
    half.sigmaS = whole.sigmaS * 0.5;
    half.emission = whole.emission * 0.5;
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(0.3, -1.0, -0.5));
    IntegratorDesc integ;
    RenderStats s1, s2;
    RenderPlan p1 = makePlan(whole, {sun}, integ, true);
    Image one = renderFrame(view(), &a, whole, p1, integ, FilmDesc{}, {2, false}, s1);
    std::vector<VolumeLayer> layers{{&a, half}, {&b, half}};
    RenderPlan p2 = makeMultiPlan(layers, {sun}, integ);
    ASSERT_TRUE(p2.scattering);
    Image two = renderFrameMulti(view(), layers, p2, integ, FilmDesc{}, {2, false}, s2);
    // Same Gauss-Legendre nodes on the same cells; shadows through both halves multiply to the whole's.
    expectSameImage(one, two, 1e-6);
    EXPECT_GT(s2.shadowRays, 0u);
}

TEST(SeveralVolumes, WhatTheyDoNotSupportIsRefused)
{
    Volume a = boxZ(0, 3), b = boxZ(5, 8);
    MediumDesc m;
    m.sigmaS = glm::dvec3(1.0);
    LightDesc sun;
    IntegratorDesc integ;
    MediumDesc g = m;
    g.temperatureGrid = "temperature";
    EXPECT_THROW(makeMultiPlan({{&a, g}, {&b, m}}, {sun}, integ), UsageError);
    integ.type = IntegratorType::March;
    EXPECT_THROW(makeMultiPlan({{&a, MediumDesc{}}, {&b, MediumDesc{}}}, {}, integ), UsageError);
}

TEST(SeveralVolumes, FurnaceThroughTwoOverlappingMedia)
{
    // Two overlapping spheres of albedo 1, offset, different g, under a white environment: the walk picks
    // the nearer of the two media's collisions and must still return the environment, 1.
    auto sphere = [](int cx) {
        GridBuilder b(1.0);
        for (int x = -10; x <= 10; ++x)
            for (int y = -10; y <= 10; ++y)
                for (int z = -10; z <= 10; ++z)
                    if (x * x + y * y + z * z <= 100) b.setVoxel({cx + x, y, z}, 1.0f);
        return b.build();
    };
    Volume a = sphere(-4), b = sphere(4);
    RayContext ca, cb;
    ca.vol = &a;
    cb.vol = &b;
    ca.filter = cb.filter = Filter::Nearest;
    ca.m.sigmaT = ca.m.sigmaS = glm::dvec3(0.3);
    cb.m.sigmaT = cb.m.sigmaS = glm::dvec3(0.2);
    ca.m.g = 0.5;
    cb.m.g = -0.3;
    ca.threshold = cb.threshold = 0.0;
    const RayContext* layers[2] = {&ca, &cb};
    WalkSettings ws;
    ws.bounces = 1000;
    ws.environment = glm::dvec3(1.0);
    Rng rng(5, 77);
    const int n = 20000;
    double sum = 0, sum2 = 0;
    WalkCounters c;
    for (int i = 0; i < n; ++i) {
        glm::dvec3 o(rng.uniform() * 12 - 6, rng.uniform() * 8 - 4, -30), d(0, 0, 1);
        double T = transmittance(ca, o, d, 1e30, c).x * transmittance(cb, o, d, 1e30, c).x;
        double v = walkRadiance(layers, 2, ws, o, d, rng, c).x + T;
        sum += v;
        sum2 += v * v;
    }
    double mean = sum / n, var = std::max(0.0, sum2 / n - mean * mean);
    EXPECT_NEAR(mean, 1.0, 4.5 * std::sqrt(var / n) + 1e-3);
}

TEST(SeveralVolumes, RandomWalksThroughHalvesMatchTheWhole)
{
    // One medium against two overlapping copies with half its coefficients (albedo 0.8, lit by a sun): the
    // walks must agree in expectation. 4.5 standard errors of the difference of the two means.
    GridBuilder gb(1.0);
    for (int x = -8; x <= 8; ++x)
        for (int y = -8; y <= 8; ++y)
            for (int z = -8; z <= 8; ++z) gb.setVoxel({x, y, z}, float(0.5 + 0.4 * std::sin(0.4 * x + 0.3 * z)));
    Volume v = gb.build();
    Light sun;
    sun.direction = glm::normalize(glm::dvec3(0.4, -1.0, 0.3));
    sun.radiance = glm::dvec3(3.0);
    RayContext whole, half;
    whole.vol = half.vol = &v;
    whole.m.sigmaT = glm::dvec3(0.5);
    whole.m.sigmaS = glm::dvec3(0.4);
    half.m.sigmaT = whole.m.sigmaT * 0.5;
    half.m.sigmaS = whole.m.sigmaS * 0.5;
    whole.m.g = half.m.g = 0.3;
    whole.lights = half.lights = {sun};
    whole.threshold = half.threshold = 0.0;
    const RayContext* two[2] = {&half, &half};
    WalkSettings ws;
    ws.bounces = 50;
    auto stats = [&](const RayContext* const* layers, size_t count, uint64_t stream) {
        Rng rng(1, stream);
        WalkCounters c;
        const int n = 20000;
        double sum = 0, sum2 = 0;
        for (int i = 0; i < n; ++i) {
            double x = walkRadiance(layers, count, ws, {0.5, 0.3, -30}, {0, 0, 1}, rng, c).x;
            sum += x;
            sum2 += x * x;
        }
        double mean = sum / n;
        return std::make_pair(mean, std::max(0.0, sum2 / n - mean * mean) / n);
    };
    const RayContext* one[1] = {&whole};
    auto [m1, v1] = stats(one, 1, 3);
    auto [m2, v2] = stats(two, 2, 4);
    EXPECT_GT(m1, 0.05);
    EXPECT_NEAR(m1, m2, 4.5 * std::sqrt(v1 + v2));
}

// Two media overlapping in one slab, with different scattering, absorption and phase functions, lit head-on
// along -z and seen along -z: light reaching depth s has crossed s of both, and so has the way back, so
//   L = sum over media v of sigma_s,v rho p_v(-1) E (1 - exp(-2 sigma_T L)) / (2 sigma_T),
// sigma_T = sum_v sigma_t,v rho. Constant density and a linear shadow depth: the in-scattering's closed
// form holds (inscatter.h), leaving float pixels (6e-8) and the mixture's albedo in double: 2e-7.
TEST(SeveralVolumes, OverlappingMediaWithDifferentPhaseFunctionsMatchTheClosedForm)
{
    const float rho = 0.5f;
    const int L = 30;
    auto slab = [&] {
        GridBuilder b(1.0);
        b.fillBox({-60, -60, 0}, {59, 59, L - 1}, rho);
        return b.build();
    };
    Volume a = slab(), b = slab();
    MediumDesc ma, mb;
    ma.sigmaA = glm::dvec3(0.02);
    ma.sigmaS = glm::dvec3(0.10, 0.05, 0.02);
    ma.g = 0.7;
    mb.sigmaA = glm::dvec3(0.04);
    mb.sigmaS = glm::dvec3(0.01, 0.06, 0.12);
    mb.g = -0.4;
    LightDesc light;
    light.direction = {0, 0, -1};
    light.intensity = 2.0;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {0.3, 0.2, 50};
    cam.lookAt = {0.3, 0.2, 0};
    cam.orthoWidth = 8;
    cam.width = cam.height = 4;
    cam.prepare();
    std::vector<VolumeLayer> layers{{&a, ma}, {&b, mb}};
    RenderPlan plan = makeMultiPlan(layers, {light}, integ);
    RenderStats stats;
    Image img = renderFrameMulti(cam, layers, plan, integ, FilmDesc{}, {2, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double sT = ((ma.sigmaA[c] + ma.sigmaS[c]) + (mb.sigmaA[c] + mb.sigmaS[c])) * rho;
        double want = (ma.sigmaS[c] * hgPhase(-1.0, ma.g) + mb.sigmaS[c] * hgPhase(-1.0, mb.g)) * rho * light.intensity *
                      -std::expm1(-2.0 * sT * L) / (2.0 * sT);
        EXPECT_NEAR(img.pixel(1, 2)[c], want, 2e-7 * want) << c;
    }
}
