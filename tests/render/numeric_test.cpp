// Hard numeric cases against exact answers: tiny densities with large scales, volumes far from the origin,
// tiny and huge voxels, a single voxel, the camera inside the volume.
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <cmath>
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
    return renderFrame(cam, &vol, m, integ, FilmDesc{}, {2, false}, stats);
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
    Image img = renderFrame(cam, &one, m, integ, FilmDesc{}, {1, false}, stats);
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
    Image inside = renderFrame(in, &box, m, integ, FilmDesc{}, {1, false}, stats);
    EXPECT_NEAR(inside.pixel(0, 0)[3], 1.0 - std::exp(-0.7 * (19.5 - 3.25)), 1e-7);
}
