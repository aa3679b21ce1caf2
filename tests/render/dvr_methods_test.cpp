// The other ways to integrate a transfer function, each against what it must equal: the pre-integration
// table against the segment's closed form, the pre-integrated march where its assumption (a linear value
// between samples) holds, the object-order renderer against the march, and pre-classification against the
// grid of classified voxels it stands for.
#include "brume/core/error.h"
#include "brume/render/layered.h"
#include "brume/render/preintegrate.h"
#include "brume/render/renderer.h"
#include "brume/render/shading.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

using namespace brume;
using namespace brume::test;


// One segment whose value runs linearly from sf to sb through a linear piece of the TF: the optical depth
// is h times the mean extinction, and with a constant colour C the light is C (1 - exp(-tau)), closed forms.
// Across the knot at 0.4 the depth is the sum of two trapezoids. The quadrature is exact for the depth
// (linear extinction per piece) and to ~1e-10 for the light (4-point Gauss-Legendre on each third of a
// piece, against exp of a quadratic): tolerance 1e-9.
TEST(PreIntegration, SegmentsMatchTheirClosedForms)
{
    const TransferFunction tf = parseTransferFunction("0:0.3,0.6,0.9,0;0.4:0.3,0.6,0.9,2;1:0.3,0.6,0.9,1", "test");
    auto medium = transferMedium(tf);
    const double h = 0.8;
    struct Case { double sf, sb; } cases[] = {{0.1, 0.3}, {0.35, 0.05}, {0.2, 0.9}, {0.9, 0.2}, {0.5, 0.5}, {0.0, 1.0}};
    for (const Case& c : cases) {
        glm::dvec3 tau, light;
        preintegrateSegment(*medium, c.sf, c.sb, h, tau, light);
        // The mean of kappa over the values the segment crosses (kappa piecewise linear in the value).
        double mean;
        if (c.sf == c.sb) {
            mean = tf.extinction(c.sf);
        } else {
            const double lo = std::min(c.sf, c.sb), hi = std::max(c.sf, c.sb);
            auto trap = [&](double a, double b) { return b > a ? 0.5 * (b - a) * (tf.extinction(a) + tf.extinction(b)) : 0.0; };
            const double area = trap(lo, std::min(hi, 0.4)) + trap(std::max(lo, 0.4), hi);
            mean = area / (hi - lo);
        }
        const double expect = h * mean;
        EXPECT_NEAR(tau.x, expect, 1e-10) << c.sf << " " << c.sb;
        const double C[3] = {0.3, 0.6, 0.9};
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(light[k], C[k] * -std::expm1(-expect), 1e-9) << c.sf << " " << c.sb;
    }
}

// A linear field v = 0.01 (z + 1), sampled at the voxel centres: the value is linear between samples (the
// trilinear interpolant of a linear field along a line through centres), which is what pre-integration
// assumes, and each sample lies on a node of a 21-entry table over [0, 0.2] (bilinear lookup exact there,
// but for the float voxels' rounding, ~1e-9). A narrow spike of extinction between the values 0.103 and
// 0.107 falls between two samples: the march at the same step misses it entirely, pre-integration adds
// its depth, its area over the slope: 0.01 / 0.01 = 1, and again where the value falls from 0.2 to 0 in
// the cell past the last voxel: 0.01 / 0.2. Tolerance 1e-6 (float voxels; RayResult is double).
TEST(PreIntegration, SeesAPeakBetweenSamplesThatTheMarchMisses)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 3; ++x)
        for (int y = 0; y < 3; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(0.01 * (z + 1)));
    Volume vol = b.build();
    const TransferFunction tf = parseTransferFunction("0:1,1,1,0;0.103:1,1,1,0;0.105:1,1,1,5;0.107:1,1,1,0", "test");
    RenderPlan plan;
    plan.layers.push_back({&vol, transferMedium(tf), "test"});
    plan.integrator.threshold = 0.0;
    const LayeredContext lc = frameContext(plan);
    ASSERT_NEAR(vol.tree.valueRange().hi, 0.2, 1e-7);
    PreIntegrationTable table(*plan.layers[0].medium, vol.tree.valueRange().hi, 1.0, 21);
    // Along +z through voxel centres x = y = 1, from z = -5: samples at t = j, on the centres.
    const glm::dvec3 o(1.0, 1.0, -5.0), d(0.0, 0.0, 1.0);
    WalkCounters counters;
    const RayResult pre = preintegratedMarch(lc, table, o, d, 0.0, counters);
    const double tau = 1.0 + 0.01 / 0.2;
    EXPECT_NEAR(1.0 - pre.T.x, -std::expm1(-tau), 1e-6);
    EXPECT_NEAR(pre.L.x, -std::expm1(-tau), 1e-6);  // white, so the light is the opacity
    const RayResult march = marchLayers(lc, o, d, 1.0, 0.0, false, counters);
    EXPECT_NEAR(march.T.x, 1.0, 1e-12) << "the march's samples must miss the peak for the case to test anything";
}

// The plan's pre-integrated frames over a random grid approach the exact integral as the segment shrinks:
// the error is the linear assumption's (second order in the step) plus the table's. Measured here at steps
// 1 and 0.25 against the exact layered integrator: the finer error must be well below the coarser one
// (at least 4x smaller, half the second-order ratio of 16) and below 0.02 per pixel.
TEST(PreIntegration, ApproachesTheExactIntegralAsTheStepShrinks)
{
    Volume vol = randomGrid(12, 5);
    MediumDesc m = withTf(kTf);
    Camera cam = orthoDown(24);
    IntegratorDesc integ;
    integ.threshold = 0.0;
    RenderStats s;
    const Image exact = renderFrame(cam, LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {1, false}, s);
    auto err = [&](double step) {
        IntegratorDesc p = integ;
        p.type = IntegratorType::PreIntegrated;
        p.step = step;
        p.tableSize = 512;
        RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, p));
        EXPECT_EQ(plan.kernel, RayKernel::PreIntegrated);
        const Image img = renderFrame(cam, plan, FilmDesc{}, {1, false}, s);
        double sum = 0;
        for (size_t i = 0; i < img.rgba.size(); ++i) sum += (img.rgba[i] - exact.rgba[i]) * double(img.rgba[i] - exact.rgba[i]);
        return std::sqrt(sum / img.rgba.size());
    };
    const double coarse = err(1.0), fine = err(0.25);
    EXPECT_LT(fine, coarse / 4) << coarse << " " << fine;
    EXPECT_LT(fine, 0.02);
    EXPECT_GT(exact.pixel(12, 12)[3], 0.3f);  // something to compare
}

// Object order against the march, ray by ray. A ray at angle theta to the view direction meets slice k
// (depth (k + j) s along the view: from the eye for a perspective camera, from the film for an orthographic
// one) at t = (k + j) s / cos theta, and each slice stands for a step s / cos theta of it: exactly the
// march of that ray at step s / cos theta (jitter 0 in both; cos theta = 1 everywhere for the orthographic
// camera). So every pixel equals its own ray's march to rounding: the same trilinear form at the same
// points, 1e-12 apart, composited in the other order; float pixels: 1e-6. Both cameras look along an
// oblique axis, so that slices cut cells obliquely. A 60 degree field of view makes 1 / cos theta reach
// 1.2 at the corners, so a slice that ignored the ray's angle would be off by a fifth of a step's depth.
TEST(ObjectOrder, EqualsThePerRayMarchWithEitherCamera)
{
    const Volume vol = randomGrid(10, 11);
    const MediumDesc m = withTf(kTf);
    for (CameraType type : {CameraType::Orthographic, CameraType::Perspective}) {
        Camera cam;
        cam.type = type;
        cam.eye = type == CameraType::Perspective ? glm::dvec3(-6, 14, 18) : glm::dvec3(-12, 20, 26);
        cam.lookAt = {5, 5, 5};
        cam.fovDeg = 60;
        cam.orthoWidth = 22;
        cam.width = 20;
        cam.height = 16;
        cam.prepare();
        for (Filter f : {Filter::Trilinear, Filter::Nearest}) {
            SCOPED_TRACE(std::string(type == CameraType::Perspective ? "perspective" : "orthographic") +
                         (f == Filter::Nearest ? ", nearest" : ", trilinear"));
            IntegratorDesc integ;
            integ.filter = f;
            integ.threshold = 0.0;
            integ.type = IntegratorType::Slices;
            integ.step = 0.7;
            const RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, integ));
            ASSERT_EQ(plan.kernel, RayKernel::Slices);
            RenderStats s;
            const Image slices = renderFrame(cam, plan, FilmDesc{}, {2, false}, s);
            EXPECT_GT(s.samples, 0u);
            const LayeredContext lc = frameContext(plan);
            double most = 0.0, steepest = 1.0, apart = 0.0;
            for (int y = 0; y < cam.height; ++y)
                for (int x = 0; x < cam.width; ++x) {
                    glm::dvec3 o, d;
                    cam.ray(x + 0.5, y + 0.5, o, d);
                    const double perDepth = 1.0 / glm::dot(d, cam.forward());
                    steepest = std::max(steepest, perDepth);
                    WalkCounters counters;
                    const RayResult r = marchLayers(lc, o, d, integ.step * perDepth, 0.0, false, counters);
                    const RayResult flat = marchLayers(lc, o, d, integ.step, 0.0, false, counters);
                    const float* p = slices.pixel(x, y);
                    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p[c], r.L[c], 1e-6) << x << " " << y;
                    EXPECT_NEAR(p[3], 1.0 - (r.T.x + r.T.y + r.T.z) / 3.0, 1e-6) << x << " " << y;
                    most = std::max(most, double(p[3]));
                    apart = std::max(apart, std::abs((r.T.x + r.T.y + r.T.z) - (flat.T.x + flat.T.y + flat.T.z)) / 3.0);
                }
            EXPECT_GT(most, 0.5) << "a frame with something in it";
            if (type == CameraType::Perspective) {
                EXPECT_GT(steepest, 1.2) << "oblique rays";
                EXPECT_GT(apart, 1e-3) << "the per-ray step must matter for the test to see it";
            }
        }
    }
}

// Pre-classification renders the grid of classified voxels: extinction kappa(v_i) interpolated, the
// associated colour C(v_i) kappa(v_i) interpolated. Built by hand here as a density grid (sigma_a 1) and
// three emission grids, rendered by the same exact integrator: equal to rounding (float pixels, 1e-6).
// With the nearest filter, pre and post are the same thing (nothing is interpolated); with a non-linear
// TF and trilinear interpolation they differ, or the option would do nothing.
TEST(PreClassification, RendersTheGridOfClassifiedVoxels)
{
    const int n = 8;
    Volume vol = randomGrid(n, 17);
    const TransferFunction tf = parseTransferFunction(kTf, "test");
    GridBuilder kb(1.0), eb[3] = {GridBuilder(1.0), GridBuilder(1.0), GridBuilder(1.0)};
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z) {
                const double v = vol.tree.valueAt({x, y, z});
                kb.setVoxel({x, y, z}, float(tf.extinction(v)));
                for (int c = 0; c < 3; ++c) eb[c].setVoxel({x, y, z}, float(tf.color(v)[c] * tf.extinction(v)));
            }
    Volume kappa = kb.build(), e[3] = {eb[0].build(), eb[1].build(), eb[2].build()};
    Camera cam = orthoDown(16);
    IntegratorDesc integ;
    integ.threshold = 0.0;
    MediumDesc pre = withTf(kTf);
    pre.preClassify = true;
    RenderStats s;
    const Image got = renderFrame(cam, LoadedScene::single(&vol, pre, {}, integ), FilmDesc{}, {1, false}, s);
    RenderPlan byHand;
    byHand.integrator = integ;
    MediumCoeffs unit;
    unit.sigmaT = glm::dvec3(1.0);
    byHand.layers.push_back({&kappa, densityMedium(unit), "kappa"});
    for (int c = 0; c < 3; ++c) {
        glm::dvec3 col(0.0);
        col[c] = 1.0;
        byHand.layers.push_back({&e[c], emissionGridMedium(1.0, col), "C kappa"});
    }
    byHand.kernel = RayKernel::Layered;
    byHand.emission = true;
    const Image want = renderFrame(cam, byHand, FilmDesc{}, {1, false}, s);
    for (size_t i = 0; i < got.rgba.size(); ++i) EXPECT_NEAR(got.rgba[i], want.rgba[i], 1e-6) << i;
    EXPECT_GT(want.pixel(8, 8)[3], 0.3f);

    const Image post = renderFrame(cam, LoadedScene::single(&vol, withTf(kTf), {}, integ), FilmDesc{}, {1, false}, s);
    double diff = 0;
    for (size_t i = 0; i < got.rgba.size(); ++i) diff = std::max(diff, std::abs(double(got.rgba[i]) - post.rgba[i]));
    EXPECT_GT(diff, 0.01) << "pre and post must differ for a non-linear TF";

    integ.filter = Filter::Nearest;
    const Image preN = renderFrame(cam, LoadedScene::single(&vol, pre, {}, integ), FilmDesc{}, {1, false}, s);
    const Image postN = renderFrame(cam, LoadedScene::single(&vol, withTf(kTf), {}, integ), FilmDesc{}, {1, false}, s);
    for (size_t i = 0; i < preN.rgba.size(); ++i) EXPECT_NEAR(preN.rgba[i], postN.rgba[i], 1e-6) << i;
}

// mapValues keeps the topology and maps every voxel; ranges follow the mapped values.
TEST(PreClassification, MappedTreesHoldTheMappedValues)
{
    Volume vol = randomGrid(9, 23);
    auto f = [](float v) { return v > 0.f ? 2.f - v : 0.f; };
    DensityTree m = mapValues(vol.tree, f);
    EXPECT_EQ(m.leaves.size(), vol.tree.leaves.size());
    float smallest = 1e30f;
    for (int x = -1; x <= 9; ++x)
        for (int y = -1; y <= 9; ++y)
            for (int z = -1; z <= 9; ++z) {
                const float v = vol.tree.valueAt({x, y, z});
                EXPECT_EQ(m.valueAt({x, y, z}), f(v));
                if (v > 0.f) smallest = std::min(smallest, v);
            }
    EXPECT_EQ(m.valueRange().hi, f(smallest));  // the ranges were recomputed from the mapped values
}

// Shading against its closed form. The field f = 1 + 0.02 z is reproduced exactly by trilinear
// interpolation, so its gradient is (0, 0, 0.02) everywhere inside, and the transfer function is opaque
// (kappa 5 over the values 1.1 to 1.3, 10 voxels: transmittance e^-50) and transparent below, so a ray sees
// only the interior (whose voxels' central differences are 0.02 too, so smooth and exact normals agree).
// With a constant colour C the pixel is then the shaded colour itself:
// (1 - w) C + w (C (ka + kd |N.L|) + ks |N.H|^n), N = +z, w = min(1, 0.02 / g0), for a headlight (L = -d)
// and for a directional light. The exact integrator, the march and the slices all give it to 1e-6 (float
// pixels; the opaque band leaves e^-50 of anything behind).
TEST(Shading, BlinnPhongOfALinearFieldMatchesItsClosedForm)
{
    const Volume vol = shadingRamp(1.0);
    const glm::dvec3 C(0.9, 0.5, 0.2);
    MediumDesc m = shadedBand();
    const glm::dvec3 d = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.lookAt = {15, 15, 8};
    cam.eye = cam.lookAt - 30.0 * d;
    cam.up = {0, 1, 0};
    cam.orthoWidth = 0.5;
    cam.width = cam.height = 1;
    cam.prepare();
    const glm::dvec3 n(0, 0, 1);
    const glm::dvec3 lightDir = glm::normalize(glm::dvec3(-0.5, 0.4, 0.6));  // the way the light travels
    for (bool headlight : {true, false})
        for (double g0 : {0.01, 0.04}) {
            m.shading.gradientScale = g0;
            m.shading.smoothNormals = !m.shading.smoothNormals;  // both kinds: equal on a linear field
            const glm::dvec3 toLight = headlight ? -d : -lightDir, h = glm::normalize(toLight - d);
            const double w = std::min(1.0, 0.02 / g0);
            const glm::dvec3 want = (1 - w) * C + w * (C * (0.15 + 0.6 * std::abs(glm::dot(n, toLight))) +
                                                      glm::dvec3(0.4 * std::pow(std::abs(glm::dot(n, h)), 8)));
            std::vector<LightDesc> lights;
            if (!headlight) {
                LightDesc l;
                l.direction = lightDir;
                lights.push_back(l);
            }
            for (IntegratorType t : {IntegratorType::Exact, IntegratorType::March, IntegratorType::Slices}) {
                IntegratorDesc integ;
                integ.type = t;
                integ.step = 0.25;
                RenderStats s;
                const Image img = renderFrame(cam, LoadedScene::single(&vol, m, lights, integ), FilmDesc{}, {1, false}, s);
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(img.pixel(0, 0)[c], want[c], 1e-6) << "headlight " << headlight << " g0 " << g0 << " type " << int(t) << " c " << c;
                EXPECT_NEAR(img.pixel(0, 0)[3], 1.0, 1e-6);
            }
        }
}

// Without a given gradient scale, shading is full at a tenth of the grid's largest value per voxel (per
// world unit: the voxel's smallest side), and says so.
TEST(Shading, DefaultFullGradientIsATenthOfTheLargestValuePerVoxel)
{
    const Volume vol = shadingRamp(0.5);  // values up to 1.38
    MediumDesc m = shadedBand();
    m.shading.gradientScale = 0.0;
    const RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, IntegratorDesc{}));
    const double want = 0.1 * double(vol.tree.valueRange().hi) / 0.5;
    EXPECT_NEAR(plan.shading.gradientScale, want, 1e-12 * want);
    bool said = false;
    char b[64];
    std::snprintf(b, sizeof b, "full at |grad| >= %g per world unit", want);
    for (const std::string& line : plan.explain) said = said || line.find(b) != std::string::npos;
    EXPECT_TRUE(said) << b;
}

// The trilinear gradient is the interpolant's exact derivative: against central differences of
// densityAtCell with a step of 1e-5 (truncation ~1e-10; densityAtCell forms its corner differences in float,
// 6e-8 of a difference below 1, so 2e-7). Smooth normals: at a voxel centre, the voxel's central
// difference, and continuous across a cell face (both cells give the same value there).
TEST(Shading, ExactAndSmoothTrilinearGradients)
{
    Volume vol = randomGrid(4, 31);
    Random rnd(3);
    for (int i = 0; i < 50; ++i) {
        const glm::dvec3 q(0.5 + 2 * rnd(), 0.5 + 2 * rnd(), 0.5 + 2 * rnd());
        const glm::dvec3 g = gradientAtCell(vol.tree, Filter::Trilinear, q);
        const double e = 1e-5;
        for (int k = 0; k < 3; ++k) {
            glm::dvec3 a = q, b2 = q;
            a[k] -= e;
            b2[k] += e;
            const double fd = (densityAtCell(vol.tree, Filter::Trilinear, b2) - densityAtCell(vol.tree, Filter::Trilinear, a)) / (2 * e);
            EXPECT_NEAR(g[k], fd, 2e-7) << i << " " << k;
        }
    }
    const glm::dvec3 at = smoothGradientAtCell(vol.tree, glm::dvec3(2, 2, 1));
    EXPECT_NEAR(at.x, 0.5 * (vol.tree.valueAt({3, 2, 1}) - double(vol.tree.valueAt({1, 2, 1}))), 1e-12);
    EXPECT_NEAR(at.z, 0.5 * (vol.tree.valueAt({2, 2, 2}) - double(vol.tree.valueAt({2, 2, 0}))), 1e-12);
    const glm::dvec3 below = smoothGradientAtCell(vol.tree, glm::dvec3(1.999999999999, 1.3, 1.6)),
                     above = smoothGradientAtCell(vol.tree, glm::dvec3(2.0, 1.3, 1.6));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(below[k], above[k], 1e-9) << k;
}

// Gradient opacity: in a tent field f = 1 + 0.02 min(z, 20 - z) the gradient's magnitude is 0.02 in every
// cell where the transfer function is opaque at all (values 1.05 to 1.15, voxels 2 to 8 and 12 to 18,
// whose central differences are 0.02 too; the ramps to 0 outside hold only values below 1), so
// the factor "0:0;0.04:1" is 0.5 there and a march or the slices with it equal the same method with the
// transfer function's opacities halved, to rounding (1e-6, float pixels). The exact integrator refuses it
// (no closed form follows the gradient).
TEST(GradientOpacity, ScalesExtinctionByTheFactorOfTheGradientsMagnitude)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 12; ++x)
        for (int y = 0; y < 12; ++y)
            for (int z = 0; z <= 20; ++z) b.setVoxel({x, y, z}, float(1.0 + 0.02 * std::min(z, 20 - z)));
    Volume vol = b.build();
    MediumDesc with = withTf("0:1,0.5,0.2,0;1.05:1,0.5,0.2,0;1.1:0.2,0.5,1,0.3;1.12:0.2,0.5,1,0.3;1.15:1,1,1,0");
    with.gradientOpacity = parseGradientOpacity("0:0;0.04:1", "test");
    MediumDesc halved = withTf("0:1,0.5,0.2,0;1.05:1,0.5,0.2,0;1.1:0.2,0.5,1,0.15;1.12:0.2,0.5,1,0.15;1.15:1,1,1,0");
    Camera cam = orthoAlongZ();
    for (IntegratorType t : {IntegratorType::March, IntegratorType::Slices}) {
        IntegratorDesc integ;
        integ.type = t;
        integ.step = 0.3;
        integ.threshold = 0.0;
        RenderStats s;
        const Image a = renderFrame(cam, LoadedScene::single(&vol, with, {}, integ), FilmDesc{}, {1, false}, s);
        const Image h = renderFrame(cam, LoadedScene::single(&vol, halved, {}, integ), FilmDesc{}, {1, false}, s);
        for (size_t i = 0; i < a.rgba.size(); ++i) EXPECT_NEAR(a.rgba[i], h.rgba[i], 1e-6) << int(t) << " " << i;
        EXPECT_GT(a.pixel(0, 0)[3], 0.05f);
    }
    IntegratorDesc exact;
    EXPECT_THROW(makePlan(LoadedScene::single(&vol, with, {}, exact)), UsageError);
    EXPECT_THROW(parseGradientOpacity("1:0.5;0.5:1", "test"), ValueError);
    EXPECT_THROW(parseGradientOpacity("0:1.5", "test"), ValueError);
}

// A transfer function's layer is recorded in windows of 48 cells while front to back goes on, so that an
// opaque ray stops recording soon after it turns opaque. Along a random grid 130 cells deep (three windows
// and a part), front to back with windows equals back to front, which records the whole ray at once, for
// the exact integrator, the march and the pre-integrated march: to what the threshold leaves out (1e-6 of
// the transmittance) plus float pixels, 2e-6. Made opaque (opacities times 50), front to back walks
// fewer than half the cells back to front walks.
TEST(Windows, FrontToBackInWindowsEqualsTheWholeRay)
{
    GridBuilder b(1.0);
    Random rnd(41);
    for (int x = 0; x < 6; ++x)
        for (int y = 0; y < 6; ++y)
            for (int z = 0; z < 130; ++z) b.setVoxel({x, y, z}, float(rnd()));
    Volume vol = b.build();
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {2.5, 2.5, -10};
    cam.lookAt = {2.7, 2.6, 60};
    cam.orthoWidth = 4;
    cam.width = cam.height = 4;
    cam.prepare();
    const MediumDesc thin = withTf("0:0,0,0,0;0.3:0.2,0.4,1,0.01;0.55:1,0.3,0.1,0.06;0.7:1,0.6,0.2,0.01;1:1,1,1,0.03");
    const MediumDesc thick = withTf("0:0,0,0,0;0.3:0.2,0.4,1,0.5;0.55:1,0.3,0.1,3;0.7:1,0.6,0.2,0.5;1:1,1,1,1.5");
    for (IntegratorType t : {IntegratorType::Exact, IntegratorType::March, IntegratorType::PreIntegrated}) {
        IntegratorDesc integ;
        integ.type = t;
        integ.step = 0.5;
        RenderStats sf, sb;
        const Image front = renderFrame(cam, LoadedScene::single(&vol, thin, {}, integ), FilmDesc{}, {1, false}, sf);
        integ.backToFront = true;
        const Image back = renderFrame(cam, LoadedScene::single(&vol, thin, {}, integ), FilmDesc{}, {1, false}, sb);
        for (size_t i = 0; i < front.rgba.size(); ++i) EXPECT_NEAR(front.rgba[i], back.rgba[i], 2e-6) << int(t) << " " << i;
        EXPECT_GT(front.pixel(1, 1)[3], 0.3f);
        EXPECT_LT(front.pixel(1, 1)[3], 0.999f);  // light from the far end counts
        RenderStats of, ob;
        integ.backToFront = false;
        renderFrame(cam, LoadedScene::single(&vol, thick, {}, integ), FilmDesc{}, {1, false}, of);
        integ.backToFront = true;
        renderFrame(cam, LoadedScene::single(&vol, thick, {}, integ), FilmDesc{}, {1, false}, ob);
        EXPECT_LT(2 * of.cells, ob.cells) << int(t);
    }
}
