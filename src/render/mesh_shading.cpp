// A mesh hit's own radiance (render/surfaces.h): the scene's lights through the volumes and the other
// surfaces, a diffuse and a normalised Blinn-Phong lobe, and the environment unoccluded.
#include "brume/render/layered.h"
#include "brume/render/surfaces.h"

#include <cmath>

namespace brume {

glm::dvec3 meshRadiance(const Surfaces& s, const MeshHit& hit, const LayeredContext& lc, const glm::dvec3& x, const glm::dvec3& d,
                        const glm::dvec3& environment, WalkCounters& counters)
{
    const SurfaceMaterial& m = s.materials.at(size_t(hit.material));
    if (m.holdout) return glm::dvec3(0.0);
    constexpr double kPi = 3.14159265358979323846;
    const glm::dvec3 n = hit.normal, v = -d;
    // Leave the surface on the side the ray came from, by more than Embree's float error.
    const glm::dvec3 p = x + s.epsilon * hit.geometric;
    glm::dvec3 L = m.color * environment;
    const double specNorm = m.specular * (m.shininess + 8.0) / (8.0 * kPi);
    for (size_t k = 0; k < lc.lights.size(); ++k) {
        glm::dvec3 toLight, radiance;
        double dist;
        if (!lightGeometry(lc.lights[k], p, toLight, dist, radiance)) continue;
        const double cosL = glm::dot(n, toLight);
        if (cosL <= 0.0 || glm::dot(hit.geometric, toLight) <= 0.0) continue;  // lit from behind
        if (s.occluded(p, toLight, s.epsilon, dist)) continue;
        glm::dvec3 brdf = m.color / kPi;
        if (specNorm > 0.0) {
            const glm::dvec3 h = glm::normalize(toLight + v);
            brdf += glm::dvec3(specNorm * std::pow(std::max(0.0, glm::dot(n, h)), m.shininess));
        }
        L += brdf * radiance * cosL * transmittanceToLight(lc, k, p, toLight, dist, counters);
    }
    return L;
}

} // namespace brume
