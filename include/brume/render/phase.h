// Henyey-Greenstein phase function. Directions follow the light: cos_theta = dot(wIn, wOut), wIn the
// direction light travels before scattering and wOut after, so g > 0 scatters forward. Normalised so that
// it integrates to 1 over the sphere (isotropic: 1 / (4 pi)).
#pragma once
#include <glm/glm.hpp>

#include <cmath>

namespace brume {

constexpr double kInv4Pi = 0.07957747154594767;

// Density of cos_theta's direction. For |g| = 1 the phase function is a delta; its density is 0 off the
// delta and not defined on it, so this returns 0 there too (never NaN).
inline double hgPhase(double cosTheta, double g)
{
    double denom = 1.0 + g * g - 2.0 * g * cosTheta;
    if (!(denom > 1e-12)) return 0.0;
    return kInv4Pi * (1.0 - g * g) / (denom * std::sqrt(denom));
}

// Samples cos_theta with density hgPhase (times 2 pi) from u in [0, 1). Exact at g = 0 and g = +-1.
inline double hgSampleCos(double g, double u)
{
    if (std::abs(g) < 1e-3) return 1.0 - 2.0 * u;
    if (g >= 1.0) return 1.0;
    if (g <= -1.0) return -1.0;
    double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    double c = (1.0 + g * g - s * s) / (2.0 * g);
    return std::fmax(-1.0, std::fmin(1.0, c));
}

// A direction around `axis` (unit) at cos_theta, with azimuth 2 pi u.
inline glm::dvec3 directionAround(const glm::dvec3& axis, double cosTheta, double u)
{
    double sinTheta = std::sqrt(std::fmax(0.0, 1.0 - cosTheta * cosTheta));
    double phi = 2.0 * M_PI * u;
    // A branchless orthonormal basis (Duff et al. 2017).
    double sign = std::copysign(1.0, axis.z);
    double a = -1.0 / (sign + axis.z), b = axis.x * axis.y * a;
    glm::dvec3 t(1.0 + sign * axis.x * axis.x * a, sign * b, -sign * axis.x);
    glm::dvec3 bt(b, sign + axis.y * axis.y * a, -axis.y);
    return sinTheta * std::cos(phi) * t + sinTheta * std::sin(phi) * bt + cosTheta * axis;
}

} // namespace brume
