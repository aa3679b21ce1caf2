// Image files: EXR keeps every float, PNG is sRGB with straight alpha, and a failed write leaves nothing.
#include "brume/core/error.h"
#include "brume/io/image.h"

#include <gtest/gtest.h>
#include <png.h>

#include <dirent.h>
#include <fstream>
#include <sys/stat.h>

using namespace brume;

namespace {
std::string tempDir(const std::string& name)
{
    std::string d = ::testing::TempDir() + name;
    mkdir(d.c_str(), 0755);
    return d;
}
int countFiles(const std::string& dir)
{
    int n = 0;
    DIR* d = opendir(dir.c_str());
    while (dirent* e = readdir(d))
        if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") ++n;
    closedir(d);
    return n;
}
} // namespace

TEST(Image, ExrRoundTripIsExact)
{
    Image img(7, 5);
    for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = float(i) * 0.37f - 3.1f;
    std::string dir = tempDir("brume_exr");
    writeImage(dir + "/a.exr", img);
    Image back = readExr(dir + "/a.exr");
    ASSERT_EQ(back.width, 7);
    EXPECT_EQ(back.rgba, img.rgba);
    EXPECT_EQ(countFiles(dir), 1) << "no temporary file left behind";
}

TEST(Image, SrgbCurve)
{
    EXPECT_EQ(linearToSrgb8(0.f), 0);
    EXPECT_EQ(linearToSrgb8(1.f), 255);
    EXPECT_EQ(linearToSrgb8(0.5f), 188);  // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 187.5 -> 188
    EXPECT_EQ(linearToSrgb8(0.0031308f), 10);
    EXPECT_EQ(linearToSrgb8(-1.f), 0);
    EXPECT_EQ(linearToSrgb8(std::numeric_limits<float>::quiet_NaN()), 0);
}

// Read back with libpng: 8-bit RGBA, sRGB-tagged, colour encoded with the sRGB curve after the
// premultiplied colour is divided by alpha (straight alpha), alpha itself linear.
TEST(Image, PngIsSrgbWithStraightAlpha)
{
    Image img(4, 4);
    for (int i = 0; i < 16; ++i) {
        img.rgba[size_t(i) * 4 + 3] = 0.5f;
        img.rgba[size_t(i) * 4 + 0] = 0.25f;   // premultiplied: straight red 0.5
        img.rgba[size_t(i) * 4 + 1] = 0.001f;  // straight 0.002, on the curve's linear part
    }
    img.rgba[3] = 0.f;  // pixel (0, 0) fully transparent
    std::string dir = tempDir("brume_png");
    writeImage(dir + "/a.png", img);
    FILE* f = std::fopen((dir + "/a.png").c_str(), "rb");
    ASSERT_TRUE(f);
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    ASSERT_FALSE(setjmp(png_jmpbuf(png)));
    png_init_io(png, f);
    png_read_info(png, info);
    EXPECT_EQ(png_get_color_type(png, info), PNG_COLOR_TYPE_RGBA);
    EXPECT_EQ(png_get_bit_depth(png, info), 8);
    int intent = -1;
    EXPECT_TRUE(png_get_sRGB(png, info, &intent));
    std::vector<unsigned char> row(png_get_rowbytes(png, info));
    png_read_row(png, row.data(), nullptr);
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    // Pixel (1, 0): straight red 0.5 -> sRGB 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 188; green 0.002 ->
    // 12.92 * 0.002 = 0.0258 -> 7; blue 0; alpha 0.5 -> 128.
    EXPECT_EQ(row[4], 188);
    EXPECT_EQ(row[5], 7);
    EXPECT_EQ(row[6], 0);
    EXPECT_EQ(row[7], 128);
    EXPECT_EQ(row[3], 0);  // transparent
    EXPECT_EQ(row[0], 0);  // and its colour 0, not a division by zero
}

TEST(Image, UnwritableOutputsFailCleanly)
{
    Image img(2, 2);
    EXPECT_THROW(writeImage("/nonexistent-folder/a.exr", img), IoError);
    EXPECT_THROW(writeImage(tempDir("brume_x") + "/a.tiff", img), IoError);
    std::string dir = tempDir("brume_isdir");
    mkdir((dir + "/b.exr").c_str(), 0755);
    EXPECT_THROW(writeImage(dir + "/b.exr", img), IoError);
    EXPECT_EQ(countFiles(dir), 1);
}
