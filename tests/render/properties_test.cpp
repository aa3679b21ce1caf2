// Properties that realistic bugs broke without any other test failing (issue 29), each checked against
// its specification: a closed form, an independent brute force, or numbers another tool published.
// Transfer functions' extinction bounds and delta tracking through them; a scan stored shifted; every root
// of a cell's cubic; object order with a perspective camera; pre-integration's front and back; nearest
// gradients and the shading weight; motion blur with velocities below 0; the depth layer of several
// volumes; presets between their rows and a colormap's colours at known fractions.
#include "brume/io/image.h"
#include "brume/render/iso.h"
#include "brume/render/layered.h"
#include "brume/render/motion.h"
#include "brume/render/pathtrace.h"
#include "brume/render/preintegrate.h"
#include "brume/render/renderer.h"
#include "brume/render/shading.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

using namespace brume;
using namespace brume::test;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// A random transfer function: 2 to 8 points over [0, 1] at least 0.02 apart, opacities in [0, 0.9], as
// extinction or (perDistance) per a random unit distance.
TransferFunction randomTransfer(Random& rnd, bool perDistance)
{
    TransferFunction tf;
    const int n = 2 + int(rnd() * 7);
    double v = 0.02 * rnd();
    for (int i = 0; i < n; ++i) {
        TransferPoint p;
        p.value = v;
        p.color = {rnd(), rnd(), rnd()};
        p.opacity = 0.9 * rnd();
        tf.points.push_back(p);
        v += 0.02 + rnd() * (1.0 - v) / (n - i);
    }
    if (perDistance) tf.unitDistance = 0.3 + 1.7 * rnd();
    validateTransferFunction(tf, "random");
    return tf;
}

// Brute force: the midpoint rule with n steps of kappa(value) along o + t d over [0, tmax].
double bruteDepth(const Volume& vol, const TransferFunction& tf, Filter f, const glm::dvec3& o, const glm::dvec3& d, double tmax, int n)
{
    const CellRay r = toCellRay(vol, f, o, d);
    double sum = 0.0;
    const double h = tmax / n;
    for (int i = 0; i < n; ++i) sum += tf.extinction(densityAtCell(vol.tree, f, r.o + ((i + 0.5) * h) * r.d)) * h;
    return sum;
}

// The same function with every control value moved by `by`.
TransferFunction shifted(TransferFunction tf, double by)
{
    for (TransferPoint& p : tf.points) p.value += by;
    return tf;
}

double largestDifference(const Image& a, const Image& b)
{
    double most = 0.0;
    for (size_t i = 0; i < a.rgba.size(); ++i) most = std::max(most, std::abs(double(a.rgba[i]) - b.rgba[i]));
    return most;
}

double largestAlpha(const Image& img)
{
    double most = 0.0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) most = std::max(most, double(img.rgba[i]));
    return most;
}

} // namespace

// --- 1. The extinction bound over a value range, and delta tracking through a transfer function ---

// The bound over [lo, hi] is at least kappa at each of 20001 values across the range (1e-12 relative:
// rounding), and no more than the largest of them plus what kappa can rise between two neighbours:
// L * spacing, L the steepest slope of kappa (the opacity's steepest slope, over (1 - 0.9) d0 with a unit
// distance, where kappa = -ln(1 - a) / d0). Random functions, random ranges (some beyond the ends), both
// ways of reading opacity, through the function and through its medium.
TEST(Properties, ExtinctionBoundHoldsAtEveryValueInsideTheRange)
{
    Random rnd(2929);
    for (int trial = 0; trial < 200; ++trial) {
        const bool perDistance = trial % 2 == 1;
        const TransferFunction tf = randomTransfer(rnd, perDistance);
        const auto medium = transferMedium(tf);
        double steepest = 0.0;
        for (size_t i = 0; i + 1 < tf.points.size(); ++i)
            steepest = std::max(steepest, std::abs(tf.points[i + 1].opacity - tf.points[i].opacity) /
                                              (tf.points[i + 1].value - tf.points[i].value));
        if (perDistance) steepest /= (1.0 - 0.9) * tf.unitDistance;
        double lo = -0.2 + 1.4 * rnd(), hi = -0.2 + 1.4 * rnd();
        if (lo > hi) std::swap(lo, hi);
        const int n = 20000;
        const double spacing = (hi - lo) / n;
        double sampled = 0.0;
        for (int i = 0; i <= n; ++i) sampled = std::max(sampled, tf.extinction(lo + i * spacing));
        const double bound = tf.maxExtinction(lo, hi);
        EXPECT_GE(bound, sampled * (1.0 - 1e-12)) << trial << " " << tf.describe() << " over " << lo << " .. " << hi;
        EXPECT_LE(bound, sampled + steepest * spacing + 1e-12) << trial;
        EXPECT_DOUBLE_EQ(medium->maxExtinction(lo, hi).x, bound) << trial;
    }
}

// Delta tracking through a transfer function (not proportional: its majorant is the function's bound over
// each node's values) escapes with the exact transmittance: binomial, 4.5 standard errors (a false
// failure about once in 150000 runs). The function peaks at 0.5, inside the grid's values 0.05 .. 0.95, so
// a majorant from the ends of a node's range alone (about 0.03) would sit far below the peak (1.2). Ratio
// tracking through the same function averages to it (4.5 standard errors). The exact transmittance is
// the layered integrator's, checked first against a 1e6-step midpoint rule over 30 units: its error is
// O(h^2) at the trilinear field's kinks (below 1e-6 in depth), and for the nearest filter up to h / 2
// times kappa's jump (at most 1.2) at each of the ~30 voxel faces crossed (5e-4; 1e-3 allowed), both far
// below the statistical tolerance (4.5 standard errors are ~5e-3 in T).
TEST(Properties, DeltaTrackingThroughATransferFunctionIsUnbiased)
{
    const Volume vol = heterogeneous();
    const TransferFunction tf = parseTransferFunction("0:0;0.3:0.05;0.5:1.2;0.7:0.05;1:0.02", "test");
    for (Filter f : {Filter::Trilinear, Filter::Nearest}) {
        Layer layer{&vol, transferMedium(tf), "test"};
        RayContext ctx = layerContext(layer, f, 0.0);
        ASSERT_FALSE(ctx.proportional);
        const glm::dvec3 o(-8, 1.3, -0.4), d = glm::normalize(glm::dvec3(1, -0.1, 0.05));
        WalkCounters c;
        const double exact = transmittance(ctx, o, d, kInf, c).x;
        ASSERT_NEAR(-std::log(exact), bruteDepth(vol, tf, f, o, d, 30.0, 1000000), f == Filter::Trilinear ? 1e-6 : 1e-3) << int(f);
        ASSERT_GT(exact, 0.05) << int(f);  // the test means something: neither 0 nor 1
        ASSERT_LT(exact, 0.95) << int(f);
        Rng rng(5, 17 + uint64_t(f));
        const int n = 40000;
        int escaped = 0;
        double sum = 0.0, sum2 = 0.0;
        for (int i = 0; i < n; ++i) {
            double t, value;
            escaped += !deltaTrack(ctx, -1, o, d, kInf, rng, t, value, c);
            const double r = ratioTracking(ctx, o, d, kInf, rng, c).x;
            sum += r;
            sum2 += r * r;
        }
        const double p = double(escaped) / n;
        EXPECT_NEAR(p, exact, 4.5 * std::sqrt(exact * (1 - exact) / n)) << int(f);
        const double mean = sum / n, var = std::max(0.0, sum2 / n - mean * mean);
        EXPECT_NEAR(mean, exact, 4.5 * std::sqrt(var / n) + 1e-12) << int(f);
    }
}

// The exact transmittance through a transfer function (shadow rays, the depth layer, the random walks'
// reference) with the nearest filter, where neighbouring voxels differ: two blocks of values 0.3 and 0.8,
// 10 voxels each along +z (z in [-0.5, 9.5) and [9.5, 19.5)), kappa = 0.1 v: the depth across both is
// 0.1 (0.3 * 10 + 0.8 * 10), and the transmittance falls to 1/2 where it reaches ln 2, at
// z = 9.5 + (ln 2 - 0.3) / 0.08 (20 + that along the view). Each voxel's own value holds up to its far
// face, not its neighbour's. The voxels are floats (0.3f, 0.8f in the closed forms): 1e-12 relative for
// the transmittance (double rounding), 1e-6 for the depth layer (its bisection's 1e-9 of the range and
// float).
TEST(Properties, TransmittanceThroughATransferFunctionKeepsEachNearestVoxelsValue)
{
    GridBuilder gb(1.0);
    gb.fillBox({0, 0, 0}, {9, 9, 9}, 0.3f);
    gb.fillBox({0, 0, 10}, {9, 9, 19}, 0.8f);
    const Volume vol = gb.build();
    const MediumDesc m = withTf("0:1,1,1,0;1:1,1,1,0.1");
    Layer layer{&vol, transferMedium(*m.transfer), "test"};
    const RayContext ctx = layerContext(layer, Filter::Nearest, 0.0);
    const double lo = 0.1 * double(0.3f), hi = 0.1 * double(0.8f);
    WalkCounters c;
    const double T = transmittance(ctx, glm::dvec3(4.3, 4.6, -20), glm::dvec3(0, 0, 1), kInf, c).x;
    EXPECT_NEAR(T, std::exp(-10.0 * (lo + hi)), 1e-12 * T);
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    FilmDesc film;
    film.aovs = {"depth"};
    RenderStats stats;
    const Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&vol, m, {}, integ), film, {1, false}, stats);
    const double z = 9.5 + (std::log(2.0) - 10.0 * lo) / hi;
    EXPECT_NEAR(img.channels.at(0).values[0], 20.0 + z, 1e-6 * (20.0 + z));
}

// --- 2. A scan stored shifted ---

// The same stored tree read as it is and as a scan shifted by -1000 (true value = stored - 1000): an
// explicit transfer function, a colormap over a --tf-range, a colormap over the data's range, an
// isovalue alone and one inside a transfer function, each given in true values, draw the same image. The
// control values move by 1000 and back, which rounds them by about 1e-13: far below float pixels (1e-6).
TEST(Properties, ShiftedScanDrawsTheSameImageInTrueValues)
{
    Volume plain = randomGrid(10, 7), scan = randomGrid(10, 7);
    scan.valueOffset = -1000.0;
    const double off = scan.valueOffset;
    glm::dvec3 lo, hi;
    plain.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, CameraType::Perspective, 40, 16, 16);
    cam.prepare();
    IntegratorDesc integ;
    integ.threshold = 0.0;

    struct Case {
        const char* name;
        MediumDesc plain, scan;
    };
    std::vector<Case> cases;
    {
        MediumDesc m = withTf(kTf), s = m;
        s.transfer = shifted(*m.transfer, off);
        cases.push_back({"transfer function", m, s});
    }
    {
        MediumDesc m = withTf("viridis"), s = m;
        m.transfer->rangeGiven = s.transfer->rangeGiven = true;
        m.transfer->rangeLo = 0.25;
        m.transfer->rangeHi = 0.85;
        s.transfer->rangeLo = 0.25 + off;
        s.transfer->rangeHi = 0.85 + off;
        cases.push_back({"colormap over --tf-range", m, s});
    }
    {
        MediumDesc m = withTf("magma");
        cases.push_back({"colormap over the data's range", m, m});
    }
    {
        MediumDesc m, s;
        m.isosurfaces = {IsoSurface{0.45, {0.8, 0.6, 0.3}, 1.0}};
        s.isosurfaces = {IsoSurface{0.45 + off, {0.8, 0.6, 0.3}, 1.0}};
        cases.push_back({"isosurface", m, s});
    }
    {
        MediumDesc m = withTf(kTf), s = m;
        s.transfer = shifted(*m.transfer, off);
        m.isosurfaces = {IsoSurface{0.62, {0.3, 0.9, 0.4}, 0.5}};
        s.isosurfaces = {IsoSurface{0.62 + off, {0.3, 0.9, 0.4}, 0.5}};
        cases.push_back({"isosurface inside a transfer function", m, s});
    }
    for (const Case& c : cases) {
        RenderStats st;
        const Image a = renderFrame(cam, LoadedScene::single(&plain, c.plain, {}, integ), FilmDesc{}, {2, false}, st);
        const Image b = renderFrame(cam, LoadedScene::single(&scan, c.scan, {}, integ), FilmDesc{}, {2, false}, st);
        EXPECT_LT(largestDifference(a, b), 1e-6) << c.name;
        EXPECT_GT(largestAlpha(a), 0.3) << c.name << ": something to compare";
    }
}

// A function transparent over such a scan's values is refused naming, in true values, both the data's
// values and where its opacity is above 0 (the stretch between the control points around it): here only
// between -500 and -300, or only below -2000, while the data lie in -1000 .. -999.
TEST(Properties, TransparentFunctionOnAShiftedScanIsRefusedInTrueValues)
{
    Volume scan = randomGrid(10, 7);
    scan.valueOffset = -1000.0;
    const auto refusal = [&](const char* spec) {
        return makePlan(LoadedScene::single(&scan, withTf(spec), {}, IntegratorDesc{})).blank;
    };
    const std::string between = refusal("-500:1,1,1,0;-400:1,1,1,1;-300:1,1,1,0");
    EXPECT_NE(between.find("transparent over the data's values (-1000 .. -999"), std::string::npos) << between;
    EXPECT_NE(between.find("above 0 only between -500 and -300,"), std::string::npos) << between;
    const std::string below = refusal("-3000:1,1,1,1;-2000:1,1,1,0");
    EXPECT_NE(below.find("above 0 only below -2000,"), std::string::npos) << below;
    const std::string above = refusal("0:1,1,1,0;100:1,1,1,1");
    EXPECT_NE(above.find("above 0 only above 0,"), std::string::npos) << above;
}

// --- 3. Every root of a cell's cubic ---

// Along the diagonal of a cell (corners c_ijk, index dx*4 + dy*2 + dz), the trilinear value is the cubic
// in Bernstein form with coefficients c000, (c100 + c010 + c001) / 3, (c110 + c101 + c011) / 3, c111. Each
// cell here is built so that this cubic rises to a maximum, falls to a minimum and rises again inside the
// cell, with the isovalue halfway between them (at least 0.05 from either) and the cell's ends beyond it
// by at least 0.1: three crossings, which survive the small tilts of the rays below. The crossings
// isoCrossings reports inside the cell equal those of a brute-force search (sign changes every 1e-4,
// then bisection to 1e-14): the same number (three), each to 1e-9 (both searches stop within 1e-14, and
// the isovalue's 0.05 from the extremes keeps the slope at each root well away from 0).
TEST(Properties, IsoCrossingsFindAllThreeRootsOfACellsCubic)
{
    Random rnd(31337);
    int cells = 0, rays = 0;
    while (cells < 8) {
        // Bernstein coefficients b0 < k < b3 with an interior maximum above k and minimum below it.
        const double b[4] = {0.2 * rnd(), 0.9 + 0.8 * rnd(), 0.2 * rnd(), 0.5 + 0.6 * rnd()};
        auto p = [&](double s) {
            const double r = 1 - s;
            return b[0] * r * r * r + 3 * b[1] * s * r * r + 3 * b[2] * s * s * r + b[3] * s * s * s;
        };
        // p' = 3 [(b1 - b0) r^2 + 2 (b2 - b1) s r + (b3 - b2) s^2]: a quadratic in s.
        const double A = (b[1] - b[0]) - 2 * (b[2] - b[1]) + (b[3] - b[2]), B = -2 * (b[1] - b[0]) + 2 * (b[2] - b[1]),
                     C = b[1] - b[0];
        const double disc = B * B - 4 * A * C;
        if (!(A != 0.0 && disc > 0.0)) continue;
        double s1 = (-B - std::sqrt(disc)) / (2 * A), s2 = (-B + std::sqrt(disc)) / (2 * A);
        if (s1 > s2) std::swap(s1, s2);
        if (!(s1 > 0.1 && s2 < 0.9)) continue;
        const double top = p(s1), bottom = p(s2), k = 0.5 * (top + bottom);
        if (!(top - bottom > 0.1 && b[0] < k - 0.1 && b[3] > k + 0.1)) continue;
        // Corners: c000 = b0, c111 = b3, the middle coefficients' three corners sharing 3 b1 and 3 b2.
        auto split = [&](double total, float out[3]) {
            const double w[3] = {0.5 + rnd(), 0.5 + rnd(), 0.5 + rnd()}, sum = w[0] + w[1] + w[2];
            for (int i = 0; i < 3; ++i) out[i] = float(total * w[i] / sum);
        };
        float c[8], one[3], two[3];
        split(3 * b[1], one);
        split(3 * b[2], two);
        c[0] = float(b[0]);
        c[4] = one[0], c[2] = one[1], c[1] = one[2];   // 100, 010, 001
        c[6] = two[0], c[5] = two[1], c[3] = two[2];   // 110, 101, 011
        c[7] = float(b[3]);
        GridBuilder gb(1.0);
        for (int i = 0; i < 8; ++i) gb.setVoxel({i >> 2, (i >> 1) & 1, i & 1}, c[i]);
        const Volume vol = gb.build();
        ++cells;
        for (int j = 0; j < 4; ++j) {
            const glm::dvec3 o = glm::dvec3(-1.0) + 0.04 * glm::dvec3(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
            const glm::dvec3 d = glm::normalize(glm::dvec3(1.0) + 0.04 * glm::dvec3(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5));
            double tin = 0.0, tout = kInf;
            ASSERT_TRUE(clipToBox(o, d, glm::dvec3(0.0), glm::dvec3(1.0), tin, tout));
            auto f = [&](double t) { return densityAtCell(vol.tree, Filter::Trilinear, o + t * d) - k; };
            std::vector<double> brute;
            const double h = 1e-4;
            double a = tin, fa = f(a);
            for (double t = tin + h; a < tout; t = std::min(tout, t + h)) {
                const double ft = f(t);
                if ((fa < 0.0) != (ft < 0.0)) {
                    double l = a, r = t;
                    while (r - l > 1e-14) {
                        const double m = 0.5 * (l + r);
                        ((f(m) < 0.0) == (fa < 0.0) ? l : r) = m;
                    }
                    brute.push_back(0.5 * (l + r));
                }
                a = t;
                fa = ft;
            }
            ASSERT_EQ(brute.size(), 3u) << "the cell must hold three crossings along the ray";
            std::vector<double> found;
            TraversalCounters counters;
            isoCrossings(vol, Filter::Trilinear, {k}, o, d, [&](const IsoHit& hit) {
                if (hit.t > tin && hit.t < tout) found.push_back(hit.t);
                return true;
            }, counters);
            ASSERT_EQ(found.size(), brute.size()) << "cell " << cells << " ray " << j;
            for (size_t i = 0; i < found.size(); ++i) EXPECT_NEAR(found[i], brute[i], 1e-9) << cells << " " << j << " " << i;
            ++rays;
        }
    }
    EXPECT_EQ(rays, 32);
}

// --- 5. Object order with a perspective camera: ObjectOrder.EqualsThePerRayMarchWithEitherCamera ---

// --- 6. Pre-integration's front and back ---

namespace {

// The segment of length h whose value runs linearly from sf to sb through a piecewise-linear transfer
// function (opacity as extinction): light = h int_0^1 C(v(u)) kappa(v(u)) exp(-tau(u)) du, tau(u) = h
// int_0^u kappa. Cut where v crosses a control value, kappa and C are linear in u on each piece and tau
// is a quadratic there (closed form); the light by composite Simpson with 20000 intervals a piece (the
// integrand is smooth on each: error ~1e-16).
void segmentReference(const TransferFunction& tf, double sf, double sb, double h, double& tau, glm::dvec3& light)
{
    std::vector<double> cuts{0.0, 1.0};
    if (sf != sb)
        for (const TransferPoint& p : tf.points) {
            const double u = (p.value - sf) / (sb - sf);
            if (u > 0.0 && u < 1.0) cuts.push_back(u);
        }
    std::sort(cuts.begin(), cuts.end());
    tau = 0.0;
    light = glm::dvec3(0.0);
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        const double u0 = cuts[i], u1 = cuts[i + 1], len = u1 - u0;
        const double k0 = tf.extinction(sf + (sb - sf) * u0), k1 = tf.extinction(sf + (sb - sf) * u1);
        const glm::dvec3 c0 = tf.color(sf + (sb - sf) * u0), c1 = tf.color(sf + (sb - sf) * u1);
        auto integrand = [&](double w) {  // w in [0, 1] across the piece
            const double kappa = k0 + (k1 - k0) * w, before = tau + h * len * (k0 * w + 0.5 * (k1 - k0) * w * w);
            return (c0 + (c1 - c0) * w) * kappa * std::exp(-before);
        };
        const int n = 20000;
        glm::dvec3 sum = integrand(0.0) + integrand(1.0);
        for (int j = 1; j < n; ++j) sum += (j % 2 ? 4.0 : 2.0) * integrand(double(j) / n);
        light += h * len * sum / (3.0 * n);
        tau += h * len * 0.5 * (k0 + k1);
    }
}

} // namespace

// A transfer function whose colour and opacity differ along the segment (opaque red-orange near 0.35,
// thin blue near 0.6, dense green near 1): the table's entry for a front value f and a back value b is the
// segment's closed form from f to b, and the entry (b, f) that from b to f, which differs (the same depth,
// but the light from what lies in front is less hidden). The table's nodes are at multiples of 0.1 (11
// entries over [0, 1]), so the lookups below read one entry each; the entries are Gauss-Legendre
// quadratures to ~1e-10: tolerance 1e-9.
TEST(Properties, PreIntegrationTableDistinguishesFrontFromBack)
{
    const TransferFunction tf = parseTransferFunction("0:1,0,0,0;0.35:1,0.5,0,3;0.6:0,0.3,1,0.4;1:0.2,1,0.2,1.5", "test");
    const auto medium = transferMedium(tf);
    const double h = 0.9;
    const PreIntegrationTable table(*medium, 1.0, h, 11);
    const struct { double f, b; } pairs[] = {{0.2, 0.8}, {0.1, 0.5}, {0.3, 1.0}, {0.0, 0.7}};
    for (const auto& pr : pairs) {
        double tauFB, tauBF;
        glm::dvec3 lightFB, lightBF;
        segmentReference(tf, pr.f, pr.b, h, tauFB, lightFB);
        segmentReference(tf, pr.b, pr.f, h, tauBF, lightBF);
        EXPECT_GT(glm::length(lightFB - lightBF), 0.05) << pr.f << " " << pr.b << ": the order must matter";
        glm::dvec3 tau, light;
        table.lookup(pr.f, pr.b, tau, light);
        EXPECT_NEAR(tau.x, tauFB, 1e-9) << pr.f << " " << pr.b;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(light[c], lightFB[c], 1e-9) << pr.f << " " << pr.b << " " << c;
        table.lookup(pr.b, pr.f, tau, light);
        EXPECT_NEAR(tau.x, tauBF, 1e-9) << pr.b << " " << pr.f;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(light[c], lightBF[c], 1e-9) << pr.b << " " << pr.f << " " << c;
        preintegrateSegment(*medium, pr.f, pr.b, h, tau, light);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(light[c], lightFB[c], 1e-9) << pr.f << " " << pr.b << " " << c;
    }
}

// The pre-integrated march along a field that is linear between its samples: v = 0.04 (z + 1) on voxels
// z = 0 .. 19, seen along +z through voxel centres from z = -5, segments of 1 from there, so each segment
// runs linearly between two voxel values (0 beyond the ends), each on a node of a 21-entry table over
// [0, 0.8]. The frame is the front-to-back composite of the segments' closed forms (above), to the
// table's quadrature (1e-9 an entry, 22 segments) and the float voxels' rounding of the lookups (~1e-8):
// 1e-7. A tenth of the opacities above, so that the ray is not opaque: each segment's order shows.
TEST(Properties, PreIntegratedMarchReadsEachSegmentFrontToBack)
{
    GridBuilder gb(1.0);
    for (int x = 0; x < 3; ++x)
        for (int y = 0; y < 3; ++y)
            for (int z = 0; z < 20; ++z) gb.setVoxel({x, y, z}, float(0.04 * (z + 1)));
    const Volume vol = gb.build();
    const TransferFunction tf = parseTransferFunction("0:1,0,0,0;0.35:1,0.5,0,0.3;0.6:0,0.3,1,0.04;1:0.2,1,0.2,0.15", "test");
    RenderPlan plan;
    plan.layers.push_back({&vol, transferMedium(tf), "test"});
    plan.integrator.threshold = 0.0;
    const LayeredContext lc = frameContext(plan);
    const PreIntegrationTable table(*plan.layers[0].medium, 0.8, 1.0, 21);
    WalkCounters counters;
    const RayResult pre = preintegratedMarch(lc, table, glm::dvec3(1.0, 1.0, -5.0), glm::dvec3(0, 0, 1), 0.0, counters);
    glm::dvec3 L(0.0);
    double T = 1.0;
    for (int z = -1; z < 20; ++z) {
        const double f = z < 0 ? 0.0 : double(float(0.04 * (z + 1))), b = z + 1 < 20 ? double(float(0.04 * (z + 2))) : 0.0;
        double tau;
        glm::dvec3 light;
        segmentReference(tf, f, b, 1.0, tau, light);
        L += T * light;
        T *= std::exp(-tau);
    }
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(pre.L[c], L[c], 1e-7) << c;
    EXPECT_NEAR(pre.T.x, T, 1e-7);
    EXPECT_GT(L.x, 0.3);
    EXPECT_GT(T, 0.05);  // not opaque: what lies behind each segment's front shows
}

// --- 7. Gradients and the shading weight ---

// A linear field f = 1.2 + 0.03 i + 0.02 j - 0.01 k over 12^3 voxels of 0.5 world units: central
// differences, the interpolant's derivative and interpolated central differences all give its slope,
// (0.03, 0.02, -0.01) per voxel, (0.06, 0.04, -0.02) per world unit, at any point a voxel away from the
// edges, for every filter. The voxels are floats (about 1e-7 of 1.5 each), so a difference is within
// 2e-7 index units, 4e-7 world units: tolerance 1e-6.
TEST(Properties, GradientsOfALinearFieldAreItsSlopeForEveryFilter)
{
    GridBuilder gb(0.5);
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 12; ++j)
            for (int k = 0; k < 12; ++k) gb.setVoxel({i, j, k}, float(1.2 + 0.03 * i + 0.02 * j - 0.01 * k));
    const Volume vol = gb.build();
    const glm::dvec3 slope(0.06, 0.04, -0.02);
    Random rnd(77);
    for (int n = 0; n < 40; ++n) {
        const glm::dvec3 x = 0.5 * glm::dvec3(2.0 + 7.0 * rnd(), 2.0 + 7.0 * rnd(), 2.0 + 7.0 * rnd());  // world
        const glm::dvec3 q(vol.indexFromWorld * glm::dvec4(x, 1.0));
        const glm::dvec3 nearest = worldGradient(vol, Filter::Nearest, x, false);
        const glm::dvec3 exact = worldGradient(vol, Filter::Trilinear, x, false);
        const glm::dvec3 smooth = worldGradient(vol, Filter::Trilinear, x, true);
        const glm::dvec3 indexNearest = gradientAtCell(vol.tree, Filter::Nearest, q + 0.5);
        for (int a = 0; a < 3; ++a) {
            EXPECT_NEAR(nearest[a], slope[a], 1e-6) << n << " " << a;
            EXPECT_NEAR(exact[a], slope[a], 1e-6) << n << " " << a;
            EXPECT_NEAR(smooth[a], slope[a], 1e-6) << n << " " << a;
            EXPECT_NEAR(indexNearest[a], 0.5 * slope[a], 1e-6) << n << " " << a;
        }
    }
}

// Shading's weight below 1, for every filter: the field 1 + 0.02 k over voxels of 0.5 (a slope of 0.04 per
// world unit along z) seen through a band of values that is opaque (kappa 5 over 1.1 to 1.3, 10 voxels:
// transmittance e^-25) and transparent elsewhere, with a constant colour C: the pixel is the shaded colour
// (1 - w) C + w (C (ka + kd |N.L|) + ks |N.H|^n), N = +z, w = |grad f| / g0 = 0.04 / 0.1 = 0.4 (world
// units). Nearest (central differences), trilinear exact and smooth, through the exact integrator, the
// march and the slices: 1e-6 (float pixels; e^-25 of the band's far side shows).
TEST(Properties, ShadingWeightBelowOneMatchesItsClosedFormForEveryFilter)
{
    const Volume vol = shadingRamp(0.5);
    const glm::dvec3 C(0.9, 0.5, 0.2);
    MediumDesc m = shadedBand();
    m.shading.gradientScale = 0.1;
    const glm::dvec3 d = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.lookAt = {7.5, 7.5, 4};
    cam.eye = cam.lookAt - 30.0 * d;
    cam.orthoWidth = 0.25;
    cam.width = cam.height = 1;
    cam.prepare();
    const glm::dvec3 n(0, 0, 1), toLight = -d, half = glm::normalize(toLight - d);
    const double w = 0.04 / 0.1;
    const glm::dvec3 want = (1 - w) * C + w * (C * (0.15 + 0.6 * std::abs(glm::dot(n, toLight))) +
                                              glm::dvec3(0.4 * std::pow(std::abs(glm::dot(n, half)), 8)));
    struct Way {
        Filter filter;
        bool smooth;
    } ways[] = {{Filter::Nearest, false}, {Filter::Trilinear, false}, {Filter::Trilinear, true}};
    for (const Way& way : ways)
        for (IntegratorType t : {IntegratorType::Exact, IntegratorType::March, IntegratorType::Slices}) {
            m.shading.smoothNormals = way.smooth;
            IntegratorDesc integ;
            integ.type = t;
            integ.filter = way.filter;
            integ.step = 0.25;
            RenderStats s;
            const Image img = renderFrame(cam, LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {1, false}, s);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(img.pixel(0, 0)[c], want[c], 1e-6) << "filter " << int(way.filter) << " smooth " << way.smooth << " type " << int(t) << " c " << c;
            EXPECT_NEAR(img.pixel(0, 0)[3], 1.0, 1e-6);
        }
}

// --- 8. Motion blur with velocities below 0: MotionBlur.MovesTheBoxAgainstNegativeVelocitiesPerAxis ---

// --- 9. The depth layer of several volumes ---

// Two boxes along the ray seen along +z from z = -20 (nearest filter): z in [-0.5, 9.5) of extinction
// 0.04 (depth 0.4) and z in [19.5, 29.5) of 0.05 (depth 0.5). Alone, neither brings the transmittance to
// 1/2 (exp(-0.4), exp(-0.5)); together it falls to 1/2 where their depth reaches ln 2, inside the second:
// z = 19.5 + (ln 2 - 0.4) / 0.05, 20 + that along the view. The second as a density volume and as a
// transfer function of the same extinction (another provider); then from a camera inside a box. 1e-6 relative: the bisection stops at
// 1e-9 of the range, the layer is float.
TEST(Properties, DepthOfSeveralVolumesIsWhereTheirCombinedTransmittanceIsOneHalf)
{
    const Volume front = zBox(0, 9, 1.0f), back = zBox(20, 29, 1.0f);
    MediumDesc a, b;
    a.sigmaA = glm::dvec3(0.04);
    b.sigmaA = glm::dvec3(0.05);
    const MediumDesc bTf = withTf("0:1,1,1,0;1:1,1,1,0.05");
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    FilmDesc film;
    film.aovs = {"depth"};
    auto depthOf = [&](const std::vector<SceneVolume>& volumes, const Camera& cam = orthoAlongZ()) {
        LoadedScene s;
        s.volumes = volumes;
        s.integrator = integ;
        RenderStats stats;
        const Image img = renderFrame(cam, s, film, {1, false}, stats);
        EXPECT_EQ(img.channels.at(0).name, "depth.Z");
        return double(img.channels.at(0).values[0]);
    };
    EXPECT_TRUE(std::isinf(depthOf({SceneVolume{&front, a}}))) << "the first alone never reaches 1/2";
    EXPECT_TRUE(std::isinf(depthOf({SceneVolume{&back, b}}))) << "nor the second";
    EXPECT_TRUE(std::isinf(depthOf({SceneVolume{&back, bTf}}))) << "nor the second as a transfer function";
    const double z = 19.5 + (std::log(2.0) - 0.4) / 0.05;
    EXPECT_NEAR(depthOf({SceneVolume{&front, a}, SceneVolume{&back, b}}), 20.0 + z, 1e-6 * (20.0 + z));
    EXPECT_NEAR(depthOf({SceneVolume{&back, b}, SceneVolume{&front, a}}), 20.0 + z, 1e-6 * (20.0 + z)) << "in any order";
    EXPECT_NEAR(depthOf({SceneVolume{&front, a}, SceneVolume{&back, bTf}}), 20.0 + z, 1e-6 * (20.0 + z));
    // From inside the first box, half a unit before its far side (z = 9.5), at extinction 4: the depth is
    // ln 2 / 4 ahead, a box that ends less than a unit ahead of the camera counting like any other.
    Camera inside = orthoAlongZ();
    inside.eye.z = 9.0;
    inside.lookAt.z = 20.0;
    inside.prepare();
    MediumDesc dense;
    dense.sigmaA = glm::dvec3(4.0);
    EXPECT_NEAR(depthOf({SceneVolume{&front, dense}}, inside), std::log(2.0) / 4.0, 1e-6);
}

// --- Presets between their rows, colormaps at known fractions ---

namespace {

// Slicer's presets.xml (Slicer/Slicer, Modules/Loadable/VolumeRendering/Resources/presets.xml) as
// published: scalarOpacity (v a ...) and colorTransfer (v r g b ...), the leading counts dropped.
struct Published {
    const char* name;
    std::vector<double> opacity, color;
};

const std::vector<Published>& published()
{
    static const std::vector<Published> p = {
        {"CT-AAA", {-3024, 0, 143.556, 0, 166.222, 0.686275, 214.389, 0.696078, 419.736, 0.833333, 3071, 0.803922},
         {-3024, 0, 0, 0, 143.556, 0.615686, 0.356863, 0.184314, 166.222, 0.882353, 0.603922, 0.290196, 214.389, 1, 1, 1,
          419.736, 1, 0.937033, 0.954531, 3071, 0.827451, 0.658824, 1}},
        {"CT-Bone", {-3024, 0, -16.4458, 0, 641.385, 0.715686, 3071, 0.705882},
         {-3024, 0, 0, 0, -16.4458, 0.729412, 0.254902, 0.301961, 641.385, 0.905882, 0.815686, 0.552941, 3071, 1, 1, 1}},
        {"CT-Soft-Tissue", {-2048, 0, -167.01, 0, -160, 1, 240, 1, 3661, 1},
         {-2048, 0, 0, 0, -167.01, 0, 0, 0, -160, 0.0556356, 0.0556356, 0.0556356, 240, 1, 1, 1, 3661, 1, 1, 1}},
        {"MR-Angio", {-2048, 0, 151.354, 0, 158.279, 0.4375, 190.112, 0.580357, 200.873, 0.732143, 3661, 0.741071},
         {-2048, 0, 0, 0, 151.354, 0, 0, 0, 158.279, 0.74902, 0.376471, 0, 190.112, 1, 0.866667, 0.733333, 200.873, 0.937255,
          0.937255, 0.937255, 3661, 1, 1, 1}},
        {"MR-Default", {0, 0, 20, 0, 40, 0.15, 120, 0.3, 220, 0.375, 1024, 0.5},
         {0, 0, 0, 0, 20, 0.168627, 0, 0, 40, 0.403922, 0.145098, 0.0784314, 120, 0.780392, 0.607843, 0.380392, 220, 0.847059,
          0.835294, 0.788235, 1024, 1, 1, 1}},
    };
    return p;
}

// VTK's piecewise-linear function through rows of `stride` numbers, column col, constant beyond the ends.
double piecewise(const std::vector<double>& rows, size_t stride, size_t col, double x)
{
    const size_t n = rows.size() / stride;
    if (x <= rows[0]) return rows[col];
    for (size_t i = 0; i + 1 < n; ++i) {
        const double x0 = rows[i * stride], x1 = rows[(i + 1) * stride];
        if (x <= x1) return rows[i * stride + col] + (rows[(i + 1) * stride + col] - rows[i * stride + col]) * (x - x0) / (x1 - x0);
    }
    return rows[(n - 1) * stride + col];
}

} // namespace

// Every preset reads as Slicer's two functions do, at each published value and between them (a quarter,
// half and three quarters of the way, and beyond the ends): the opacity per 1 world unit (VTK's default
// unit distance) and the colour, each the linear interpolation of its own rows. The opacity of 1 that
// CT-Soft-Tissue publishes is held just below 1 (1 - 1e-6: per unit distance, 1 is infinite extinction),
// so opacities agree to 2e-6 (that 1e-6 and its rounding), colours to 1e-12 (double rounding).
TEST(Properties, PresetsReadAsSlicersPublishedFunctionsBetweenTheirRows)
{
    ASSERT_EQ(transferPresetNames().size(), published().size());
    for (const Published& p : published()) {
        TransferFunction tf;
        ASSERT_TRUE(transferPreset(p.name, tf)) << p.name;
        EXPECT_EQ(tf.unitDistance, 1.0) << p.name;
        std::vector<double> at;
        for (const auto* rows : {&p.opacity, &p.color}) {
            const size_t stride = rows == &p.opacity ? 2 : 4;
            for (size_t i = 0; i < rows->size(); i += stride) {
                at.push_back((*rows)[i]);
                if (i + stride < rows->size())
                    for (double s : {0.25, 0.5, 0.75}) at.push_back((*rows)[i] + s * ((*rows)[i + stride] - (*rows)[i]));
            }
        }
        at.push_back(p.opacity.front() - 100.0);
        at.push_back(p.opacity[p.opacity.size() - 2] + 100.0);
        for (double v : at) {
            EXPECT_NEAR(tf.opacity(v), piecewise(p.opacity, 2, 1, v), 2e-6) << p.name << " at " << v;
            const glm::dvec3 c = tf.color(v);
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], piecewise(p.color, 4, 1 + size_t(k), v), 1e-12) << p.name << " at " << v << " " << k;
        }
    }
}

// Viridis at known fractions of its range, entry i of matplotlib's 256 at i / 255: the first entry at 0,
// the last at 1, and at 0.5 the mean of entries 127 and 128 (0.5 is halfway between 127 / 255 and
// 128 / 255), from matplotlib's published table (_cm_listed.py). Through the function, and through a
// frame: a box of constant value at the middle and at the top of a --tf-range of 10 .. 20, opaque
// (viridis' extinction 0.5 u per unit over 40 units: transmittance e^-10 at the middle, e^-20 at the top),
// shows the colour times 1 - T. The table holds six decimals as floats: 1e-6 (a spacing of 256 instead of
// 255 moves the middle by 2e-3).
TEST(Properties, ViridisColoursAtKnownFractionsOfItsRange)
{
    const glm::dvec3 first(0.267004, 0.004874, 0.329415), last(0.993248, 0.906157, 0.143936);
    const glm::dvec3 e127(0.128729, 0.563265, 0.551229), e128(0.127568, 0.566949, 0.550556), middle = 0.5 * (e127 + e128);
    const TransferFunction v = parseTransferFunction("viridis", "--tf");
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(v.color(0.0)[c], first[c], 1e-6) << c;
        EXPECT_NEAR(v.color(127.0 / 255.0)[c], e127[c], 1e-6) << c;
        EXPECT_NEAR(v.color(0.5)[c], middle[c], 1e-6) << c;
        EXPECT_NEAR(v.color(1.0)[c], last[c], 1e-6) << c;
    }
    for (const auto& [value, colour] : {std::pair<float, glm::dvec3>{15.0f, middle}, std::pair<float, glm::dvec3>{20.0f, last}}) {
        const Volume box = zBox(0, 39, value);
        MediumDesc m = withTf("viridis");
        m.transfer->rangeGiven = true;
        m.transfer->rangeLo = 10.0;
        m.transfer->rangeHi = 20.0;
        IntegratorDesc integ;
        integ.filter = Filter::Nearest;
        integ.threshold = 0.0;
        RenderStats s;
        const Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {}, integ), FilmDesc{}, {1, false}, s);
        const double u = (value - 10.0) / 10.0, alpha = -std::expm1(-0.5 * u * 40.0);
        EXPECT_NEAR(img.pixel(0, 0)[3], alpha, 1e-6) << value;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.pixel(0, 0)[c], colour[c] * alpha, 1e-6) << value << " " << c;
    }
}
