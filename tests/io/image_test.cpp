// Image files: EXR keeps every float and reads a file without alpha as opaque (merge and compare too), PNG
// is sRGB (IEC 61966-2-1, both branches) with straight alpha, and a failed write leaves nothing.
#include "brume/core/error.h"
#include "brume/io/image.h"

#include "png_read.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfRgbaFile.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <dirent.h>
#include <fstream>
#include <iterator>
#include <limits>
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

namespace {

// IEC 61966-2-1's encoding, written out here from the standard: 12.92 L up to L = 0.0031308, then
// 1.055 L^(1/2.4) - 0.055.
double srgbLinearSegment(double L) { return 12.92 * L; }
double srgbCurve(double L) { return 1.055 * std::pow(L, 1.0 / 2.4) - 0.055; }
double srgbStandard(double L) { return L <= 0.0031308 ? srgbLinearSegment(L) : srgbCurve(L); }
int to8(double s) { return int(std::lround(255.0 * std::clamp(s, 0.0, 1.0))); }

// Linear inputs on both sides of the threshold (0.0031308) and of the decoding's threshold mistaken for it
// (0.04045), and up the curve; each one where the two branches give different 8-bit values, so a wrong
// branch or threshold changes the result.
const double kSrgbInputs[] = {0.0005, 0.001, 0.002, 0.01, 0.02, 0.04, 0.1, 0.2, 0.5, 0.9};

} // namespace

// The inputs tell the branches apart and lie clear of a rounding boundary (over 1e-3 of an 8-bit step
// from x.5, while a float input's rounding moves 255 s(L) by under 1e-5): exact equality is fair.
TEST(Image, SrgbInputsTellTheBranchesApart)
{
    for (double L : kSrgbInputs) {
        EXPECT_NE(to8(srgbLinearSegment(L)), to8(srgbCurve(L))) << L;
        const double scaled = 255.0 * srgbStandard(L);
        EXPECT_GT(std::abs(scaled - std::floor(scaled) - 0.5), 1e-3) << L;
    }
}

// Each input's 8-bit code is the standard's, rounded to nearest: 0.001 -> 3 (12.92 L = 0.0129), 0.01 ->
// 25 (1.055 L^(1/2.4) - 0.055 = 0.0998), 0.5 -> 188 (0.7354), ...
TEST(Image, SrgbCurve)
{
    for (double L : kSrgbInputs) EXPECT_EQ(int(linearToSrgb8(float(L))), to8(srgbStandard(L))) << "linear " << L;
    EXPECT_EQ(linearToSrgb8(0.001f), 3);
    EXPECT_EQ(linearToSrgb8(0.01f), 25);
    EXPECT_EQ(linearToSrgb8(0.5f), 188);
    EXPECT_EQ(linearToSrgb8(0.f), 0);
    EXPECT_EQ(linearToSrgb8(1.f), 255);
    EXPECT_EQ(linearToSrgb8(-1.f), 0);
    EXPECT_EQ(linearToSrgb8(2.f), 255);
    EXPECT_EQ(linearToSrgb8(std::numeric_limits<float>::quiet_NaN()), 0);
}

// The same inputs through a PNG file, read back with libpng: pixel x holds kSrgbInputs[x] in red, green
// and blue (opaque, so no division by alpha), and its bytes are the standard's codes exactly.
TEST(Image, PngEncodesTheSrgbStandard)
{
    const int n = int(std::size(kSrgbInputs));
    Image img(n, 1);
    for (int x = 0; x < n; ++x) {
        for (int c = 0; c < 3; ++c) img.pixel(x, 0)[c] = float(kSrgbInputs[x]);
        img.pixel(x, 0)[3] = 1.f;
    }
    std::string dir = tempDir("brume_png_srgb");
    writeImage(dir + "/a.png", img);
    const testpng::Png png = testpng::readPng(dir + "/a.png");
    ASSERT_TRUE(png.ok);
    ASSERT_EQ(png.width, n);
    ASSERT_EQ(png.channels, 4);
    for (int x = 0; x < n; ++x)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(int(png.pixel(x, 0)[c]), to8(srgbStandard(kSrgbInputs[x]))) << "linear " << kSrgbInputs[x];
}

// Read back with libpng: 8-bit RGBA, sRGB-tagged, colour encoded with the sRGB curve after the
// premultiplied colour is divided by alpha (straight alpha), alpha itself linear.
TEST(Image, PngIsSrgbWithStraightAlpha)
{
    Image img(4, 4);
    for (int i = 0; i < 16; ++i) {
        img.rgba[size_t(i) * 4 + 3] = 0.5f;
        img.rgba[size_t(i) * 4 + 0] = 0.25f;  // premultiplied: straight red 0.5
        img.rgba[size_t(i) * 4 + 1] = 0.01f;  // straight 0.02: on the curve, below the decoding's threshold 0.04045
    }
    img.rgba[3] = 0.f;  // pixel (0, 0) fully transparent
    std::string dir = tempDir("brume_png");
    writeImage(dir + "/a.png", img);
    const testpng::Png png = testpng::readPng(dir + "/a.png");
    ASSERT_TRUE(png.ok);
    EXPECT_EQ(png.colorType, PNG_COLOR_TYPE_RGBA);
    EXPECT_EQ(png.bitDepth, 8);
    EXPECT_TRUE(png.srgb);
    // Pixel (1, 0): straight red 0.5 -> 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 188; green 0.02 -> 1.055 *
    // 0.02^(1/2.4) - 0.055 = 0.1518 -> 39 (the linear segment would give 66); blue 0; alpha 0.5 -> 128.
    const unsigned char* p = png.pixel(1, 0);
    EXPECT_EQ(p[0], 188);
    EXPECT_EQ(p[1], 39);
    EXPECT_EQ(p[2], 0);
    EXPECT_EQ(p[3], 128);
    EXPECT_EQ(png.pixel(0, 0)[3], 0);  // transparent
    EXPECT_EQ(png.pixel(0, 0)[0], 0);  // and its colour 0, not a division by zero
}

namespace {

// An EXR of R, G and B only (no A), as a compositor writes an opaque plate, straight through OpenEXR: a
// w x h data window at (x0, y0) of a dispW x dispH display window; rgb holds 3 values a pixel.
void writeRgbOnlyExr(const std::string& path, int dispW, int dispH, int x0, int y0, int w, int h, const std::vector<float>& rgb,
                     Imf::PixelType type)
{
    Imf::Header header(Imath::Box2i({0, 0}, {dispW - 1, dispH - 1}), Imath::Box2i({x0, y0}, {x0 + w - 1, y0 + h - 1}));
    const char* names[3] = {"R", "G", "B"};
    for (const char* c : names) header.channels().insert(c, Imf::Channel(type));
    std::vector<Imath::half> halves(rgb.begin(), rgb.end());
    const size_t size = type == Imf::HALF ? sizeof(Imath::half) : sizeof(float);
    char* data = type == Imf::HALF ? (char*)halves.data() : (char*)rgb.data();
    const size_t xs = 3 * size, ys = xs * size_t(w);
    char* base = data - (size_t(x0) * xs + size_t(y0) * ys);
    Imf::FrameBuffer fb;
    for (int c = 0; c < 3; ++c) fb.insert(names[c], Imf::Slice(type, base + size_t(c) * size, xs, ys));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

// One channel of an EXR as OpenEXR reads it (NaN where the file lacks it), rows from the top.
std::vector<float> exrChannel(const std::string& path, const char* name, bool& present)
{
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    present = in.header().channels().findChannel(name) != nullptr;
    std::vector<float> v(size_t(w) * size_t(h));
    char* base = (char*)v.data() - (size_t(dw.min.x) + size_t(dw.min.y) * size_t(w)) * sizeof(float);
    Imf::FrameBuffer fb;
    fb.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(w), 1, 1, std::nan("")));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return v;
}

} // namespace

// An image without an alpha channel is opaque: OpenEXR's own RgbaInputFile reads a missing A as 1 (its
// fill value). readExr gives A = 1 at every pixel of an RGB-only file (float and half), as RgbaInputFile
// does, and the colour as written (0.25, 0.5, 0.75 are exact in half).
TEST(Image, ExrWithoutAlphaReadsOpaque)
{
    std::string dir = tempDir("brume_exr_rgb");
    const std::vector<float> rgb = {0.25f, 0.5f, 0.75f, 1.f, 0.f, 0.5f, 2.f, 0.25f, 0.f, 0.f, 0.f, 0.f};  // 2 x 2, one black
    for (Imf::PixelType type : {Imf::FLOAT, Imf::HALF}) {
        SCOPED_TRACE(type == Imf::HALF ? "half" : "float");
        writeRgbOnlyExr(dir + "/rgb.exr", 2, 2, 0, 0, 2, 2, rgb, type);
        const Image img = readExr(dir + "/rgb.exr");
        ASSERT_EQ(img.width, 2);
        ASSERT_EQ(img.height, 2);
        EXPECT_TRUE(img.channels.empty());
        for (int p = 0; p < 4; ++p) {
            for (int c = 0; c < 3; ++c) EXPECT_EQ(img.rgba[size_t(p) * 4 + size_t(c)], rgb[size_t(p) * 3 + size_t(c)]) << p;
            EXPECT_EQ(img.rgba[size_t(p) * 4 + 3], 1.f) << "pixel " << p << " of an RGB-only EXR";
        }
        Imf::RgbaInputFile openexr((dir + "/rgb.exr").c_str());
        std::vector<Imf::Rgba> ref(4);
        openexr.setFrameBuffer(ref.data(), 1, 2);
        openexr.readPixels(0, 1);
        for (int p = 0; p < 4; ++p) EXPECT_EQ(img.rgba[size_t(p) * 4 + 3], float(ref[size_t(p)].a)) << "pixel " << p << ", as OpenEXR reads it";
    }
}

// Comparing an RGB-only EXR with the same colours at alpha 1 finds no difference; with alpha 0 (what a
// missing channel would read as if left unfilled), an alpha error of 1.
TEST(Image, CompareTreatsExrWithoutAlphaAsOpaque)
{
    std::string dir = tempDir("brume_exr_cmp");
    const std::vector<float> rgb = {0.25f, 0.5f, 0.75f, 1.f, 0.f, 0.5f};  // 2 x 1
    writeRgbOnlyExr(dir + "/rgb.exr", 2, 1, 0, 0, 2, 1, rgb, Imf::FLOAT);
    Image opaque(2, 1), clear(2, 1);
    for (int p = 0; p < 2; ++p) {
        for (int c = 0; c < 3; ++c) opaque.pixel(p, 0)[c] = clear.pixel(p, 0)[c] = rgb[size_t(p) * 3 + size_t(c)];
        opaque.pixel(p, 0)[3] = 1.f;
    }
    const Image read = readExr(dir + "/rgb.exr");
    const ImageError same = compareImages(opaque, read);
    EXPECT_EQ(same.maxAbs, 0.0);
    EXPECT_EQ(same.maxAlpha, 0.0);
    EXPECT_EQ(compareImages(clear, read).maxAlpha, 1.0);
}

// brume merge of two RGB-only parts (half, as a compositor writes them) of a 4 x 2 frame: the merged file,
// read with OpenEXR itself, has an A channel of 1 everywhere and the parts' colours.
TEST(Image, MergeTreatsExrWithoutAlphaAsOpaque)
{
    std::string dir = tempDir("brume_exr_merge");
    const std::vector<float> left = {0.25f, 0.5f, 0.75f, 1.f, 0.f, 0.5f, 0.f, 0.f, 0.f, 0.5f, 0.5f, 0.5f};
    const std::vector<float> right = {2.f, 0.25f, 0.f, 0.f, 1.f, 0.f, 0.75f, 0.75f, 0.25f, 0.f, 0.f, 1.f};
    writeRgbOnlyExr(dir + "/p0.exr", 4, 2, 0, 0, 2, 2, left, Imf::HALF);
    writeRgbOnlyExr(dir + "/p1.exr", 4, 2, 2, 0, 2, 2, right, Imf::HALF);
    const std::string cmd = std::string("'") + BRUME_EXE + "' merge '" + dir + "/p0.exr' '" + dir + "/p1.exr' -o '" + dir + "/m.exr' --quiet";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    bool hasA = false, hasR = false;
    const std::vector<float> a = exrChannel(dir + "/m.exr", "A", hasA), r = exrChannel(dir + "/m.exr", "R", hasR);
    ASSERT_TRUE(hasA) << "the merged frame has no alpha channel";
    ASSERT_EQ(a.size(), 8u);
    for (size_t p = 0; p < 8; ++p) EXPECT_EQ(a[p], 1.f) << "merged pixel " << p;
    // R of row 0: left's pixels (0, 0), (1, 0), then right's.
    EXPECT_EQ(r[0], 0.25f);
    EXPECT_EQ(r[1], 1.f);
    EXPECT_EQ(r[2], 2.f);
    EXPECT_EQ(r[3], 0.f);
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
