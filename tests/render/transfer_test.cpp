// Transfer functions against closed forms and brute force: a constant opacity over a box, a linear field
// through a linear transfer function, a cubic crossing a control value inside a cell, VTK's opacity
// correction, and bad input.
#include "brume/core/error.h"
#include "brume/render/layered.h"
#include "brume/render/mip.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace brume;
using namespace brume::test;

namespace {


IntegratorDesc exactNoCutoff(Filter f)
{
    IntegratorDesc integ;
    integ.filter = f;
    integ.threshold = 0.0;
    return integ;
}


// Voxels x, y in [0, n), z in [0, 20) of value offset + a uniform number in [0, 1).
void fillRandom(GridBuilder& b, Random& rnd, int n, double offset)
{
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(offset + rnd()));
}

// Brute force: the midpoint rule with n steps of kappa(value) along o + t d over [0, tmax].
double bruteDepth(const Volume& vol, const TransferFunction& tf, Filter f, glm::dvec3 o, glm::dvec3 d, double tmax, int n)
{
    CellRay r = toCellRay(vol, f, o, d);
    double sum = 0.0, h = tmax / n;
    for (int i = 0; i < n; ++i) {
        double t = (i + 0.5) * h;
        sum += tf.extinction(densityAtCell(vol.tree, f, r.o + t * r.d)) * h;
    }
    return sum;
}

} // namespace

// A box of constant value 0.5, 20 voxels deep along the ray. Nearest: kappa = k over exactly 20 units.
// Trilinear, with kappa rising linearly from 0 at the value 0 to k at 0.5: the depth is k times the
// integral of value / 0.5, which the trilinear ramps at both faces keep at 20 (each ramp cell holds 0.5 of
// a voxel). So alpha = 1 - exp(-20 k) and, with a constant colour C, the colour is C alpha (float pixels:
// 1e-6).
TEST(TransferFunction, ConstantOpacityOverABoxIsExpMinusKL)
{
    const double k = 0.07;
    Volume box = zBox(0, 19, 0.5f);
    const glm::dvec3 C(0.2, 0.5, 0.9);
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        MediumDesc m = withTf(f == Filter::Nearest ? "0.5:0.2,0.5,0.9,0.07" : "0:0.2,0.5,0.9,0;0.5:0.2,0.5,0.9,0.07");
        RenderStats stats;
        RenderPlan plan = makePlan(LoadedScene::single(&box, m, {}, exactNoCutoff(f)));
        EXPECT_EQ(plan.kernel, RayKernel::Layered);
        Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, stats);
        const double alpha = -std::expm1(-20.0 * k);
        EXPECT_NEAR(img.pixel(0, 0)[3], alpha, 1e-6) << int(f);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], C[c] * alpha, 1e-6) << int(f) << c;
    }
}

// f = 0.1 + 0.04 z (trilinear reproduces a linear field exactly), kappa(v) = 0.5 v on [0, 2] through the
// TF's two points: along +z through voxel centres z = 0..19 the depth is the integral of 0.5 (0.1 + 0.04 z)
// over the cells between them, plus the two ramp cells at the faces (to 0 at z = -1 and z = 20): closed
// forms below. A constant colour C makes the emission C (1 - T) exactly.
TEST(TransferFunction, LinearFieldThroughALinearTransferFunctionMatchesTheSymbolicIntegral)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 10; ++x)
        for (int y = 0; y < 10; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(0.1 + 0.04 * z));
    Volume vol = b.build();
    MediumDesc m = withTf("0:0.3,0.6,0.9,0;2:0.3,0.6,0.9,1");
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&vol, m, {}, exactNoCutoff(Filter::Trilinear)), FilmDesc{}, {1, false}, stats);
    // Interior: integral over z in [0, 19] of 0.5 (0.1 + 0.04 z) = 0.5 (1.9 + 0.02 * 361). Ramps: the value
    // falls linearly to 0 over one cell from v(0) = 0.1 and v(19) = 0.86: 0.5 * v / 2 each. The voxel
    // values are floats: their rounding (4e-9) is far below the tolerance.
    const double tau = 0.5 * (1.9 + 0.02 * 361.0) + 0.5 * 0.1 / 2 + 0.5 * 0.86 / 2;
    const double alpha = -std::expm1(-tau);
    EXPECT_NEAR(img.pixel(0, 0)[3], alpha, 1e-6);
    const double C[3] = {0.3, 0.6, 0.9};
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], C[c] * alpha, 1e-6) << c;
}

// One trilinear cell whose value along a diagonal ray is a cubic that crosses the control value 0.4, where
// kappa has a kink. Split there, Simpson is exact on both sides: the depth matches a brute-force midpoint
// rule with 2e6 steps (error ~ 1e-13) to 1e-10. Unsplit, Simpson over the cell is off by more than 1e-5:
// the test would see it.
TEST(TransferFunction, PiecesAreSplitWhereTheCubicCrossesAControlValue)
{
    GridBuilder b(1.0);
    const float c[8] = {0.0f, 0.9f, 0.2f, 0.7f, 0.8f, 0.1f, 0.6f, 1.0f};
    for (int k = 0; k < 8; ++k) b.setVoxel({k >> 2, (k >> 1) & 1, k & 1}, c[k]);
    Volume vol = b.build();
    TransferFunction tf = parseTransferFunction("0:0;0.4:3;1:0.5", "test");
    Layer layer{&vol, transferMedium(tf), "test"};
    RayContext ctx = layerContext(layer, Filter::Trilinear, 0.0);
    const glm::dvec3 o(0.02, 0.05, 0.01), d = glm::normalize(glm::dvec3(1.0, 0.93, 0.97));
    const double tmax = 1.6;
    WalkCounters counters;
    const double exact = -std::log(shapedTransmittance(ctx, o, d, tmax, counters).x);
    const double brute = bruteDepth(vol, tf, Filter::Trilinear, o, d, tmax, 2000000);
    EXPECT_NEAR(exact, brute, 1e-10);
    // The same cell without the split: Simpson over the ray's part inside the cell [t0, t1].
    CellRay r = toCellRay(vol, Filter::Trilinear, o, d);
    double t0 = 0, t1 = tmax;
    ASSERT_TRUE(clipToBox(r, glm::dvec3(0.0), glm::dvec3(1.0), t0, t1));
    auto kappa = [&](double t) { return tf.extinction(densityAtCell(vol.tree, Filter::Trilinear, r.o + t * r.d)); };
    const double unsplit = (t1 - t0) * (kappa(t0) + 4 * kappa(0.5 * (t0 + t1)) + kappa(t1)) / 6;
    const double inCell = bruteDepth(vol, tf, Filter::Trilinear, o + t0 * d, d, t1 - t0, 2000000);
    EXPECT_GT(std::abs(unsplit - inCell), 1e-5) << "the case must need the split";
}

// With a unit distance kappa = -ln(1 - a(v)) / d0 is not a polynomial: the same crossing cell as above, its
// depth by adaptive Gauss-Legendre against the 2e6-step midpoint rule (error ~1e-13): 1e-10.
TEST(TransferFunction, UnitDistanceDepthMatchesBruteForce)
{
    GridBuilder b(1.0);
    const float c[8] = {0.0f, 0.9f, 0.2f, 0.7f, 0.8f, 0.1f, 0.6f, 1.0f};
    for (int k = 0; k < 8; ++k) b.setVoxel({k >> 2, (k >> 1) & 1, k & 1}, c[k]);
    Volume vol = b.build();
    TransferFunction tf = parseTransferFunction("0:0;0.4:0.9;1:0.5", "test");
    tf.unitDistance = 0.7;
    Layer layer{&vol, transferMedium(tf), "test"};
    RayContext ctx = layerContext(layer, Filter::Trilinear, 0.0);
    const glm::dvec3 o(0.02, 0.05, 0.01), d = glm::normalize(glm::dvec3(1.0, 0.93, 0.97));
    WalkCounters counters;
    const double exact = -std::log(shapedTransmittance(ctx, o, d, 1.6, counters).x);
    EXPECT_NEAR(exact, bruteDepth(vol, tf, Filter::Trilinear, o, d, 1.6, 2000000), 1e-10);
}

// VTK's opacity correction: with opacity per unit distance, the march's step of length h has opacity
// 1 - (1 - a)^(h / d0), exact for a constant value: marches at steps 0.5 and 1 over a box of constant
// value agree with each other and with the exact integral up to the box's boundary steps (nearest filter:
// each march misplaces at most one step of the 20, so within alpha's derivative times one step).
TEST(TransferFunction, OpacityCorrectionMakesMarchesAgree)
{
    Volume box = zBox(0, 19, 0.5f);
    MediumDesc m = withTf("0.5:1,1,1,0.1");
    m.transfer->unitDistance = 2.0;  // opacity 0.1 per 2 units: kappa = -ln(0.9) / 2
    const double kappa = -std::log(0.9) / 2.0, alpha = -std::expm1(-20.0 * kappa);
    for (double step : {0.5, 1.0}) {
        IntegratorDesc integ = exactNoCutoff(Filter::Nearest);
        integ.type = IntegratorType::March;
        integ.step = step;
        RenderStats stats;
        Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {}, integ), FilmDesc{}, {1, false}, stats);
        EXPECT_NEAR(img.pixel(0, 0)[3], alpha, kappa * step) << step;  // one step of depth, times dalpha/dtau <= 1
    }
    RenderStats stats;
    Image exact = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {}, exactNoCutoff(Filter::Nearest)), FilmDesc{}, {1, false}, stats);
    EXPECT_NEAR(exact.pixel(0, 0)[3], alpha, 1e-6);
}

TEST(TransferFunction, BadInputIsRefusedNamingTheOption)
{
    for (const char* bad : {"", "1:0.5;0.5:0.2", "0:0.1;0:0.2", "nan:0.1", "0:-1", "0:1,1,1", "0:x", "0.5"}) {
        try {
            parseTransferFunction(bad, "--tf");
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const ValueError& e) {
            EXPECT_EQ(std::string(e.what()).rfind("--tf:", 0), 0u) << e.what();
        }
    }
    TransferFunction tf = parseTransferFunction("0:0.5;1:1", "--tf");
    tf.unitDistance = 1.0;
    EXPECT_THROW(validateTransferFunction(tf, "--tf"), ValueError);  // opacity 1 per unit distance
}

// Maximum intensity projection against brute force: the largest of 2e6 samples along each ray lies within
// the sampling's reach of the exact maximum (below it, by at most half a step times the largest slope,
// sqrt(3) * range per cell) and never above it (1e-12: rounding). Node skipping: a ray that meets a bright
// voxel first passes over the dim region behind it, which the composite walk of the same ray crosses.
TEST(MaximumIntensity, EqualsTheBruteForceMaximum)
{
    GridBuilder b(1.0);
    Random rnd(12345);
    fillRandom(b, rnd, 12, 0.0);
    b.setVoxel({3, 4, 40}, 5.0f);   // a bright voxel far along +z, in another leaf
    b.setVoxel({11, 0, 45}, 6.0f);  // the brightest, off the ray below: the walk cannot stop at the grid's maximum
    Volume vol = b.build();
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        for (int k = 0; k < 20; ++k) {
            const glm::dvec3 o(1 + 9 * rnd(), 1 + 9 * rnd(), -5.0), d = glm::normalize(glm::dvec3(rnd() - 0.5, rnd() - 0.5, 3.0));
            TraversalCounters c;
            double exact = 0.0;
            projectAlong(vol, f, Blend::Maximum, o, d, exact, c);
            const double tmax = 60.0;
            const int n = 2000000;
            const CellRay r = toCellRay(vol, f, o, d);
            double sampled = 0.0;
            for (int i = 0; i <= n; ++i) sampled = std::max(sampled, densityAtCell(vol.tree, f, r.o + (tmax * i / n) * r.d));
            EXPECT_LE(sampled, exact + 1e-12) << k;
            // Trilinear: within half a step times the steepest slope; nearest: the samples land in every
            // voxel the ray crosses for more than a step (the ray is never that close to an edge here).
            EXPECT_NEAR(sampled, exact, f == Filter::Trilinear ? 0.5 * tmax / n * std::sqrt(3.0) * 6.0 : 1e-12) << k << " " << int(f);
        }
    }
    TraversalCounters mip;
    const glm::dvec3 o(3.0, 4.0, 60.0), d(0, 0, -1);  // meets the bright voxel first
    double m = 0.0;
    EXPECT_TRUE(projectAlong(vol, Filter::Nearest, Blend::Maximum, o, d, m, mip));
    EXPECT_EQ(m, 5.0);
    WalkCounters wc;
    densityIntegral(vol, Filter::Nearest, o, d, 0, 1e30, &wc);
    EXPECT_LT(mip.cells, wc.cells / 4) << "nodes whose range cannot raise the maximum are not walked";
}

// A transfer-function layer shadows and hides a scattering slab: a slab of density rho (z in [0, L)) lit
// head-on along -z and seen along -z, under a layer of value 0.5 (z in [L, L + M)) whose transfer function
// gives extinction k and no colour. The light reaches the slab through k M and the camera sees it through
// k M again: L = exp(-2 k M) sigma_s rho p(-1) E (1 - exp(-2 sigma L)) / (2 sigma), sigma = sigma_t rho
// (the slab's closed form; float pixels: 2e-7 relative, as for the slab alone).
TEST(TransferFunction, ShadowsAndHidesOtherVolumesExactly)
{
    const float rho = 0.5f;
    const int L = 20, M = 6;
    Volume slabVol = slab(rho, L);
    GridBuilder b(1.0);
    b.fillBox({-200, -200, L}, {199, 199, L + M - 1}, 0.5f);
    Volume layer = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02, 0.04, 0.01);
    m.sigmaS = glm::dvec3(0.08, 0.05, 0.1);
    const double k = 0.09;
    MediumDesc tf = withTf("0.5:0,0,0,0.09");
    LightDesc light;
    light.direction = {0, 0, -1};
    light.intensity = 3.0;
    LoadedScene s;
    s.volumes = {SceneVolume{&slabVol, m}, SceneVolume{&layer, tf}};
    s.lights = {light};
    s.integrator = exactNoCutoff(Filter::Nearest);
    RenderStats stats;
    Image img = renderFrame(orthoDown(4), s, FilmDesc{}, {2, false}, stats);
    for (int c = 0; c < 3; ++c) {
        const double sg = (m.sigmaA[c] + m.sigmaS[c]) * rho;
        const double expected = std::exp(-2.0 * k * M) * m.sigmaS[c] * rho * (1.0 / (4.0 * M_PI)) * light.intensity *
                                -std::expm1(-2.0 * sg * L) / (2.0 * sg);
        EXPECT_NEAR(img.pixel(1, 2)[c], expected, 2e-7 * expected) << c;
    }
}

// Slicer's presets load, validate, and reproduce their published control points (a point of the opacity
// function and one of the colour function of CT-Bone, exactly as published).
TEST(TransferFunction, EveryPresetLoads)
{
    for (const std::string& name : transferPresetNames()) {
        TransferFunction tf = parseTransferFunction(name, "--tf");
        EXPECT_NO_THROW(validateTransferFunction(tf, name)) << name;
        EXPECT_GT(tf.unitDistance, 0.0) << name;
        EXPECT_GE(tf.points.size(), 4u) << name;
    }
    EXPECT_EQ(transferPresetNames().size(), 5u);
    TransferFunction bone = parseTransferFunction("CT-Bone", "--tf");
    EXPECT_DOUBLE_EQ(bone.opacity(641.385), 0.715686);
    const glm::dvec3 c = bone.color(-16.4458);
    EXPECT_DOUBLE_EQ(c.x, 0.729412);
    EXPECT_DOUBLE_EQ(c.y, 0.254902);
    EXPECT_DOUBLE_EQ(c.z, 0.301961);
    EXPECT_THROW(parseTransferFunction("CT-Nope", "--tf"), ValueError);
}

// The minimum and the average over the data a ray crosses (nearest: the voxels with a value), against
// 2e6 samples per ray: the minimum exactly (every voxel the ray crosses holds samples: the rays are not
// that close to an edge), the average within the sampling's error at the segments' ends (2 voxels of
// 1e6 samples over 60 units: below 1e-4).
TEST(MinimumAndAverage, EqualTheBruteForce)
{
    GridBuilder b(1.0);
    Random rnd(777);
    fillRandom(b, rnd, 12, 0.05);
    Volume vol = b.build();
    for (int k = 0; k < 10; ++k) {
        const glm::dvec3 o(2 + 8 * rnd(), 2 + 8 * rnd(), -5.0), d = glm::normalize(glm::dvec3(rnd() - 0.5, rnd() - 0.5, 4.0));
        TraversalCounters c;
        double mn = 0, avg = 0;
        ASSERT_TRUE(projectAlong(vol, Filter::Nearest, Blend::Minimum, o, d, mn, c));
        ASSERT_TRUE(projectAlong(vol, Filter::Nearest, Blend::Average, o, d, avg, c));
        const CellRay r = toCellRay(vol, Filter::Nearest, o, d);
        const int n = 2000000;
        double sampledMin = 1e30, sum = 0;
        long inside = 0;
        for (int i = 0; i < n; ++i) {
            const double v = densityAtCell(vol.tree, Filter::Nearest, r.o + (60.0 * (i + 0.5) / n) * r.d);
            if (v <= 0.0) continue;
            sampledMin = std::min(sampledMin, v);
            sum += v;
            ++inside;
        }
        EXPECT_EQ(mn, sampledMin) << k;
        EXPECT_NEAR(avg, sum / inside, 1e-4) << k;
    }
}

// The two compositing orders on a random grid (the real-file test needs ../shared): through a transfer
// function, with the threshold at 0 so that both sum every piece, they agree to rounding (1e-12 per
// pixel in double; float pixels: 1e-6).
TEST(CompositingOrder, BackToFrontEqualsFrontToBack)
{
    GridBuilder b(1.0);
    Random rnd(99);
    fillRandom(b, rnd, 10, 0.0);
    Volume vol = b.build();
    MediumDesc m = withTf("0:0,0,0,0;0.3:0.2,0.4,1,0.06;0.7:1,0.6,0.2,0.16;1:1,1,1,0.3");
    IntegratorDesc integ = exactNoCutoff(Filter::Trilinear);
    RenderStats s1, s2;
    Image front = renderFrame(orthoAlongZ(), LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {1, false}, s1);
    integ.backToFront = true;
    Image back = renderFrame(orthoAlongZ(), LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {1, false}, s2);
    for (size_t i = 0; i < front.rgba.size(); ++i) EXPECT_NEAR(back.rgba[i], front.rgba[i], 1e-6) << i;
    EXPECT_GT(front.pixel(0, 0)[0], 0.05f);  // something to agree on
    EXPECT_LT(front.pixel(0, 0)[3], 0.999f); // and not saturated: the order matters for a wrong operator
}

// Colormaps: matplotlib's tables as published (viridis' first and last entries), placed across the data's
// value range unless --tf-range gives one; gray is linear.
TEST(TransferFunction, ColormapsLoadAndSpanTheirRange)
{
    for (const std::string& name : transferColormapNames()) {
        TransferFunction tf = parseTransferFunction(name, "--tf");
        EXPECT_TRUE(tf.relative) << name;
        EXPECT_NO_THROW(validateTransferFunction(tf, name)) << name;
    }
    EXPECT_EQ(transferColormapNames().size(), 6u);
    TransferFunction v = parseTransferFunction("viridis", "--tf");
    EXPECT_NEAR(v.color(0.0).x, 0.267004, 1e-6);
    EXPECT_NEAR(v.color(1.0).y, 0.906157, 1e-6);
    TransferFunction placed = v.mapped(10.0, 20.0);
    EXPECT_NEAR(placed.color(20.0).x, v.color(1.0).x, 1e-12);
    EXPECT_NEAR(placed.opacity(15.0), v.opacity(0.5), 1e-12);
    Volume box = zBox(0, 19, 0.8f);
    MediumDesc m = withTf("gray");
    RenderPlan plan = makePlan(LoadedScene::single(&box, m, {}, exactNoCutoff(Filter::Nearest)));
    bool said = false;
    for (const std::string& line : plan.explain) said = said || line.find("colormap range: 0 to 0.8") != std::string::npos;
    EXPECT_TRUE(said) << "the range is the data's";
}
