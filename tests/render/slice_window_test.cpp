// brume slice's PNG through a window: each pixel's grey level is docs/cli.md's mapping of the value there,
// clamp((v - (L - W/2)) / W, 0, 1), the pixel placed as docs/cli.md places it (axial: right -x, up +y).
#include "../io/png_read.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <vector>

namespace {

// A raw float32 array, 16 x 8 x 3 voxels of side 1, voxel (i, j, k) at (i, j, k): the ramp v = 100 + 10 x
// + y, the same in every z, so every pixel centre (a voxel centre, docs/cli.md: default pixel size) has a
// value known in closed form.
const int kNx = 16, kNy = 8, kNz = 3;
double ramp(double x, double y) { return 100.0 + 10.0 * x + y; }

std::string writeRamp(const std::string& dir)
{
    std::vector<float> v;
    for (int k = 0; k < kNz; ++k)
        for (int j = 0; j < kNy; ++j)
            for (int i = 0; i < kNx; ++i) v.push_back(float(ramp(i, j)));
    const std::string path = dir + "/ramp.raw";
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
    return path;
}

// The axial slice at z = 1 as docs/cli.md places it: the image covers the box of the voxels' extents,
// [-0.5, 15.5] x [-0.5, 7.5], at the smallest voxel side (1): 16 x 8 pixels about the centre (7.5, 3.5);
// pixel (i, j) samples centre + ((i + 0.5) - W/2) u + (H/2 - (j + 0.5)) v, with u = -x (radiological) and
// v = +y.
double valueAtPixel(int i, int j)
{
    const double x = 7.5 - ((i + 0.5) - 0.5 * kNx), y = 3.5 + (0.5 * kNy - (j + 0.5));
    return ramp(x, y);
}

// The grey level docs/cli.md documents, as an 8-bit code: the window's fraction is the display value.
int expectedGrey(double v, double window, double level)
{
    return int(std::lround(255.0 * std::clamp((v - (level - 0.5 * window)) / window, 0.0, 1.0)));
}

testing::AssertionResult slice(const std::string& raw, const std::string& png, const std::string& shaping)
{
    const std::string cmd = std::string("'") + BRUME_EXE + "' slice '" + raw + "' --dims 16,8,3 --type f32 --axis z --at 1 " +
                            shaping + " -o '" + png + "' --quiet";
    if (std::system(cmd.c_str()) != 0) return testing::AssertionFailure() << "failed: " << cmd;
    return testing::AssertionSuccess();
}

// Every pixel's R, G and B is the mapping's grey within 1 of 255: the PNG stores the display value through
// the sRGB curve (brume decodes it to linear in float, the writer encodes it back), and that float round
// trip may move a value at a rounding boundary to either neighbour; this ramp has such values (255 u =
// 4.25 (v - 120) for the window below). Alpha is 255 (opaque). Counts the pixels clamped low, high and in
// between, so a test that saw only one regime says so. The first few wrong pixels are named.
void expectWindowed(const brume::testpng::Png& png, double window, double level, int& low, int& mid, int& high)
{
    low = mid = high = 0;
    int wrong = 0;
    for (int j = 0; j < png.height; ++j)
        for (int i = 0; i < png.width; ++i) {
            const double v = valueAtPixel(i, j);
            const int want = expectedGrey(v, window, level);
            const unsigned char* p = png.pixel(i, j);
            const bool ok = std::abs(int(p[0]) - want) <= 1 && p[1] == p[0] && p[2] == p[0] && p[3] == 255;
            if (!ok && wrong++ < 5)
                ADD_FAILURE() << "pixel " << i << "," << j << " (value " << v << "): RGBA " << int(p[0]) << " " << int(p[1]) << " " << int(p[2])
                              << " " << int(p[3]) << ", expected grey " << want << " (within 1), alpha 255";
            const double u = (v - (level - 0.5 * window)) / window;
            (u <= 0 ? low : u >= 1 ? high : mid)++;
        }
    EXPECT_EQ(wrong, 0) << "pixels off the documented mapping, of " << png.width * png.height;
}

} // namespace

// --window 60 --level 150: values 120 to 180 from black to white; the ramp runs 100 to 257, so columns
// at both clamps and 6 columns in between.
TEST(SliceWindow, GreyLevelIsTheDocumentedMappingAtKnownPixels)
{
    const std::string dir = ::testing::TempDir() + "brume_slice_window";
    mkdir(dir.c_str(), 0755);
    const std::string raw = writeRamp(dir);
    ASSERT_TRUE(slice(raw, dir + "/w.png", "--window 60 --level 150"));
    const brume::testpng::Png png = brume::testpng::readPng(dir + "/w.png");
    ASSERT_TRUE(png.ok);
    ASSERT_EQ(png.width, kNx);
    ASSERT_EQ(png.height, kNy);
    ASSERT_EQ(png.channels, 4);
    ASSERT_EQ(png.bitDepth, 8);
    int low, mid, high;
    expectWindowed(png, 60.0, 150.0, low, mid, high);
    EXPECT_GT(low, 0);
    EXPECT_GT(mid, 40);
    EXPECT_GT(high, 0);
    // Spot checks by hand: pixel (15, 7) is voxel (0, 0), v = 100: black; pixel (11, 0) is voxel (4, 7),
    // v = 147: (147 - 120) / 60 = 0.45 -> 115; pixel (0, 0) is voxel (15, 7), v = 257: white.
    EXPECT_EQ(png.pixel(15, 7)[0], 0);
    EXPECT_NEAR(int(png.pixel(11, 0)[0]), 115, 1);
    EXPECT_EQ(png.pixel(0, 0)[0], 255);
}

// Without --window and --level: docs/cli.md's defaults, the data's range from 0 (W = 257, the largest
// value) and its middle (L = 128.5), so the grey is v / 257 everywhere, no pixel clamped.
TEST(SliceWindow, DefaultWindowIsTheDataRangeFromZero)
{
    const std::string dir = ::testing::TempDir() + "brume_slice_window_default";
    mkdir(dir.c_str(), 0755);
    const std::string raw = writeRamp(dir);
    ASSERT_TRUE(slice(raw, dir + "/d.png", ""));
    const brume::testpng::Png png = brume::testpng::readPng(dir + "/d.png");
    ASSERT_TRUE(png.ok);
    ASSERT_EQ(png.width, kNx);
    ASSERT_EQ(png.height, kNy);
    int low, mid, high;
    expectWindowed(png, 257.0, 128.5, low, mid, high);
    EXPECT_EQ(low, 0);
    EXPECT_EQ(mid + high, kNx * kNy);
}
