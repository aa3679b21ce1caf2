// Blackbody emission in linear sRGB (D65) primaries. Colour: the CIE 1931 chromaticity of the Planckian
// locus by Krystek's 1985 rational approximation (within 3e-4 of the locus, 1000 K to 15000 K). Brightness:
// Planck's law integrated against Wyman, Sloan and Shirley's (JCGT 2013) fit of the y-bar matching function,
// relative to 6500 K. (Integrating Planck against the fitted x-bar and z-bar too was tried: the fit's weak
// red tail puts 1000 K 0.011 off the locus.)
#pragma once
#include <glm/glm.hpp>

namespace brume {

// CIE XYZ of a blackbody at `kelvin`, relative: Y(6500 K) = 1, so hotter is brighter as T^4 predicts.
glm::dvec3 blackbodyXyz(double kelvin);
// The same in linear sRGB (may have small negative components for very hot or cold colours: clamped to 0).
glm::dvec3 blackbodyRgb(double kelvin);
glm::dvec3 xyzToLinearSrgb(const glm::dvec3& xyz);
// blackbodyRgb from a table (10 K steps to 50000 K, linearly interpolated), for per-sample use.
glm::dvec3 blackbodyRgbFast(double kelvin);

} // namespace brume
