// Single scattering in a dense medium (optical depth several per voxel), lit obliquely, against references
// computed here without brume's tree: a constant box of density 1, 32 voxels a side, seen along -z by an
// orthographic camera, lit by a sun along (-0.6, -0.5, -0.6). The nearest filter makes the density exactly
// the box: the camera transmittance is exponential and the shadow depth piecewise linear along each ray, so
// each pixel's radiance is a sum of exponential integrals (closed form). The trilinear filter ramps the
// density over one voxel at the faces: the reference integrates the exact trilinear density (a product of
// three piecewise-linear profiles) along shadow rays piece by piece, and the camera integral by adaptive
// Simpson to 1e-13.
#include "brume/render/phase.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

using namespace brume;

namespace {

constexpr int kN = 32;                      // voxels a side: indices 0 .. 31, voxel size 1
const double kSigmaA = 0.5, kSigmaS = 4.0;  // per unit density per world unit
const glm::dvec3 kSun = glm::normalize(glm::dvec3(-0.6, -0.5, -0.6));  // the way the light travels

Volume box()
{
    GridBuilder b(1.0);
    for (int x = 0; x < kN; ++x)  // voxels, not tiles, as a sparse file would hold them
        for (int y = 0; y < kN; ++y)
            for (int z = 0; z < kN; ++z) b.setVoxel({x, y, z}, 1.f);
    return b.build();
}

Camera camera(int size)
{
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {15.7, 15.3, 60};
    cam.lookAt = {15.7, 15.3, 0};
    cam.orthoWidth = 36;  // the box's 32 and two voxels either side
    cam.width = cam.height = size;
    cam.prepare();
    return cam;
}

// The 1-D density profile along one axis, in index (= world) space: the nearest filter's voxel i covers
// [i - 1/2, i + 1/2); the trilinear filter interpolates between voxel centres, ramping over [-1, 0] and
// [31, 32].
double profile(double x, bool trilinear)
{
    if (!trilinear) return x >= -0.5 && x < kN - 0.5 ? 1.0 : 0.0;
    return std::clamp(std::min(x + 1.0, double(kN) - x), 0.0, 1.0);
}
// Where the profile changes form.
std::vector<double> breaks(bool trilinear)
{
    if (!trilinear) return {-0.5, kN - 0.5};
    return {-1.0, 0.0, kN - 1.0, double(kN)};
}

// Integral of the density along p + s w for s in [0, inf): between consecutive breakpoints the density is
// a product of three linear functions of s (a cubic), which Simpson's rule integrates exactly.
double shadowDepth(const glm::dvec3& p, const glm::dvec3& w, bool trilinear)
{
    std::vector<double> s = {0.0};
    for (int a = 0; a < 3; ++a)
        for (double b : breaks(trilinear))
            if (w[a] != 0.0) {
                double t = (b - p[a]) / w[a];
                if (t > 0) s.push_back(t);
            }
    std::sort(s.begin(), s.end());
    auto rho = [&](double t) {
        glm::dvec3 q = p + t * w;
        return profile(q.x, trilinear) * profile(q.y, trilinear) * profile(q.z, trilinear);
    };
    double sum = 0;
    for (size_t i = 0; i + 1 < s.size(); ++i) {
        double a = s[i], b = s[i + 1];
        if (!trilinear) sum += rho(0.5 * (a + b)) * (b - a);
        else sum += (b - a) / 6.0 * (rho(a) + 4.0 * rho(0.5 * (a + b)) + rho(b));
    }
    return sum;
}

// Adaptive Simpson on [a, b].
double adaptive(const std::function<double(double)>& f, double a, double b, double fa, double fm, double fb, double whole,
                double tol, int depth)
{
    double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    double flm = f(lm), frm = f(rm);
    double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm), right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    if (depth <= 0 || std::abs(left + right - whole) <= 15.0 * tol) return left + right + (left + right - whole) / 15.0;
    return adaptive(f, a, m, fa, flm, fm, left, 0.5 * tol, depth - 1) + adaptive(f, m, b, fm, frm, fb, right, 0.5 * tol, depth - 1);
}

// The radiance of the orthographic ray down -z at (x, y): the nearest filter in closed form, the trilinear
// filter by adaptive Simpson of the exact integrand.
double reference(double x, double y, bool trilinear)
{
    const double sigmaT = kSigmaA + kSigmaS, phase = hgPhase(glm::dot(kSun, glm::dvec3(0, 0, 1)), 0.0);  // light turns to +z
    const glm::dvec3 toLight = -kSun;
    const double px = profile(x, trilinear) * profile(y, trilinear);
    if (px == 0.0) return 0.0;
    if (!trilinear) {
        // Along the ray, at height z in [-1/2, 31.5): the camera depth sigmaT (31.5 - z), the shadow depth
        // D(z) = min over axes of the distance to the +faces along toLight: the minimum of three linear
        // functions. Integrate exp(-sigmaT (31.5 - z) - sigmaT D(z)) piece by piece between the kinks.
        const double top = kN - 0.5;
        auto Dlin = [&](int a, double z) {
            glm::dvec3 p(x, y, z);
            return (top - p[a]) / toLight[a];
        };
        std::vector<double> zs = {-0.5, top};
        for (int a = 0; a < 3; ++a)
            for (int b = a + 1; b < 3; ++b) {
                // D_a(z) and D_b(z) are linear in z; where they cross the minimum may change.
                double d0a = Dlin(a, 0.0), d1a = Dlin(a, 1.0) - d0a, d0b = Dlin(b, 0.0), d1b = Dlin(b, 1.0) - d0b;
                if (d1a != d1b) {
                    double z = (d0b - d0a) / (d1a - d1b);
                    if (z > -0.5 && z < top) zs.push_back(z);
                }
            }
        std::sort(zs.begin(), zs.end());
        double L = 0;
        for (size_t i = 0; i + 1 < zs.size(); ++i) {
            double z0 = zs[i], z1 = zs[i + 1], zm = 0.5 * (z0 + z1);
            int a = 0;
            for (int k = 1; k < 3; ++k)
                if (Dlin(k, zm) < Dlin(a, zm)) a = k;
            // exponent e(z) = -sigmaT (top - z) - sigmaT D_a(z), linear in z: e0 + k z
            double e0 = -sigmaT * top - sigmaT * Dlin(a, 0.0), k = sigmaT - sigmaT * (Dlin(a, 1.0) - Dlin(a, 0.0));
            L += std::abs(k) < 1e-12 ? std::exp(e0) * (z1 - z0) : (std::exp(e0 + k * z1) - std::exp(e0 + k * z0)) / k;
        }
        return kSigmaS * phase * L;
    }
    // Trilinear: the camera depth U(z) = sigmaT px integral_z^32 fz, with fz the z profile.
    auto Fz = [&](double z) {  // integral of the z profile from z to 32, exact (piecewise quadratic)
        auto prim = [](double v) {  // integral of the profile from -1 to v
            if (v <= -1.0) return 0.0;
            if (v <= 0.0) return 0.5 * (v + 1.0) * (v + 1.0);
            if (v <= kN - 1.0) return 0.5 + v;
            if (v <= kN) return 0.5 + (kN - 1.0) + 0.5 - 0.5 * (kN - v) * (kN - v);
            return double(kN);
        };
        return prim(double(kN)) - prim(z);
    };
    auto f = [&](double z) {
        double rho = px * profile(z, trilinear);
        if (rho == 0.0) return 0.0;
        double U = sigmaT * px * Fz(z);
        return kSigmaS * rho * phase * std::exp(-U - sigmaT * shadowDepth({x, y, z}, toLight, trilinear));
    };
    double L = 0;
    std::vector<double> zs = {-1.0, 0.0, kN - 1.0, double(kN)};
    for (size_t i = 0; i + 1 < zs.size(); ++i) {
        double a = zs[i], b = zs[i + 1], fa = f(a), fm = f(0.5 * (a + b)), fb = f(b);
        L += adaptive(f, a, b, fa, fm, fb, (b - a) / 6.0 * (fa + 4.0 * fm + fb), 1e-13, 40);
    }
    return L;
}

} // namespace

TEST(DenseScattering, ObliqueSunInAConstantBoxMatchesTheClosedForm)
{
    Volume vol = box();
    MediumDesc m;
    m.sigmaA = glm::dvec3(kSigmaA);
    m.sigmaS = glm::dvec3(kSigmaS);
    LightDesc sun;
    sun.direction = kSun;
    for (Filter filter : {Filter::Nearest, Filter::Trilinear}) {
        const bool tri = filter == Filter::Trilinear;
        IntegratorDesc integ;
        integ.filter = filter;
        integ.threshold = 0.0;
        RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {sun}, integ));
        const int size = 24;
        Camera cam = camera(size);
        RenderStats stats;
        Image img = renderFrame(cam, plan, FilmDesc{}, {2, false}, stats);
        double worst = 0;
        for (int py = 0; py < size; ++py)
            for (int px = 0; px < size; ++px) {
                glm::dvec3 o, d;
                cam.ray(px + 0.5, py + 0.5, o, d);
                double want = reference(o.x, o.y, tri), got = img.pixel(px, py)[0];
                double err = std::abs(got - want) / std::max(want, 1e-3);
                worst = std::max(worst, err);
                // Every accepted piece is within about 2 w of its value, w <= 1e-3 the source's distance
                // from its line (inscatter.h; pieceIntegral's own accuracy is tested in inscatter_test),
                // so each pixel is within 2e-3. Measured: 3e-7 (nearest), 2.2e-5 (trilinear); the 2-point
                // Gauss-Legendre quadrature this replaced was 52% and 8% off.
                const double tol = 2e-3;
                EXPECT_NEAR(got, want, tol * std::max(want, 1e-3)) << (tri ? "trilinear" : "nearest") << " pixel " << px << "," << py;
            }
        std::printf("%s: worst relative error %.3g, %llu shadow rays\n", tri ? "trilinear" : "nearest", worst,
                    (unsigned long long)stats.shadowRays);
    }
}

// Random walks in the same regime: with one bounce and exact next-event shadows, a walk estimates single
// scattering without bias however dense the medium, so the mean of many independent renders must match the
// exact kernel (now exact here) within a few standard errors. 32 renders of 64 samples per pixel give each
// pixel's mean and its standard error; |mean - exact| / se follows a t distribution with 31 degrees of
// freedom, and 5 is exceeded with probability 2e-5 per pixel (3e-4 over the 16 pixels: the false-failure
// rate). g = 0.6 makes the phase function matter (a sign error in its cosine fails here).
// One-bounce random walks average to exact single scattering: the box, or the box with an uneven density
// (0.2 to 0.8 from one voxel layer to the next along z, so that delta tracking meets null collisions; along
// z only, so that a pixel's area, which the walks sample and the exact render does not, sees one value),
// with the tree's majorants or one global majorant (--majorant global, the ablation): all unbiased.
void oneBounceAgainstExact(bool uneven, bool global)
{
    Volume vol = box();
    if (uneven) {
        GridBuilder b(1.0);
        for (int x = 0; x < kN; ++x)
            for (int y = 0; y < kN; ++y)
                for (int z = 0; z < kN; ++z) b.setVoxel({x, y, z}, 0.2f + 0.06f * float((z * 7) % 11));
        vol = b.build();
    }
    MediumDesc m;
    m.sigmaA = glm::dvec3(kSigmaA);
    m.sigmaS = glm::dvec3(kSigmaS);
    m.g = 0.6;
    LightDesc sun;
    sun.direction = kSun;  // light turns by arccos(-0.6) towards the camera, where g = 0.6 weighs it a third of g = 0
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {15.7, 15.3, 60};
    cam.lookAt = {15.7, 15.3, 0};
    cam.orthoWidth = 30;
    cam.width = cam.height = 4;
    cam.prepare();
    RenderStats s0;
    Image exact = renderFrame(cam, makePlan(LoadedScene::single(&vol, m, {sun}, integ)), FilmDesc{}, {2, false}, s0);
    integ.bounces = 1;
    integ.spp = 64;
    integ.globalMajorant = global;
    const int runs = 32;
    std::vector<double> sum(16, 0.0), sum2(16, 0.0);
    for (int r = 0; r < runs; ++r) {
        integ.seed = uint64_t(r) + 1;
        RenderStats s;
        Image walk = renderFrame(cam, makePlan(LoadedScene::single(&vol, m, {sun}, integ)), FilmDesc{}, {2, false}, s);
        for (int i = 0; i < 16; ++i) {
            double v = walk.pixel(i % 4, i / 4)[0];
            sum[size_t(i)] += v;
            sum2[size_t(i)] += v * v;
        }
    }
    for (int i = 0; i < 16; ++i) {
        double mean = sum[size_t(i)] / runs, var = (sum2[size_t(i)] / runs - mean * mean) * runs / (runs - 1);
        double se = std::sqrt(std::max(var, 0.0) / runs), want = exact.pixel(i % 4, i / 4)[0];
        ASSERT_GT(want, 1e-4);
        EXPECT_LT(std::abs(mean - want), 5.0 * se + 1e-7) << (uneven ? "uneven " : "") << (global ? "global " : "") << "pixel " << i << ": mean " << mean << " exact " << want << " se " << se;
    }
}

TEST(DenseScattering, OneBounceRandomWalksAverageToExactSingleScattering)
{
    for (bool uneven : {false, true})
        for (bool global : {false, true}) oneBounceAgainstExact(uneven, global);
}

// The transmittance cache in the same regime (4.5 optical depths per voxel), against exact shadow rays: the
// cache cannot resolve a light that dies within a voxel, so its error here is measured, and held to it.
// Nearest: each point's depth is its voxel centre's moved along the light by the voxel's density, which
// leaves out how D changes across the light within the voxel (exact for a light along an axis; here up to
// half a voxel of D's lateral slope); trilinear: interpolated between voxel centres (the cells exactly
// along the light). Bounds: the RMS over the lit pixels measured in session 8 (nearest 0.0222, trilinear
// 0.0082, the sweep's build) with a quarter's margin, so that a regression shows.
TEST(DenseScattering, TransmittanceCacheErrorInADenseBox)
{
    Volume vol = box();
    MediumDesc m;
    m.sigmaA = glm::dvec3(kSigmaA);
    m.sigmaS = glm::dvec3(kSigmaS);
    LightDesc sun;
    sun.direction = kSun;
    for (Filter filter : {Filter::Nearest, Filter::Trilinear}) {
        IntegratorDesc integ;
        integ.filter = filter;
        integ.threshold = 0.0;
        Camera cam = camera(24);
        RenderStats a, b;
        Image exact = renderFrame(cam, LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, a);
        integ.shadowCache = true;
        Image cached = renderFrame(cam, LoadedScene::single(&vol, m, {sun}, integ), FilmDesc{}, {2, false}, b);
        double worst = 0, sum = 0;
        int n = 0;
        for (int i = 0; i < 24 * 24; ++i) {
            double e = exact.pixel(i % 24, i / 24)[0], c = cached.pixel(i % 24, i / 24)[0];
            if (e < 1e-3) continue;
            worst = std::max(worst, std::abs(c - e) / e);
            sum += (c - e) * (c - e);
            ++n;
        }
        std::printf("%s cache: worst relative error %.3g, rms %.3g\n", filter == Filter::Nearest ? "nearest" : "trilinear",
                    worst, std::sqrt(sum / n));
        ASSERT_GT(n, 100);
        EXPECT_LT(std::sqrt(sum / n), filter == Filter::Nearest ? 0.028 : 0.0103);
        EXPECT_GT(b.cacheLookups, 0u);
    }
}
