// Hard numeric cases against exact answers: tiny densities with large scales, volumes far from the origin,
// tiny and huge voxels, a single voxel, the camera inside the volume, sheared anisotropic transforms,
// voxels 2^29 apart, rays that start on voxel, leaf and node faces.
#include "brume/render/integrator.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace brume;

namespace {

// A noisy blob; voxel size `vs`, translated by `offset` world units, values times `scale`.
Volume blob(double vs, glm::dvec3 offset, float scale)
{
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.2f, 1.f);
    GridBuilder b;
    glm::dmat4 m(vs);
    m[3] = glm::dvec4(offset, 1.0);
    b.setTransform(m);
    for (int x = -12; x < 12; ++x)
        for (int y = -12; y < 12; ++y)
            for (int z = -12; z < 12; ++z)
                if (x * x + y * y + z * z < 140) b.setVoxel({x, y, z}, u(rng) * scale);
    return b.build();
}

Image render(const Volume& vol, double sigma, glm::dvec3 eyeOffset, double vs)
{
    Camera cam;
    cam.eye = eyeOffset + glm::dvec3(0.3, 0.2, 40.0) * vs;
    cam.lookAt = eyeOffset;
    cam.fovDeg = 45;
    cam.width = 32;
    cam.height = 24;
    cam.prepare();
    MediumDesc m;
    m.sigmaA = glm::dvec3(sigma);
    m.emission = glm::dvec3(sigma * 0.5);
    IntegratorDesc integ;
    RenderStats stats;
    return renderFrame(cam, LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {2, false}, stats);
}

double maxRelDiff(const Image& a, const Image& b)
{
    double worst = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i)
        worst = std::max(worst, std::abs(double(a.rgba[i]) - double(b.rgba[i])) / (1e-3 + std::abs(double(b.rgba[i]))));
    return worst;
}

} // namespace

TEST(Numeric, TinyDensityWithLargeScaleEqualsUnitDensity)
{
    Volume unit = blob(1.0, glm::dvec3(0.0), 1.0f), tiny = blob(1.0, glm::dvec3(0.0), 1e-8f);
    Image a = render(unit, 0.2, glm::dvec3(0.0), 1.0), b = render(tiny, 0.2e8, glm::dvec3(0.0), 1.0);
    // float voxels: 1e-8 * v rounds to 6e-8 relative, so the images agree to about 1e-6.
    EXPECT_LT(maxRelDiff(b, a), 1e-5);
}

TEST(Numeric, FarFromTheOriginLooksTheSame)
{
    Volume here = blob(1.0, glm::dvec3(0.0), 1.0f);
    Image a = render(here, 0.2, glm::dvec3(0.0), 1.0);
    for (double far : {1e6, 1e7}) {
        glm::dvec3 off(far, -far, 0.5 * far);
        Volume there = blob(1.0, off, 1.0f);
        Image b = render(there, 0.2, off, 1.0);
        // Doubles carry positions 1e7 away to 2e-9 of a voxel; camera rays differ in their last bits.
        EXPECT_LT(maxRelDiff(b, a), 1e-5) << far;
    }
}

TEST(Numeric, TinyAndHugeVoxelsScaleExactly)
{
    Volume unit = blob(1.0, glm::dvec3(0.0), 1.0f);
    Image a = render(unit, 0.2, glm::dvec3(0.0), 1.0);
    // OpenVDB 10 refuses scale maps whose determinant is below 3e-15, so voxels under 1.44e-5 cannot be made.
    for (double vs : {2e-5, 1e-4, 1e6}) {
        Volume v = blob(vs, glm::dvec3(0.0), 1.0f);
        Image b = render(v, 0.2 / vs, glm::dvec3(0.0), vs);  // the same optical depth per voxel
        EXPECT_LT(maxRelDiff(b, a), 1e-5) << vs;
    }
}

TEST(Numeric, SingleVoxelAndCameraInside)
{
    GridBuilder b;
    b.setVoxel({5, -3, 7}, 2.0f);
    Volume one = b.build();
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.7);
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {5.1, -2.9, 20};
    cam.lookAt = {5.1, -2.9, 0};
    cam.orthoWidth = 0.1;
    cam.width = cam.height = 1;
    cam.prepare();
    RenderStats stats;
    Image img = renderFrame(cam, LoadedScene::single(&one, m, {}, integ), FilmDesc{}, {1, false}, stats);
    EXPECT_NEAR(img.pixel(0, 0)[3], 1.0 - std::exp(-0.7 * 2.0), 1e-7);

    // Inside a constant box, looking along +x from x = 3.25: the ray crosses 20 - 3.25 - 0.5 + 1 = 16.25... of
    // box [-0.5, 19.5], i.e. 16.25 voxels.
    GridBuilder bb;
    bb.fillBox({0, 0, 0}, {19, 19, 19}, 1.0f);
    Volume box = bb.build();
    Camera in;
    in.type = CameraType::Orthographic;
    in.eye = {3.25, 9.6, 9.3};
    in.lookAt = {10, 9.6, 9.3};
    in.up = {0, 0, 1};
    in.orthoWidth = 0.01;
    in.width = in.height = 1;
    in.prepare();
    Image inside = renderFrame(in, LoadedScene::single(&box, m, {}, integ), FilmDesc{}, {1, false}, stats);
    EXPECT_NEAR(inside.pixel(0, 0)[3], 1.0 - std::exp(-0.7 * (19.5 - 3.25)), 1e-7);
}

namespace {

// The world length of the ray o + t d (t >= 0) inside the parallelepiped that index box [lo, hi] maps to.
double lengthInside(const Volume& v, glm::dvec3 o, glm::dvec3 d, glm::dvec3 lo, glm::dvec3 hi)
{
    glm::dvec3 io = glm::dvec3(v.indexFromWorld * glm::dvec4(o, 1.0)), id = glm::dvec3(v.indexFromWorld * glm::dvec4(d, 0.0));
    double t0 = 0, t1 = 1e300;
    for (int k = 0; k < 3; ++k) {
        double a = (lo[k] - io[k]) / id[k], b = (hi[k] - io[k]) / id[k];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
    }
    return std::max(0.0, t1 - t0) * glm::length(d);
}

} // namespace

TEST(Numeric, AnisotropicShearedTransformGivesTheExactOpticalDepth)
{
    // Rotation about a tilted axis, voxels 0.1 x 0.3 x 0.05, and a shear: nothing is aligned or uniform.
    glm::dmat4 m(1.0);
    double c = std::cos(0.7), s = std::sin(0.7);
    glm::dmat3 rot(c, s * 0.6, s * 0.8, -s, c * 0.6, c * 0.8, 0, -0.8, 0.6);
    glm::dmat3 scale(0.0);
    scale[0][0] = 0.1;
    scale[1][1] = 0.3;
    scale[2][2] = 0.05;
    scale[1][0] = 0.04;  // shear
    glm::dmat3 a = rot * scale;
    for (int k = 0; k < 3; ++k) m[k] = glm::dvec4(a[k], 0.0);
    m[3] = glm::dvec4(1.5, -2.0, 0.25, 1.0);
    GridBuilder b;
    b.setTransform(m);
    b.fillBox({0, 0, 0}, {19, 29, 39}, 1.0f);
    Volume vol = b.build();
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    glm::dvec3 centre = glm::dvec3(m * glm::dvec4(9.5, 14.5, 19.5, 1.0));
    for (int i = 0; i < 200; ++i) {
        glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        glm::dvec3 o = centre - 10.0 * d + 0.3 * glm::dvec3(u(rng), u(rng), u(rng));
        MediumCoeffs mc;
        mc.sigmaT = glm::dvec3(0.37);
        WalkCounters wc;
        RayResult r = integrateExact(vol, Filter::Nearest, mc, o, d, 0, std::numeric_limits<double>::infinity(), 0.0, wc);
        double L = lengthInside(vol, o, d, glm::dvec3(-0.5), glm::dvec3(19.5, 29.5, 39.5));
        // Doubles throughout; the only rounding is in the transform's inverse, about 1e-15 relative.
        EXPECT_NEAR(-std::log(r.T.x), 0.37 * L, 1e-9) << i;
    }
}

TEST(Numeric, VoxelsTwoToThe29ApartAndRaysStartingOnFaces)
{
    GridBuilder b;
    b.setVoxel({0, 0, 0}, 1.0f);
    b.setVoxel({1 << 29, 0, 0}, 2.0f);
    Volume vol = b.build();
    MediumCoeffs mc;
    mc.sigmaT = glm::dvec3(0.5);
    WalkCounters wc;
    RayResult r = integrateExact(vol, Filter::Nearest, mc, {-3.0, 0.1, -0.2}, {1, 0, 0}, 0, std::numeric_limits<double>::infinity(), 0.0, wc);
    EXPECT_NEAR(-std::log(r.T.x), 0.5 * 3.0, 1e-12);
    // The walk skips the 2^29 voxels between them node by node instead of cell by cell.
    EXPECT_LT(wc.cells + wc.nodes, 1000u);

    // Starting inside a leaf, on a voxel face, on a leaf face, on a lower and an upper node face, in both
    // directions and with +0 and -0 components: a constant box [0, 255]^3 spans [-0.5, 255.5].
    GridBuilder bb;
    bb.fillBox({0, 0, 0}, {255, 255, 255}, 1.0f);
    Volume box = bb.build();
    for (double x : {3.3, 7.5, 8.0, 127.5, 128.0, -0.5}) {
        for (double zero : {0.0, -0.0}) {
            for (double dir : {1.0, -1.0}) {
                WalkCounters c;
                RayResult q = integrateExact(box, Filter::Nearest, mc, {x, 17.5, 64.0}, {dir, zero, zero}, 0, std::numeric_limits<double>::infinity(), 0.0, c);
                double L = dir > 0 ? 255.5 - x : x + 0.5;
                EXPECT_NEAR(-std::log(q.T.x), 0.5 * L, 1e-9) << x << " " << dir;
            }
        }
    }
}
