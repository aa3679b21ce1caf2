// Lights, in pbrt's units: a directional light of intensity E delivers irradiance E to a surface facing it;
// a point light of intensity I delivers I / r^2 at distance r; an environment of colour C is a constant
// radiance C from every direction.
#pragma once
#include <glm/glm.hpp>

namespace brume {

class ShadowCache;

struct Light {
    enum class Type { Directional, Point };
    Type type = Type::Directional;
    glm::dvec3 direction{0, 0, -1};  // directional: the way the light travels (unit)
    glm::dvec3 position{0.0};        // point
    glm::dvec3 radiance{1.0};        // colour times intensity: irradiance (directional) or intensity (point)
    const ShadowCache* cache = nullptr;  // precomputed transmittance, when asked for (--shadow-cache)
};

} // namespace brume
