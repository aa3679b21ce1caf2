// exr_diff A.exr B.exr: RMSE and largest absolute difference of RGBA and of alpha alone, and the share of
// pixels differing by more than 1/255 in any channel, and identical=yes when every channel (RGBA and extra layers) is equal bit
// for bit. exr_diff --finite A.exr: status 1 on a NaN or
// infinite pixel (the bad-input tests use it). exr_diff --alpha-max A.exr, --rgb-max A.exr: the largest alpha, the largest colour. exr_diff --channel=NAME A.exr: that channel's values. A benchmarking and test aid, not part of brume.
#include "brume/core/error.h"
#include "brume/io/image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

int main(int argc, char** argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: exr_diff A.exr B.exr | exr_diff --finite A.exr | exr_diff --alpha-max|--rgb-max A.exr | "
                             "exr_diff --channel=NAME A.exr\n");
        return 2;
    }
    try {
        if (std::string(argv[1]) == "--alpha-max" || std::string(argv[1]) == "--rgb-max") {
            // the largest alpha (a blank image prints 0), or the largest colour (a black silhouette prints 0)
            const bool alpha = std::string(argv[1]) == "--alpha-max";
            brume::Image a = brume::readExr(argv[2]);
            float m = 0;
            for (size_t i = 0; i < a.rgba.size(); ++i)
                if ((i % 4 == 3) == alpha) m = std::max(m, a.rgba[i]);
            std::printf("%g\n", double(m));
            return 0;
        }
        if (std::string(argv[1]).rfind("--channel=", 0) == 0) {  // one channel's values, one line a pixel, rows from the top
            const std::string name = std::string(argv[1]).substr(10);
            brume::Image a = brume::readExr(argv[2]);
            for (const brume::ImageChannel& c : a.channels)
                if (c.name == name) {
                    for (float v : c.values) std::printf("%.9g\n", double(v));
                    return 0;
                }
            std::fprintf(stderr, "exr_diff: %s has no channel %s\n", argv[2], name.c_str());
            return 1;
        }
        if (std::string(argv[1]) == "--finite") {  // status 1 when any channel of any pixel is NaN or infinite
            brume::Image a = brume::readExr(argv[2]);
            for (float v : a.rgba)
                if (!std::isfinite(v)) {
                    std::fprintf(stderr, "exr_diff: %s has a non-finite pixel\n", argv[2]);
                    return 1;
                }
            return 0;
        }
        brume::Image a = brume::readExr(argv[1]), b = brume::readExr(argv[2]);
        // Whether every channel (RGBA and the extra layers, by name and order) is the same, bit for bit.
        bool same = a.width == b.width && a.height == b.height && a.channels.size() == b.channels.size() &&
                    std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
        for (size_t c = 0; same && c < a.channels.size(); ++c)
            same = a.channels[c].name == b.channels[c].name &&
                   std::memcmp(a.channels[c].values.data(), b.channels[c].values.data(), a.channels[c].values.size() * sizeof(float)) == 0;
        if (a.width != b.width || a.height != b.height) {
            std::printf("sizes differ: %dx%d and %dx%d identical=no\n", a.width, a.height, b.width, b.height);
            return 0;
        }
        brume::ImageError e = brume::compareImages(a, b);
        std::printf("rmse_rgba=%.3g max_rgba=%.3g rmse_alpha=%.3g max_alpha=%.3g over_1/255=%.2f%% identical=%s\n", e.rmse, e.maxAbs,
                    e.rmseAlpha, e.maxAlpha, 100.0 * e.over255, same ? "yes" : "no");
    } catch (const brume::Error& e) {
        std::fprintf(stderr, "exr_diff: %s\n", e.what());
        return 1;
    }
    return 0;
}
