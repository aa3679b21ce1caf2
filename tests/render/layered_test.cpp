// The layered integrator: several volumes, and the grids their media name. Splitting one volume in two, or
// into two overlapping halves of its coefficients, changes nothing, by linearity of the density and of the
// optical depth; what one volume alone could do before (grid emission, colour, the march, caches) holds
// with several, against closed forms.
#include "brume/core/error.h"
#include "brume/render/pathtrace.h"
#include "brume/render/phase.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

using namespace brume;
using namespace brume::test;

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

LoadedScene scene(const std::vector<std::pair<const Volume*, MediumDesc>>& volumes, const std::vector<LightDesc>& lights,
                  const IntegratorDesc& integ)
{
    LoadedScene s;
    for (const auto& [v, m] : volumes) s.volumes.push_back(SceneVolume{v, m});
    s.lights = lights;
    s.integrator = integ;
    return s;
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
        Image one = renderFrame(view(), LoadedScene::single(&whole, m, {}, integ), FilmDesc{}, {2, false}, s1);
        RenderPlan plan = makePlan(scene({{&front, m}, {&back, m}}, {}, integ));
        EXPECT_EQ(plan.kernel, RayKernel::Layered);
        Image two = renderFrame(view(), plan, FilmDesc{}, {2, false}, s2);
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
    RenderPlan p1 = makePlan(LoadedScene::single(&a, whole, {sun}, integ));
    EXPECT_EQ(p1.kernel, RayKernel::ClosedForm);
    Image one = renderFrame(view(), p1, FilmDesc{}, {2, false}, s1);
    RenderPlan p2 = makePlan(scene({{&a, half}, {&b, half}}, {sun}, integ));
    ASSERT_TRUE(p2.scattering);
    Image two = renderFrame(view(), p2, FilmDesc{}, {2, false}, s2);
    // Same Gauss-Legendre nodes on the same cells; shadows through both halves multiply to the whole's.
    expectSameImage(one, two, 1e-6);
    EXPECT_GT(s2.shadowRays, 0u);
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
    MediumDesc ma, mb;
    ma.sigmaA = mb.sigmaA = glm::dvec3(0.0);
    ma.sigmaS = glm::dvec3(0.3);
    mb.sigmaS = glm::dvec3(0.2);
    ma.g = 0.5;
    mb.g = -0.3;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    const LayeredContext lc = frameContext(makePlan(scene({{&a, ma}, {&b, mb}}, {}, integ)));
    ASSERT_EQ(lc.layers.size(), 2u);
    const RayContext &ca = lc.layers[0], &cb = lc.layers[1];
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
        double v = walkRadiance(lc, ws, o, d, rng, c).x + T;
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
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(0.4, -1.0, 0.3));
    sun.intensity = 3.0;
    MediumDesc whole, half;
    whole.sigmaA = glm::dvec3(0.1);
    whole.sigmaS = glm::dvec3(0.4);
    half.sigmaA = whole.sigmaA * 0.5;
    half.sigmaS = whole.sigmaS * 0.5;
    whole.g = half.g = 0.3;
    IntegratorDesc integ;
    integ.threshold = 0.0;
    const LayeredContext one = frameContext(makePlan(scene({{&v, whole}}, {sun}, integ)));
    const LayeredContext two = frameContext(makePlan(scene({{&v, half}, {&v, half}}, {sun}, integ)));
    WalkSettings ws;
    ws.bounces = 50;
    auto stats = [&](const LayeredContext& lc, uint64_t stream) {
        Rng rng(1, stream);
        WalkCounters c;
        const int n = 20000;
        double sum = 0, sum2 = 0;
        for (int i = 0; i < n; ++i) {
            double x = walkRadiance(lc, ws, {0.5, 0.3, -30}, {0, 0, 1}, rng, c).x;
            sum += x;
            sum2 += x * x;
        }
        double mean = sum / n;
        return std::make_pair(mean, std::max(0.0, sum2 / n - mean * mean) / n);
    };
    auto [m1, v1] = stats(one, 3);
    auto [m2, v2] = stats(two, 4);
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
    Volume a = slab(rho, L), b = slab(rho, L);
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
    RenderStats stats;
    Image img = renderFrame(cam, scene({{&a, ma}, {&b, mb}}, {light}, integ), FilmDesc{}, {2, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double sT = ((ma.sigmaA[c] + ma.sigmaS[c]) + (mb.sigmaA[c] + mb.sigmaS[c])) * rho;
        double want = (ma.sigmaS[c] * hgPhase(-1.0, ma.g) + mb.sigmaS[c] * hgPhase(-1.0, mb.g)) * rho * light.intensity *
                      -std::expm1(-2.0 * sT * L) / (2.0 * sT);
        EXPECT_NEAR(img.pixel(1, 2)[c], want, 2e-7 * want) << c;
    }
}


// An emission grid named by the second of two density volumes (the density cut in two along the ray): the
// closed form of the one-volume test, L = e / sigma (1 - exp(-10 sigma)) + exp(-10 sigma) e 10.
TEST(SeveralVolumes, EmissionGridOfOneOfThemIsAttenuatedByBoth)
{
    Volume front = zBox(0, 4, 1.0f), back = zBox(5, 9, 1.0f), emitter = zBox(0, 19, 2.0f);
    MediumDesc plain, glowing;
    plain.sigmaA = glowing.sigmaA = glm::dvec3(0.2, 0.1, 0.05);
    glowing.emissionGrid = "emission";
    glowing.emissionScale = 0.5;
    glowing.emission = {1.0, 2.0, 3.0};
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    LoadedScene s = scene({{&front, plain}, {&back, glowing}}, {}, integ);
    s.volumes[1].grids["emission"] = &emitter;
    RenderPlan plan = makePlan(s);
    ASSERT_EQ(plan.layers.size(), 3u);
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double e = 2.0 * 0.5 * glowing.emission[c], sg = plain.sigmaA[c];
        double expected = e / sg * -std::expm1(-10 * sg) + std::exp(-10 * sg) * e * 10;
        // 2-point Gauss-Legendre per voxel on exp(-sigma t): relative error ~ sigma^4 / 4320 < 1e-6.
        EXPECT_NEAR(img.pixel(0, 0)[c], expected, 1e-5 * expected) << c;
    }
    EXPECT_GT(stats.emissionLookups, 0u);
}

// The same emission with the march: constant values, so each step is exact but the steps that straddle the
// three boundaries (density start and end, emission end), each misplacing at most one step's emission e h
// and, at the density's end, one step's optical depth sigma h in front of the 10 voxels behind:
// |error| <= e h (3 + 10 sigma).
TEST(SeveralVolumes, MarchComputesGridEmission)
{
    Volume density = zBox(0, 9, 1.0f), emitter = zBox(0, 19, 2.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.2, 0.1, 0.05);
    m.emissionGrid = "emission";
    m.emissionScale = 0.5;
    m.emission = {1.0, 2.0, 3.0};
    IntegratorDesc integ;
    integ.type = IntegratorType::March;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    integ.step = 0.02;
    LoadedScene s = LoadedScene::single(&density, m, {}, integ);
    s.volumes[0].grids["emission"] = &emitter;
    RenderPlan plan = makePlan(s);
    EXPECT_EQ(plan.kernel, RayKernel::LayeredMarch);
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double e = 2.0 * 0.5 * m.emission[c], sg = m.sigmaA[c];
        double expected = e / sg * -std::expm1(-10 * sg) + std::exp(-10 * sg) * e * 10;
        EXPECT_NEAR(img.pixel(0, 0)[c], expected, e * integ.step * (3 + 10 * sg)) << c;
    }
    EXPECT_GT(stats.samples, 0u);
}

// Single scattering by the march, against the closed form of a slab lit head-on and seen head-on,
// L = sigma_s rho p(-1) E (1 - exp(-2 sigma L)) / (2 sigma), sigma = sigma_t rho. Per step the march holds
// the source at its sample, which lies within h of every point of the step, where the integrand
// exp(-2 sigma u) differs from it by at most a factor exp(2 sigma h); the steps at the two faces misplace at
// most one step each, 2 sigma h of the whole: relative error <= exp(2 sigma h) - 1 + 2 sigma h.
TEST(SingleScattering, MarchMatchesTheClosedForm)
{
    const float rho = 0.5f;
    const int L = 20;
    Volume vol = slab(rho, L);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02, 0.04, 0.01);
    m.sigmaS = glm::dvec3(0.08, 0.05, 0.1);
    m.g = 0.3;
    LightDesc light;
    light.direction = {0, 0, -1};
    light.intensity = 3.0;
    IntegratorDesc integ;
    integ.type = IntegratorType::March;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    integ.step = 0.05;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {light}, integ));
    EXPECT_EQ(plan.kernel, RayKernel::LayeredMarch);
    RenderStats stats;
    Image img = renderFrame(orthoDown(4), plan, FilmDesc{}, {2, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double sg = (m.sigmaA[c] + m.sigmaS[c]) * rho;
        double expected = m.sigmaS[c] * rho * hgPhase(-1.0, m.g) * light.intensity * -std::expm1(-2.0 * sg * L) / (2.0 * sg);
        double h = integ.step;
        EXPECT_NEAR(img.pixel(1, 2)[c], expected, (std::expm1(2 * sg * h) + 2 * sg * h) * expected) << c;
    }
    EXPECT_GT(stats.shadowRays, 0u);
}

// A colour grid on each of two overlapping halves equals it on the whole (one volume, the closed-form
// kernel): the same mixture, summed in another order (float pixels: 1e-6).
TEST(SeveralVolumes, ColourGridsColourTheirOwnScattering)
{
    const float rho = 0.5f;
    const int L = 20;
    Volume vol = slab(rho, L);
    std::vector<Volume> parts;
    for (float c : {0.5f, 1.0f, 0.25f}) parts.push_back(slab(c, L + 2));
    ColorGrid colour;
    for (int k = 0; k < 3; ++k) colour.component[k] = &parts[size_t(k)];
    MediumDesc whole, half;
    whole.sigmaA = glm::dvec3(0.02);
    whole.sigmaS = glm::dvec3(0.08);
    whole.colorGrid = half.colorGrid = "Cd";
    half.sigmaA = whole.sigmaA * 0.5;
    half.sigmaS = whole.sigmaS * 0.5;
    LightDesc light;
    light.direction = glm::normalize(glm::dvec3(0.2, 0.1, -1));
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    LoadedScene one = LoadedScene::single(&vol, whole, {light}, integ), two = scene({{&vol, half}, {&vol, half}}, {light}, integ);
    one.volumes[0].color = two.volumes[0].color = two.volumes[1].color = &colour;
    RenderStats s1, s2;
    Image a = renderFrame(orthoDown(4), one, FilmDesc{}, {1, false}, s1);
    Image b = renderFrame(orthoDown(4), two, FilmDesc{}, {1, false}, s2);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.pixel(1, 1)[k], a.pixel(1, 1)[k], 1e-6 * a.pixel(1, 1)[k]) << k;
    EXPECT_GT(a.pixel(1, 1)[1], 2.0f * a.pixel(1, 1)[0] * 0.9f);  // green (colour 1) against red (0.5)
    EXPECT_GT(s2.colorLookups, 0u);
}

// Each absorbing volume gets its own transmittance cache. A sun along -x into a slab cut in two at x = 0:
// with the nearest filter each cache is exact (as for one volume), and points of the far half look the near
// half up in its cache or, outside its leaves, by an exact ray: the image is the exact one (float cache:
// 1e-6).
TEST(SeveralVolumes, TransmittanceCachesPerVolumeMatchExactShadows)
{
    auto part = [](int x0, int x1) {
        GridBuilder b(1.0);
        for (int x = x0; x <= x1; ++x)
            for (int y = -20; y < 20; ++y)
                for (int z = 0; z < 40; ++z) b.setVoxel({x, y, z}, 0.5f);
        return b.build();
    };
    Volume west = part(-60, -1), east = part(0, 20);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02);
    m.sigmaS = glm::dvec3(0.08);
    LightDesc sun;
    sun.direction = {-1, 0, 0};
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {-20.3, 0.2, 100};
    cam.lookAt = {-20.3, 0.2, 0};
    cam.orthoWidth = 60;
    cam.width = 12;
    cam.height = 4;
    cam.prepare();
    RenderStats exactStats, cacheStats;
    Image exact = renderFrame(cam, scene({{&west, m}, {&east, m}}, {sun}, integ), FilmDesc{}, {2, false}, exactStats);
    integ.shadowCache = true;
    Image cached = renderFrame(cam, scene({{&west, m}, {&east, m}}, {sun}, integ), FilmDesc{}, {2, false}, cacheStats);
    EXPECT_GT(cacheStats.cacheRays, 0u);
    // Each point reads its own volume's cache and traces the other volume exactly: half the exact rays.
    EXPECT_GT(cacheStats.cacheLookups, 0u);
    EXPECT_LE(2 * cacheStats.shadowRays, exactStats.shadowRays);
    for (size_t i = 0; i < exact.rgba.size(); ++i) EXPECT_NEAR(cached.rgba[i], exact.rgba[i], 1e-6 * exact.rgba[i] + 1e-9) << i;
    EXPECT_GT(exact.pixel(6, 2)[0], 0.0f);
}

// Grid emission through a density that is not constant (trilinear: every piece goes through the
// quadrature), against brute force: the midpoint rule with 1e6 steps of e(t) exp(-sigma D(t)), both fields
// sampled as the renderer reconstructs them (its error ~1e-12 here). The quadrature's stated error is
// 3e-8 relative per piece; 2e-6 leaves room for float pixels (6e-8) over the 22 pieces.
TEST(GridEmission, ThroughAVaryingDensityMatchesBruteForce)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 10; ++x)
        for (int y = 0; y < 10; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(0.2 + 0.05 * z));
    Volume density = b.build(), emitter = zBox(0, 19, 1.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.3);
    m.emissionGrid = "emission";
    m.emission = glm::dvec3(0.7);
    IntegratorDesc integ;
    integ.threshold = 0.0;
    LoadedScene s = LoadedScene::single(&density, m, {}, integ);
    s.volumes[0].grids["emission"] = &emitter;
    RenderStats stats;
    Camera cam = orthoAlongZ();
    Image img = renderFrame(cam, s, FilmDesc{}, {1, false}, stats);
    glm::dvec3 o, d;
    cam.ray(0.5, 0.5, o, d);
    const CellRay rd = toCellRay(density, Filter::Trilinear, o, d), re = toCellRay(emitter, Filter::Trilinear, o, d);
    const int n = 1000000;
    const double t0 = 15.0, t1 = 45.0, h = (t1 - t0) / n;
    double D = 0.0, L = 0.0;
    for (int i = 0; i < n; ++i) {
        const double t = t0 + (i + 0.5) * h;
        const double rho = densityAtCell(density.tree, Filter::Trilinear, rd.o + t * rd.d);
        const double e = 0.7 * densityAtCell(emitter.tree, Filter::Trilinear, re.o + t * re.d);
        D += 0.5 * h * rho;  // to the midpoint
        L += h * e * std::exp(-0.3 * D);
        D += 0.5 * h * rho;
    }
    EXPECT_GT(L, 0.1);
    EXPECT_NEAR(img.pixel(0, 0)[0], L, 2e-6 * L);
}
