// Henyey-Greenstein against its definition, single scattering against a closed form, and the plan: effects a
// scene does not call for cost nothing and change nothing.
#include "brume/core/error.h"
#include "brume/render/phase.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

using namespace brume;
using namespace brume::test;

TEST(Phase, HenyeyGreensteinIntegratesToOneOverTheSphere)
{
    for (double g : {-0.9, -0.5, 0.0, 0.5, 0.9}) {
        // integral over the sphere = 2 pi * integral over cos in [-1, 1]; midpoint rule with 2e6 points, whose
        // error for the g = 0.9 peak (curvature ~ 1e3) is ~ 1e3 / 2e6^2, far below the tolerance.
        const int n = 2000000;
        double sum = 0;
        for (int i = 0; i < n; ++i) sum += hgPhase(-1.0 + (i + 0.5) * 2.0 / n, g);
        EXPECT_NEAR(sum * 2.0 / n * 2.0 * M_PI, 1.0, 1e-6) << g;
    }
    EXPECT_NEAR(hgPhase(0.3, 0.0), 1.0 / (4.0 * M_PI), 1e-15);
}

TEST(Phase, SamplingFollowsThePdfAndHasMeanCosineG)
{
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int bins = 20, n = 200000;
    for (double g : {-0.9, -0.5, 0.0, 0.5, 0.9}) {
        std::vector<int> count(bins, 0);
        double meanCos = 0;
        for (int i = 0; i < n; ++i) {
            double c = hgSampleCos(g, u(rng));
            ASSERT_TRUE(c >= -1.0 && c <= 1.0);
            count[std::min(bins - 1, int((c + 1.0) / 2.0 * bins))]++;
            meanCos += c / n;
        }
        // Expected counts: the pdf integrated over each bin (fine midpoint rule).
        double chi2 = 0;
        for (int b = 0; b < bins; ++b) {
            double lo = -1.0 + 2.0 * b / bins, p = 0;
            const int m = 20000;
            for (int k = 0; k < m; ++k) p += hgPhase(lo + (k + 0.5) * (2.0 / bins) / m, g) * 2.0 * M_PI * (2.0 / bins) / m;
            double e = p * n;
            chi2 += (count[size_t(b)] - e) * (count[size_t(b)] - e) / e;
        }
        // 51.1 is the chi-square critical value for 19 degrees of freedom at p = 1e-4.
        EXPECT_LT(chi2, 51.1) << "g=" << g;
        // The mean cosine of HG is g; the standard error of the mean is below 1/sqrt(n) = 0.0022: 5 sigma.
        EXPECT_NEAR(meanCos, g, 5.0 / std::sqrt(double(n))) << "g=" << g;
    }
}

TEST(Phase, ExtremeAsymmetryGivesNoNaN)
{
    for (double g : {-1.0, 1.0}) {
        for (double c : {-1.0, 0.0, 1.0}) EXPECT_TRUE(std::isfinite(hgPhase(c, g)));
        EXPECT_EQ(hgSampleCos(g, 0.3), g);
        glm::dvec3 d = directionAround({0, 0, 1}, hgSampleCos(g, 0.7), 0.2);
        EXPECT_TRUE(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z));
    }
}


TEST(SingleScattering, ConstantSlabLitHeadOnMatchesClosedForm)
{
    // The camera looks along -z; the light travels along -z too, so light scattered back to the camera turns
    // by 180 degrees. At depth s the light has crossed s of medium and so has the path back:
    //   L = sigma_s rho p(-1) E (1 - exp(-2 sigma_t rho L)) / (2 sigma_t rho).
    const float rho = 0.5f;
    const int L = 40;
    Volume vol = slab(rho, L);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02, 0.05, 0.0);
    m.sigmaS = glm::dvec3(0.08, 0.03, 0.1);
    m.g = 0.4;
    LightDesc light;
    light.direction = {0, 0, -1};
    light.color = {1.0, 2.0, 0.5};
    light.intensity = 3.0;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;  // density exactly constant inside the slab
    integ.threshold = 0.0;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {light}, integ));
    ASSERT_TRUE(plan.scattering);
    RenderStats stats;
    Image img = renderFrame(orthoDown(4), plan, FilmDesc{}, {2, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double st = (m.sigmaA[c] + m.sigmaS[c]) * rho;
        double expected = m.sigmaS[c] * rho * hgPhase(-1.0, m.g) * light.color[c] * light.intensity *
                          -std::expm1(-2.0 * st * L) / (2.0 * st);
        // Constant density and a shadow depth linear along the ray: the in-scattering is integrated in
        // closed form (inscatter.h), so what is left is the float pixel's rounding (6e-8 relative): 2e-7.
        EXPECT_NEAR(img.pixel(1, 2)[c], expected, 2e-7 * expected) << c;
    }
    EXPECT_GT(stats.shadowRays, 0u);
}

// The plan says of each effect whether it is on and why, for each integrator: the lines a user reads in
// --explain and the EXR's brume/plan.
TEST(Plan, ExplainsEachEffectOnOrOffAndWhy)
{
    Volume vol = slab(0.5f, 10);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    LightDesc sun;
    auto line = [&](const MediumDesc& med, const std::vector<LightDesc>& lights, IntegratorType type, const std::string& head) {
        IntegratorDesc integ;
        integ.type = type;
        for (const std::string& l : makePlan(LoadedScene::single(&vol, med, lights, integ)).explain)
            if (l.rfind(head, 0) == 0) return l;
        return std::string("(no line starting '") + head + "')";
    };
    for (IntegratorType t : {IntegratorType::Exact, IntegratorType::March}) {
        EXPECT_EQ(line(m, {sun}, t, "single scattering:"), "single scattering: off (sigma_s is 0 or no density): no shadow rays");
        MediumDesc ms = m;
        ms.sigmaS = glm::dvec3(0.3);
        EXPECT_EQ(line(ms, {}, t, "single scattering:"),
                  "single scattering: off (no directional or point light delivers light): no shadow rays");
        EXPECT_EQ(line(ms, {sun}, t, "single scattering:").rfind(t == IntegratorType::March
                                                                  ? "single scattering: on (1 light): the source at each march sample, exact shadow rays"
                                                                  : "single scattering: on (1 light): in-scattering per cell exact",
                                                              0),
                  0u);
        EXPECT_EQ(line(m, {}, t, "multiple scattering:"), "multiple scattering: off (--bounces 0): no random walks");
        EXPECT_EQ(line(m, {}, t, "emission:"), "emission: off (emission is 0): no emission terms");
    }
}

TEST(Plan, EffectsNotCalledForCostNothingAndChangeNothing)
{
    Volume vol = slab(0.5f, 10);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.1);
    m.emission = glm::dvec3(0.2);
    IntegratorDesc integ;
    auto render = [&](const std::vector<LightDesc>& lights, const MediumDesc& med, RenderStats& st) {
        RenderPlan plan = makePlan(LoadedScene::single(&vol, med, lights, integ));
        return renderFrame(orthoDown(8), plan, FilmDesc{}, {2, false}, st);
    };
    RenderStats none, dark, lit, noScatter;
    Image a = render({}, m, none);
    EXPECT_EQ(none.shadowRays, 0u);
    EXPECT_EQ(none.inscatter, 0u);

    // A light with zero intensity, and an environment of zero colour: the same image and counters.
    LightDesc off;
    off.intensity = 0.0;
    LightDesc offEnv;
    offEnv.type = LightDesc::Type::Environment;
    offEnv.color = glm::dvec3(0.0);
    Image b = render({off, offEnv}, m, dark);
    EXPECT_EQ(a.rgba, b.rgba);
    EXPECT_EQ(dark.shadowRays, 0u);
    EXPECT_EQ(dark.cells, none.cells);

    // A real light but no scattering coefficient: still no shadow rays.
    LightDesc on;
    Image c = render({on}, m, noScatter);
    EXPECT_EQ(a.rgba, c.rgba);
    EXPECT_EQ(noScatter.shadowRays, 0u);

    // With sigma_s the same light scatters: shadow rays appear and the image brightens over the same medium
    // without the light.
    MediumDesc ms = m;
    ms.sigmaS = glm::dvec3(0.3);
    RenderStats unlit, darkLit;
    Image e = render({}, ms, unlit);
    Image d = render({on}, ms, lit);
    EXPECT_EQ(unlit.shadowRays, 0u);
    EXPECT_GT(lit.shadowRays, 0u);
    // Where a real light would scatter (sigma_s > 0), a light of zero intensity or colour still costs
    // nothing and changes nothing: it is dropped from the plan, not shadowed to zero ray by ray.
    LightDesc black;
    black.color = glm::dvec3(0.0);
    Image f = render({off, black, offEnv}, ms, darkLit);
    EXPECT_EQ(f.rgba, e.rgba);
    EXPECT_EQ(darkLit.shadowRays, 0u);
    EXPECT_EQ(darkLit.inscatter, 0u);
    EXPECT_EQ(darkLit.cells, unlit.cells);
    // No emission grid and no colour grid: nothing reads them.
    for (const RenderStats* st : {&none, &dark, &noScatter, &unlit, &lit}) {
        EXPECT_EQ(st->emissionLookups, 0u);
        EXPECT_EQ(st->colorLookups, 0u);
    }
    EXPECT_EQ(none.inscatter, 0u);
    EXPECT_GT(d.pixel(4, 4)[0], e.pixel(4, 4)[0] + 1e-3);
}


TEST(SingleScattering, ColourGridMultipliesTheScattering)
{
    // The lit slab again, with a constant colour grid covering it: each channel scales by its colour.
    const float rho = 0.5f;
    const int L = 20;
    Volume vol = slab(rho, L);
    std::vector<Volume> parts;
    for (float c : {0.5f, 1.0f, 0.25f}) parts.push_back(slab(c, L + 2));
    ColorGrid colour;
    for (int k = 0; k < 3; ++k) colour.component[k] = &parts[size_t(k)];
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02);
    m.sigmaS = glm::dvec3(0.08);
    m.colorGrid = "Cd";
    LightDesc light;
    light.direction = {0, 0, -1};
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    LoadedScene plain = LoadedScene::single(&vol, m, {light}, integ), coloured = plain;
    plain.volumes[0].medium.colorGrid.clear();
    coloured.volumes[0].color = &colour;
    RenderStats s1, s2;
    Image a = renderFrame(orthoDown(4), plain, FilmDesc{}, {1, false}, s1);
    Image b = renderFrame(orthoDown(4), coloured, FilmDesc{}, {1, false}, s2);
    const float c[3] = {0.5f, 1.0f, 0.25f};
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.pixel(1, 1)[k], a.pixel(1, 1)[k] * c[k], 1e-6 * a.pixel(1, 1)[k]) << k;
    EXPECT_EQ(a.pixel(1, 1)[3], b.pixel(1, 1)[3]);  // colour changes scattering, not extinction
    EXPECT_EQ(s1.colorLookups, 0u);
    EXPECT_GT(s2.colorLookups, 0u);
}

TEST(SingleScattering, TransmittanceCacheMatchesExactShadows)
{
    // A sun shining along -x into the side of a slab. With the nearest filter the cache moves each voxel
    // centre's density integral through the voxel's own density, which is exact here (every path leaves
    // through the slab's +x face). Voxels, not tiles: the cache lives in leaves.
    GridBuilder b(1.0);
    for (int x = -60; x <= 20; ++x)
        for (int y = -20; y < 20; ++y)
            for (int z = 0; z < 40; ++z) b.setVoxel({x, y, z}, 0.5f);
    Volume vol = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02);
    m.sigmaS = glm::dvec3(0.08);
    LightDesc sun;
    sun.direction = {-1, 0, 0};
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    RenderStats exactStats, cacheStats;
    Image exact = renderFrame(orthoDown(4), LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, exactStats);
    integ.shadowCache = true;
    Image cached = renderFrame(orthoDown(4), LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, cacheStats);
    EXPECT_GT(cacheStats.cacheRays, 0u);
    EXPECT_LT(cacheStats.shadowRays * 20, exactStats.shadowRays);  // all but points at the slab's edge
    for (int c = 0; c < 3; ++c) {
        double e = exact.pixel(1, 1)[c], k = cached.pixel(1, 1)[c];
        // 1e-6: the cache stores float density integrals (6e-8 relative).
        EXPECT_NEAR(k, e, 1e-6 * e) << c;
    }
    // Marched shadow rays do not leak into the cache's build: the cached image is unchanged.
    integ.shadowStep = 4.0;
    RenderStats marchedStats;
    Image cachedMarched = renderFrame(orthoDown(4), LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, marchedStats);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(cachedMarched.pixel(1, 1)[c], cached.pixel(1, 1)[c]) << c;
}

// The transmittance cache with the trilinear filter has an exact case: a density that varies only across
// x (one value per voxel layer, interpolated linearly between voxel centres) inside a box, lit along -z.
// The shadow depth from p is then f(x) g(y) (23.5 - z): linear in z inside the box, and piecewise linear in
// x and y with kinks only at voxel centres, so it is trilinear in every dual cell and the cache's
// interpolation between voxel centres reproduces it. The camera looks along -y through the box's interior
// in z. Against exact shadow rays the only difference is the cache's float storage of the depth (6e-8
// relative; sigma_t D stays below 7 here, so under 5e-7 relative in the light): 2e-6. Interpolating
// anything less than trilinearly (a corner taken for the cell) is off by up to f' per voxel: 1e-2.
TEST(SingleScattering, TransmittanceCacheIsExactWhereTheShadowDepthIsTrilinear)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 24; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z < 24; ++z) b.setVoxel({x, y, z}, 0.2f + 0.05f * float((x * 7) % 11));
    Volume vol = b.build();
    // sigma as given (a cell's exponent moves by about 0.3 to 0.5: the cached cells' 4-node rule) and a
    // tenth of it (every cell thin: their 2-node rule).
    for (double scale : {1.0, 0.1}) {
        MediumDesc m;
        m.sigmaA = glm::dvec3(0.05 * scale);
        m.sigmaS = glm::dvec3(0.25 * scale);
        LightDesc sun;
        sun.direction = {0, 0, -1};
        IntegratorDesc integ;
        integ.threshold = 0.0;
        Camera cam;
        cam.type = CameraType::Orthographic;
        cam.eye = {11.5, 60, 11.5};
        cam.lookAt = {11.5, 0, 11.5};
        cam.up = {0, 0, 1};
        cam.orthoWidth = 18;  // x and z from 2.5 to 20.5: inside the box's constant part in z
        cam.width = cam.height = 12;
        cam.prepare();
        RenderStats exactStats, cacheStats;
        Image exact = renderFrame(cam, LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, exactStats);
        integ.shadowCache = true;
        Image cached = renderFrame(cam, LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, cacheStats);
        EXPECT_GT(cacheStats.cacheLookups, cacheStats.shadowRays);  // exact rays only below y = 0, outside the leaves
        for (size_t i = 0; i < exact.rgba.size(); ++i) {
            if (i % 4 == 3) continue;
            ASSERT_GT(exact.rgba[i], 1e-3f) << i;
            EXPECT_NEAR(cached.rgba[i], exact.rgba[i], 2e-6 * exact.rgba[i]) << "scale " << scale << " pixel " << i / 4;
        }
    }
}

// A point light inside a constant medium (nearest filter, so the density is exactly the box): along the
// camera ray the light arrives as I / r^2 through the shadow depth rho r, turned by the phase function
// towards the camera. The reference integrates that directly by adaptive Simpson to 1e-13; brume's
// in-scattering is within its stated bound, 2 w of each piece with w <= 1e-3 (inscatter.h): 2e-3.
TEST(SingleScattering, PointLightFallsOffAsTheInverseSquare)
{
    GridBuilder b(1.0);
    b.fillBox({-20, -20, -20}, {20, 20, 20}, 0.4f);
    Volume vol = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.05);
    m.sigmaS = glm::dvec3(0.2);
    m.g = 0.3;
    LightDesc bulb;
    bulb.type = LightDesc::Type::Point;
    bulb.position = {3, 0, 5};
    bulb.intensity = 50;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {0, 0, 60};
    cam.lookAt = {0, 0, 0};
    cam.orthoWidth = 1e-3;  // one ray, along the z axis
    cam.width = cam.height = 1;
    cam.prepare();
    RenderStats stats;
    Image img = renderFrame(cam, makePlan(LoadedScene::single(&vol, m, {bulb}, integ)), FilmDesc{}, {1, false}, stats);
    const double rho = 0.4, st = 0.25 * rho, top = 20.5;
    auto f = [&](double z) {
        glm::dvec3 x(0, 0, z), toLight = bulb.position - x;
        double r = glm::length(toLight);
        double cosTurn = glm::dot(-toLight / r, glm::dvec3(0, 0, 1));  // light travels along -toLight, then +z
        return 0.2 * rho * hgPhase(cosTurn, m.g) * bulb.intensity / (r * r) * std::exp(-st * (top - z) - st * r);
    };
    std::function<double(double, double, double, double, double, int)> simpson = [&](double a, double c, double fa, double fm,
                                                                                   double fc, int depth) -> double {
        double m1 = 0.5 * (a + c), l = 0.5 * (a + m1), r = 0.5 * (m1 + c), fl = f(l), fr = f(r);
        double whole = (c - a) / 6 * (fa + 4 * fm + fc), left = (m1 - a) / 6 * (fa + 4 * fl + fm), right = (c - m1) / 6 * (fm + 4 * fr + fc);
        if (depth > 40 || std::abs(left + right - whole) < 1e-13) return left + right;
        return simpson(a, m1, fa, fl, fm, depth + 1) + simpson(m1, c, fm, fr, fc, depth + 1);
    };
    double want = simpson(-top, top, f(-top), f(0), f(top), 0);
    EXPECT_NEAR(img.pixel(0, 0)[0], want, 2e-3 * want);
    std::printf("point light: brume %.9g, reference %.9g, relative error %.2g\n", img.pixel(0, 0)[0], want,
                std::abs(img.pixel(0, 0)[0] - want) / want);
}
