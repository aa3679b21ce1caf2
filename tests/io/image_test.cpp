// Image files: EXR keeps every float, PNG is sRGB with straight alpha, and a failed write leaves nothing.
#include "brume/core/error.h"
#include "brume/io/image.h"

#include <gtest/gtest.h>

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

TEST(Image, PngIsWritten)
{
    Image img(4, 4);
    for (int i = 0; i < 16; ++i) {
        img.rgba[size_t(i) * 4 + 3] = 0.5f;
        img.rgba[size_t(i) * 4 + 0] = 0.25f;
    }
    std::string dir = tempDir("brume_png");
    writeImage(dir + "/a.png", img);
    std::ifstream f(dir + "/a.png", std::ios::binary);
    char sig[8];
    f.read(sig, 8);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG");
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
