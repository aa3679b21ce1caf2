// exr_diff A.exr B.exr: RMSE and largest absolute difference of RGBA and of alpha alone, and the share of
// pixels differing by more than 1/255 in any channel. exr_diff --finite A.exr: status 1 on a NaN or
// infinite pixel (the bad-input tests use it). A benchmarking and test aid, not part of brume.
#include "brume/core/error.h"
#include "brume/io/image.h"

#include <cmath>
#include <cstdio>
#include <string>

int main(int argc, char** argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: exr_diff A.exr B.exr | exr_diff --finite A.exr\n");
        return 2;
    }
    try {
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
        if (a.width != b.width || a.height != b.height) {
            std::fprintf(stderr, "exr_diff: sizes differ\n");
            return 1;
        }
        double se = 0, seA = 0, maxAbs = 0, maxA = 0;
        size_t over = 0, n = size_t(a.width) * size_t(a.height);
        for (size_t p = 0; p < n; ++p) {
            bool big = false;
            for (int c = 0; c < 4; ++c) {
                double d = double(a.rgba[p * 4 + size_t(c)]) - double(b.rgba[p * 4 + size_t(c)]);
                se += d * d;
                maxAbs = std::max(maxAbs, std::abs(d));
                big = big || std::abs(d) > 1.0 / 255.0;
                if (c == 3) {
                    seA += d * d;
                    maxA = std::max(maxA, std::abs(d));
                }
            }
            over += big;
        }
        std::printf("rmse_rgba=%.3g max_rgba=%.3g rmse_alpha=%.3g max_alpha=%.3g over_1/255=%.2f%%\n",
                    std::sqrt(se / (4.0 * double(n))), maxAbs, std::sqrt(seA / double(n)), maxA,
                    100.0 * double(over) / double(n));
    } catch (const brume::Error& e) {
        std::fprintf(stderr, "exr_diff: %s\n", e.what());
        return 1;
    }
    return 0;
}
