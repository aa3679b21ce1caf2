// A PNG file read back with libpng, as any viewer reads it: for tests that check the bytes brume wrote.
#pragma once
#include <png.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace brume::testpng {

struct Png {
    bool ok = false;  // false: not a PNG, or libpng failed
    int width = 0, height = 0, colorType = -1, bitDepth = 0, channels = 0;
    bool srgb = false;  // an sRGB chunk
    std::vector<unsigned char> bytes;  // rows from the top, as stored (channels bytes a pixel at depth 8)
    const unsigned char* pixel(int x, int y) const { return &bytes[(size_t(y) * size_t(width) + size_t(x)) * size_t(channels)]; }
};

inline Png readPng(const std::string& path)
{
    std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), std::fclose);
    if (!file) return Png{};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {  // libpng failed: it jumps back here
        png_destroy_read_struct(&png, &info, nullptr);
        return Png{};
    }
    Png p;
    png_init_io(png, file.get());
    png_read_info(png, info);
    p.width = int(png_get_image_width(png, info));
    p.height = int(png_get_image_height(png, info));
    p.colorType = png_get_color_type(png, info);
    p.bitDepth = png_get_bit_depth(png, info);
    p.channels = png_get_channels(png, info);
    int intent = -1;
    p.srgb = png_get_sRGB(png, info, &intent) != 0;
    const size_t rowBytes = png_get_rowbytes(png, info);
    p.bytes.resize(rowBytes * size_t(p.height));
    for (int y = 0; y < p.height; ++y) png_read_row(png, p.bytes.data() + rowBytes * size_t(y), nullptr);
    png_destroy_read_struct(&png, &info, nullptr);
    p.ok = true;
    return p;
}

} // namespace brume::testpng
