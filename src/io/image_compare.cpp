#include "brume/core/error.h"
#include "brume/io/image.h"

#include <algorithm>
#include <cmath>

namespace brume {

ImageError compareImages(const Image& a, const Image& b)
{
    if (a.width != b.width || a.height != b.height)
        throw ValueError("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) + " and " +
                         std::to_string(b.width) + "x" + std::to_string(b.height));
    ImageError e;
    double se = 0, seA = 0;
    size_t over = 0, n = size_t(a.width) * size_t(a.height);
    for (size_t p = 0; p < n; ++p) {
        bool big = false;
        for (size_t c = 0; c < 4; ++c) {
            double d = std::abs(double(a.rgba[p * 4 + c]) - double(b.rgba[p * 4 + c]));
            if (!(d == d)) d = INFINITY;  // a NaN is as wrong as can be
            se += d * d;
            e.maxAbs = std::max(e.maxAbs, d);
            big = big || d > 1.0 / 255.0;
            if (c == 3) {
                seA += d * d;
                e.maxAlpha = std::max(e.maxAlpha, d);
            }
        }
        over += big;
    }
    double np = std::max<double>(1.0, double(n));
    e.rmse = std::sqrt(se / (4.0 * np));
    e.rmseAlpha = std::sqrt(seA / np);
    e.over255 = double(over) / np;
    return e;
}

} // namespace brume
