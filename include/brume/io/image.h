// Images in memory and on disk: linear, premultiplied RGBA floats; EXR (float) and PNG (8-bit sRGB) files.
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace brume {

// An extra channel written beside RGBA in an EXR (an AOV), named as compositors read them: "depth.Z",
// "N.X", "P.Y", ...; one float a pixel, row-major from the top-left. PNG files have none.
struct ImageChannel {
    std::string name;
    std::vector<float> values;
};

struct Image {
    int width = 0, height = 0;
    // A part of a larger frame (a tile, `brume render --tile`): its rows and columns start at (originX,
    // originY) of a displayWidth x displayHeight frame, written as the EXR's data window inside its display
    // window. displayWidth 0: the image is the whole frame.
    int displayWidth = 0, displayHeight = 0, originX = 0, originY = 0;
    std::vector<float> rgba;  // row-major from the top-left pixel, 4 floats a pixel, premultiplied alpha
    std::vector<ImageChannel> channels;  // written after R, G, B, A in an EXR
    // EXR header attributes: strings (brume's version, command line, settings), and the camera as Nuke
    // reads it ("worldToCamera", 16 floats row-major, a row-vector matrix as OpenEXR stores it; empty: none).
    std::vector<std::pair<std::string, std::string>> attributes;
    std::vector<float> worldToCamera;
    Image() = default;
    Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0.f) {}
    float* pixel(int x, int y) { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
    const float* pixel(int x, int y) const { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
};

// Writes by extension (.exr or .png) to a temporary file beside `path`, then renames it into place, so the
// file is whole or absent. Throws IoError naming the path.
void writeImage(const std::string& path, const Image& img);
// Checks that `path` can be written (known extension, existing writable folder, not a folder itself), so a
// long render does not end in an error it could have reported first.
void checkWritable(const std::string& path);

void writeExr(const std::string& path, const Image& img);  // to exactly this path, not atomic
// One float channel (e.g. a slice's raw values), row-major from the top-left: atomically to an .exr, or to
// exactly this path (writeExrChannel).
void writeValueExr(const std::string& path, int width, int height, const std::vector<float>& values, const std::string& channel);
void writeExrChannel(const std::string& path, int width, int height, const std::vector<float>& values, const std::string& channel);
Image readExr(const std::string& path);  // R, G, B, A float or half channels, and any others as channels

// How far image b is from reference a: RMSE and largest absolute difference over RGBA and over alpha alone,
// and the share of pixels differing by more than 1/255 in any channel. Sizes must match (ValueError).
struct ImageError {
    double rmse = 0, maxAbs = 0, rmseAlpha = 0, maxAlpha = 0, over255 = 0;
};
ImageError compareImages(const Image& a, const Image& b);

// 8-bit sRGB encoding of one linear value in [0, 1] (clamped), as the sRGB standard's curve.
unsigned char linearToSrgb8(float v);

} // namespace brume
