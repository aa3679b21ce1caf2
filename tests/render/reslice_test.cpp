// Slices against direct evaluation: a linear ramp at pixel centres, the voxels of a placed grid through the
// nearest filter, and an oblique plane's frame.
#include "brume/core/error.h"
#include "brume/render/integrator.h"
#include "brume/render/reslice.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace brume;

namespace {

// f(world) for a grid placed with voxel size 0.5 and its first voxel at (-3, 2, 1): trilinear
// interpolation reproduces a linear field, so every pixel inside the data must equal f at its centre.
const double kVoxel = 0.5;
const glm::dvec3 kOrigin(-3, 2, 1);
double ramp(const glm::dvec3& x) { return 0.5 + 0.03 * x.x + 0.02 * x.y + 0.05 * x.z; }

Volume placedRamp(int n)
{
    GridBuilder b(kVoxel);
    glm::dmat4 xf(1.0);
    xf[0][0] = xf[1][1] = xf[2][2] = kVoxel;
    xf[3] = glm::dvec4(kOrigin, 1.0);
    b.setTransform(xf);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) b.setVoxel({i, j, k}, float(ramp(kOrigin + kVoxel * glm::dvec3(i, j, k))));
    return b.build();
}

glm::dvec3 pixelCentre(const SliceView& s, int i, int j)
{
    return s.centre + ((i + 0.5) - 0.5 * s.width) * s.pixel * s.u + (0.5 * s.height - (j + 0.5)) * s.pixel * s.v;
}

bool insideData(const glm::dvec3& x, int n)
{
    const glm::dvec3 q = (x - kOrigin) / kVoxel;  // index
    return q.x >= 0 && q.y >= 0 && q.z >= 0 && q.x <= n - 1 && q.y <= n - 1 && q.z <= n - 1;
}

} // namespace

// An axis-aligned slice between voxel planes (z = 4.35, pixel 0.3): every pixel centre inside the data is
// the ramp's value there, to float voxels' rounding (1e-6), and the plane is at the given z.
TEST(Slice, LinearRampAtPixelCentres)
{
    const int n = 16;
    Volume vol = placedRamp(n);
    const SliceView s = axisView(vol, 2, 4.35, 0.3);
    const std::vector<float> v = resample(vol, Filter::Trilinear, s);
    int inside = 0;
    for (int j = 0; j < s.height; ++j)
        for (int i = 0; i < s.width; ++i) {
            const glm::dvec3 x = pixelCentre(s, i, j);
            EXPECT_NEAR(x.z, 4.35, 1e-12);
            if (!insideData(x, n)) continue;
            ++inside;
            EXPECT_NEAR(v[size_t(j) * size_t(s.width) + size_t(i)], ramp(x), 1e-6) << i << " " << j;
        }
    EXPECT_GT(inside, 400);
}

// Nearest, at a voxel plane, with the voxel size as pixel: each pixel is exactly one voxel, in the
// placement the grid's transform gives (voxel (i, j, k) at origin + 0.5 (i, j, k)): the image's pixel
// (i, j) is voxel (n - 1 - i, n - 1 - j, k) (rows from the top, +y up; an axial view is radiological, +x
// to the image's left, as 3D Slicer shows a world in RAS).
TEST(Slice, NearestSliceIsTheVoxelsItPassesThrough)
{
    const int n = 12, k = 5;
    Volume vol = placedRamp(n);
    const SliceView s = axisView(vol, 2, kOrigin.z + kVoxel * k, 0.0);
    ASSERT_EQ(s.width, n);
    ASSERT_EQ(s.height, n);
    EXPECT_DOUBLE_EQ(s.pixel, kVoxel);
    const std::vector<float> v = resample(vol, Filter::Nearest, s);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const glm::dvec3 x = pixelCentre(s, i, j);
            EXPECT_NEAR(x.x, kOrigin.x + kVoxel * (n - 1 - i), 1e-12);
            EXPECT_NEAR(x.y, kOrigin.y + kVoxel * (n - 1 - j), 1e-12);
            EXPECT_EQ(v[size_t(j) * size_t(n) + size_t(i)], vol.tree.valueAt({n - 1 - i, n - 1 - j, k})) << i << " " << j;
        }
}

// An oblique plane: its axes are orthonormal and orthogonal to the normal, up is --up made orthogonal, the
// plane passes through the point, and every pixel inside the data is the ramp at its centre (1e-6).
TEST(Slice, ObliquePlaneAgainstDirectEvaluation)
{
    const int n = 16;
    Volume vol = placedRamp(n);
    const glm::dvec3 p(0.7, 5.9, 4.4), normal = glm::normalize(glm::dvec3(0.3, -0.5, 0.8)), up(0, 0, 1);
    const SliceView s = planeView(vol, p, glm::dvec3(0.3, -0.5, 0.8) * 2.0, up, 0.25);
    EXPECT_NEAR(glm::dot(s.u, normal), 0.0, 1e-12);
    EXPECT_NEAR(glm::dot(s.v, normal), 0.0, 1e-12);
    EXPECT_NEAR(glm::dot(s.u, s.v), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(s.u), 1.0, 1e-12);
    EXPECT_NEAR(glm::dot(glm::cross(s.u, s.v), normal), 1.0, 1e-12);  // right-handed: u x v = n
    EXPECT_GT(glm::dot(s.v, up), 0.0);
    EXPECT_NEAR(glm::dot(s.centre - p, normal), 0.0, 1e-12);
    const std::vector<float> v = resample(vol, Filter::Trilinear, s);
    int inside = 0;
    for (int j = 0; j < s.height; ++j)
        for (int i = 0; i < s.width; ++i) {
            const glm::dvec3 x = pixelCentre(s, i, j);
            if (!insideData(x, n)) continue;
            ++inside;
            EXPECT_NEAR(v[size_t(j) * size_t(s.width) + size_t(i)], ramp(x), 1e-6) << i << " " << j;
        }
    EXPECT_GT(inside, 300);
    EXPECT_THROW(planeView(vol, p, glm::dvec3(0.0), up, 0.25), ValueError);
    EXPECT_THROW(planeView(vol, p, glm::dvec3(0, 0, 1), up, 0.25), ValueError);
}

// A fitted size: the box's projection fits in W x H with the larger pixel of the two axes.
TEST(Slice, FittedImageSize)
{
    Volume vol = placedRamp(10);
    const SliceView s = axisView(vol, 0, 0.0, 0.0, 200, 100);
    EXPECT_EQ(s.width, 200);
    EXPECT_EQ(s.height, 100);
    EXPECT_NEAR(s.pixel, 5.0 / 100, 1e-12);  // the box is 10 voxels of 0.5 on each side
}
