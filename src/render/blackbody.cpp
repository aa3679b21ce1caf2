#include "brume/render/blackbody.h"

#include <cmath>
#include <mutex>
#include <vector>

namespace brume {
namespace {

double lobe(double x, double mu, double s1, double s2)
{
    double t = (x - mu) / (x < mu ? s1 : s2);
    return std::exp(-0.5 * t * t);
}

// The y-bar (luminance) matching function: Wyman, Sloan, Shirley 2013, "Simple Analytic Approximations to
// the CIE XYZ Color Matching Functions", multi-lobe fit.
double ybar(double nm) { return 0.821 * lobe(nm, 568.8, 46.9, 40.5) + 0.286 * lobe(nm, 530.9, 16.3, 31.1); }

// Spectral radiance of a blackbody (Planck), per metre of wavelength; only ratios matter here.
double planck(double nm, double kelvin)
{
    const double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23;
    double l = nm * 1e-9;
    return 2.0 * h * c * c / (l * l * l * l * l) / std::expm1(h * c / (l * k * kelvin));
}

// Luminance: Planck's law integrated against the y-bar fit, which is close to the table over the band.
double luminance(double kelvin)
{
    double sum = 0.0;
    for (double nm = 360.0; nm <= 830.0; nm += 1.0) sum += planck(nm, kelvin) * ybar(nm);
    return sum;
}

// Chromaticity: Krystek's (1985) rational approximation of the Planckian locus in CIE 1960 (u, v), within
// about 3e-4 of the locus from 1000 K to 15000 K; outside that range the end colour is kept.
void chromaticity(double kelvin, double& x, double& y)
{
    double t = std::fmin(15000.0, std::fmax(1000.0, kelvin));
    double u = (0.860117757 + 1.54118254e-4 * t + 1.28641212e-7 * t * t) / (1.0 + 8.42420235e-4 * t + 7.08145163e-7 * t * t);
    double v = (0.317398726 + 4.22806245e-5 * t + 4.20481691e-8 * t * t) / (1.0 - 2.89741816e-5 * t + 1.61456053e-7 * t * t);
    double d = 2.0 * u - 8.0 * v + 4.0;
    x = 3.0 * u / d;
    y = 2.0 * v / d;
}

} // namespace

glm::dvec3 blackbodyXyz(double kelvin)
{
    if (!(kelvin > 0.0) || !std::isfinite(kelvin)) return glm::dvec3(0.0);
    static const double y6500 = luminance(6500.0);
    double Y = luminance(kelvin) / y6500, x, y;
    chromaticity(kelvin, x, y);
    return {Y * x / y, Y, Y * (1.0 - x - y) / y};
}

glm::dvec3 xyzToLinearSrgb(const glm::dvec3& v)
{
    return {3.2404542 * v.x - 1.5371385 * v.y - 0.4985314 * v.z, -0.9692660 * v.x + 1.8760108 * v.y + 0.0415560 * v.z,
            0.0556434 * v.x - 0.2040259 * v.y + 1.0572252 * v.z};
}

glm::dvec3 blackbodyRgb(double kelvin) { return glm::max(xyzToLinearSrgb(blackbodyXyz(kelvin)), glm::dvec3(0.0)); }

glm::dvec3 blackbodyRgbFast(double kelvin)
{
    // 10 K steps, linearly interpolated: the colour changes by under 0.1% between entries above 1000 K.
    static std::vector<glm::dvec3> table;
    static std::once_flag once;
    const int kSteps = 5000;
    const double kStep = 10.0;
    std::call_once(once, [&] {
        table.resize(kSteps + 1);
        for (int k = 0; k <= kSteps; ++k) table[size_t(k)] = blackbodyRgb(k * kStep);
    });
    if (!(kelvin > 0.0)) return glm::dvec3(0.0);
    double k = std::min(kelvin / kStep, double(kSteps));
    int i = std::min(int(k), kSteps - 1);
    double f = k - i;
    return table[size_t(i)] * (1.0 - f) + table[size_t(i) + 1] * f;
}

} // namespace brume
