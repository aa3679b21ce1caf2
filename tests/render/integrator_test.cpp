// The exact integrator against closed forms: a constant box (transmittance exp(-sigma L)), linear and
// trilinear densities (cubic along a ray), emission, and the march converging to the same answer.
#include "brume/render/integrator.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace brume;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// A transform that is not aligned to anything: voxel size 0.1, translated by a fraction of a voxel.
glm::dmat4 oddTransform()
{
    glm::dmat4 m(0.1);
    m[3] = glm::dvec4(0.0373, -0.0119, 0.0561, 1.0);
    return m;
}

// Trilinear reconstruction of the box indicator along one axis: 1 on [i0, i1], 0 outside [i0-1, i1+1].
double trapezoid(double x, double i0, double i1)
{
    return std::clamp(std::min(x - (i0 - 1.0), (i1 + 1.0) - x), 0.0, 1.0);
}

// Closed form of the density integral of a box of voxels [i0, i1]^3 (value 1) along an index-space ray:
// the nearest density is the indicator of [i0-0.5, i1+0.5]^3 (the chord length), the trilinear one the
// product of three trapezoids, a cubic between breakpoints, integrated exactly piece by piece.
double boxIntegral(bool trilinear, glm::dvec3 o, glm::dvec3 d, double i0, double i1)
{
    std::vector<double> ts;
    double lo = trilinear ? i0 - 1.0 : i0 - 0.5, hi = trilinear ? i1 + 1.0 : i1 + 0.5;
    double ta = 0, tb = kInf;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0) {
            if (o[a] < lo || o[a] > hi) return 0;
            continue;
        }
        double t0 = (lo - o[a]) / d[a], t1 = (hi - o[a]) / d[a];
        if (t0 > t1) std::swap(t0, t1);
        ta = std::max(ta, t0);
        tb = std::min(tb, t1);
    }
    if (!(ta < tb)) return 0;
    if (!trilinear) return tb - ta;
    ts = {ta, tb};
    for (int a = 0; a < 3; ++a)
        for (double p : {i0 - 1.0, i0, i1, i1 + 1.0})
            if (d[a] != 0) {
                double t = (p - o[a]) / d[a];
                if (t > ta && t < tb) ts.push_back(t);
            }
    std::sort(ts.begin(), ts.end());
    auto f = [&](double t) {
        glm::dvec3 p = o + t * d;
        return trapezoid(p.x, i0, i1) * trapezoid(p.y, i0, i1) * trapezoid(p.z, i0, i1);
    };
    double sum = 0;
    for (size_t k = 0; k + 1 < ts.size(); ++k)
        sum += (ts[k + 1] - ts[k]) * (f(ts[k]) + 4 * f(0.5 * (ts[k] + ts[k + 1])) + f(ts[k + 1])) / 6;
    return sum;
}

} // namespace

TEST(Integrator, ConstantBoxAlphaIsOneMinusExpSigmaL)
{
    GridBuilder b;
    b.setTransform(oddTransform());
    const int i0 = 0, i1 = 19;
    b.fillBox({i0, i0, i0}, {i1, i1, i1}, 1.0f);
    Volume vol = b.build();
    const double sigma = 1.3;  // at most ~3.5 optical depth: transmittance stays far above the 1e-6 cut-off

    for (Filter filter : {Filter::Nearest, Filter::Trilinear}) {
        Camera cam;
        cam.type = CameraType::Orthographic;
        glm::dvec3 centre = glm::dvec3(oddTransform() * glm::dvec4(9.5, 9.5, 9.5, 1.0));
        glm::dvec3 dir = glm::normalize(glm::dvec3(0.31, -0.22, -1.0));  // oblique: chords cut voxels partway
        cam.eye = centre - 5.0 * dir;
        cam.lookAt = centre;
        cam.orthoWidth = 3.0;
        cam.width = 48;
        cam.height = 40;
        cam.prepare();
        MediumDesc m;
        m.sigmaA = glm::dvec3(sigma);
        IntegratorDesc integ;
        integ.filter = filter;
        FilmDesc film;
        RenderStats stats;
        Image img = renderFrame(cam, LoadedScene::single(&vol, m, {}, integ), film, {1, false}, stats);
        int hit = 0;
        for (int y = 0; y < cam.height; ++y)
            for (int x = 0; x < cam.width; ++x) {
                glm::dvec3 o, d;
                cam.ray(x + 0.5, y + 0.5, o, d);
                glm::dvec3 oi = glm::dvec3(vol.indexFromWorld * glm::dvec4(o, 1.0));
                glm::dvec3 di = glm::dvec3(vol.indexFromWorld * glm::dvec4(d, 0.0));
                double L = boxIntegral(filter == Filter::Trilinear, oi, di, i0, i1);
                double alpha = 1.0 - std::exp(-sigma * L);
                // 1e-6 relative: the exact integrator is exact in double; the float pixel adds 6e-8.
                EXPECT_NEAR(img.pixel(x, y)[3], alpha, 1e-6 * alpha + 1e-7) << x << "," << y;
                hit += alpha > 0.5;
            }
        EXPECT_GT(hit, 200) << "the box must cover a good part of the frame";
    }
}

TEST(Integrator, LinearAndTrilinearDensitiesGiveTheClosedFormOpticalDepth)
{
    // rho = (a + b x)(c + d y)(e + f z) is trilinear, so trilinear interpolation reproduces it exactly, and
    // along a ray it is a product of three linear functions of t: a cubic integrated here symbolically.
    struct Case { double a, b, c, d, e, f; };
    for (Case k : {Case{1.0, 0.05, 1.0, 0.0, 1.0, 0.0}, Case{0.5, 0.02, 2.0, -0.03, 0.3, 0.04}}) {
        GridBuilder gb;
        glm::dmat4 w(0.5);
        w[3] = glm::dvec4(3.0, -2.0, 1.0, 1.0);
        w[3][3] = 1.0;
        gb.setTransform(w);
        for (int x = 0; x <= 40; ++x)
            for (int y = 0; y <= 40; ++y)
                for (int z = 0; z <= 40; ++z)
                    gb.setVoxel({x, y, z}, float((k.a + k.b * x) * (k.c + k.d * y) * (k.e + k.f * z)));
        Volume vol = gb.build();
        glm::dvec3 oi(3.3, 5.7, 2.1), target(36.2, 31.9, 37.4);  // both well inside [0, 40]^3
        glm::dvec3 o = glm::dvec3(w * glm::dvec4(oi, 1.0));
        glm::dvec3 dw = glm::dvec3(w * glm::dvec4(target - oi, 0.0));
        double len = glm::length(dw);
        glm::dvec3 d = dw / len;
        // In index space p(t) = oi + t * di with di = (target - oi) / len.
        glm::dvec3 di = (target - oi) / len;
        // Each factor is p0 + p1 t.
        double p[3][2] = {{k.a + k.b * oi.x, k.b * di.x}, {k.c + k.d * oi.y, k.d * di.y}, {k.e + k.f * oi.z, k.f * di.z}};
        double c0 = p[0][0] * p[1][0] * p[2][0];
        double c1 = p[0][1] * p[1][0] * p[2][0] + p[0][0] * p[1][1] * p[2][0] + p[0][0] * p[1][0] * p[2][1];
        double c2 = p[0][1] * p[1][1] * p[2][0] + p[0][1] * p[1][0] * p[2][1] + p[0][0] * p[1][1] * p[2][1];
        double c3 = p[0][1] * p[1][1] * p[2][1];
        double exact = c0 * len + c1 * len * len / 2 + c2 * std::pow(len, 3) / 3 + c3 * std::pow(len, 4) / 4;
        double got = densityIntegral(vol, Filter::Trilinear, o, d, 0.0, len);
        // 1e-6 relative: voxel values are stored as float (6e-8 relative each).
        EXPECT_NEAR(got, exact, 1e-6 * std::abs(exact));
    }
}

TEST(Integrator, EmissionProportionalToDensityHasItsClosedForm)
{
    // A constant slab of optical depth tau emits e / sigma (1 - exp(-tau)).
    GridBuilder b;
    b.fillBox({-4, -4, 0}, {3, 3, 9}, 2.0f);
    Volume vol = b.build();
    MediumCoeffs m;
    m.sigmaT = {0.5, 1.0, 0.0};
    m.emission = {1.0, 2.0, 3.0};
    WalkCounters c;
    RayResult r = integrateExact(vol, Filter::Nearest, m, {0.1, 0.2, -10}, {0, 0, 1}, 0, kInf, 0.0, c);
    const double L = 10.0, rho = 2.0;
    for (int k = 0; k < 3; ++k) {
        double tau = m.sigmaT[k] * rho * L;
        double expected = m.sigmaT[k] > 0 ? m.emission[k] / m.sigmaT[k] * (1 - std::exp(-tau)) : m.emission[k] * rho * L;
        EXPECT_NEAR(r.L[k], expected, 1e-12 * expected) << k;
        EXPECT_NEAR(r.T[k], std::exp(-tau), 1e-15) << k;
    }
}

TEST(Integrator, MarchConvergesToExact)
{
    GridBuilder b;
    for (int x = 0; x < 30; ++x)
        for (int y = 0; y < 30; ++y)
            for (int z = 0; z < 30; ++z) b.setVoxel({x, y, z}, float(0.5 + 0.4 * std::sin(0.3 * x + 0.2 * y) * std::cos(0.25 * z)));
    Volume vol = b.build();
    MediumCoeffs m;
    m.sigmaT = glm::dvec3(0.05);
    m.emission = glm::dvec3(0.1);
    glm::dvec3 o(-5, 3.3, 4.1), d = glm::normalize(glm::dvec3(1, 0.4, 0.5));
    WalkCounters c;
    RayResult exact = integrateExact(vol, Filter::Trilinear, m, o, d, 0, kInf, 0, c);
    double prevErr = 1e9;
    for (double step : {2.0, 0.5, 0.125}) {
        double err = 0;
        for (int j = 0; j < 16; ++j) {  // the jitter's average removes the start offset bias
            RayResult mr = integrateMarch(vol, Filter::Trilinear, m, o, d, 0, kInf, 0, step, (j + 0.5) / 16, c);
            err += std::abs(1 - mr.T.x - (1 - exact.T.x)) / 16;
        }
        EXPECT_LT(err, prevErr) << step;
        prevErr = err;
    }
    // At step 1/8 the 16 jitters make a midpoint rule of step 1/128 voxel over about 40 voxels of a density
    // whose second derivative along the ray is at most 0.4 * (0.3^2 + 0.2^2 + 0.25^2) * 2 < 0.2 per voxel^2
    // (plus cell-face kinks of the same order): optical depth error <= 40 * (1/128)^2 / 24 * 0.2 * sigma
    // (0.05), about 1e-6 in 1 - T; measured 1.4e-6 with the kinks. 5e-6 holds both.
    EXPECT_LT(prevErr, 5e-6);
}

TEST(Integrator, VeryDenseMediumIsOpaqueWithoutNaN)
{
    GridBuilder b;
    b.fillBox({0, 0, 0}, {9, 9, 9}, 1.0f);
    Volume vol = b.build();
    for (double sigma : {1e3, 1e30}) {
        MediumCoeffs m;
        m.sigmaT = glm::dvec3(sigma);
        m.emission = glm::dvec3(sigma);
        WalkCounters c;
        RayResult r = integrateExact(vol, Filter::Trilinear, m, {4.5, 4.5, -10}, {0, 0, 1}, 0, kInf, 1e-6, c);
        EXPECT_EQ(float(1.0 - r.T.x), 1.0f);  // alpha exactly 1
        EXPECT_TRUE(std::isfinite(r.L.x));
        EXPECT_NEAR(r.L.x, 1.0, 1e-12);  // e / sigma: the emission of an opaque surface layer
    }
}
