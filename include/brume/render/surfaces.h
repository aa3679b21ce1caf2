// Triangle meshes in a scene, traced with Embree 3: the first hit along a camera ray (where the volume's
// integral stops) and whether a shadow ray reaches its light. Embree works in float; the hit distance is
// recomputed in double on the hit triangle, so that a volume segment ends at the surface to double rounding.
#pragma once
#include "brume/scene/scene.h"

#include <glm/glm.hpp>

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace brume {

struct MeshHit {
    double t = std::numeric_limits<double>::infinity();  // none: infinite
    glm::dvec3 normal{0.0};  // unit, shading normal (interpolated where the mesh has smooth vertices), facing the ray
    glm::dvec3 geometric{0.0};  // unit geometric normal, facing the ray (for offsets)
    int material = -1;
};

class Surfaces {
public:
    Surfaces();
    ~Surfaces();
    Surfaces(const Surfaces&) = delete;
    Surfaces& operator=(const Surfaces&) = delete;

    // One mesh in world space (already transformed). Vertex normals are the area-weighted means of the
    // faces around each vertex (welded meshes shade smoothly) unless `flat`.
    void add(const std::vector<glm::dvec3>& points, const std::vector<glm::uvec3>& triangles, int material, bool flat,
             const std::string& name);
    void commit();  // after the last add, before the first ray

    // The first hit with t in (tmin, tmax).
    MeshHit intersect(const glm::dvec3& o, const glm::dvec3& d, double tmin, double tmax) const;
    // Whether anything lies on o + t d for t in (tmin, tmax).
    bool occluded(const glm::dvec3& o, const glm::dvec3& d, double tmin, double tmax) const;
    // Whether some mesh's bounding box meets the box [lo, hi] swept along `toLight` to infinity: false
    // means no light ray in direction toLight from any point of the box can reach a surface (exact: the
    // sweep against each box, by the Minkowski sum of the two).
    bool mayBlock(const glm::dvec3& lo, const glm::dvec3& hi, const glm::dvec3& toLight) const;

    std::vector<SurfaceMaterial> materials;
    // How far a ray leaving a surface starts from it: Embree's float hits are good to about 1e-7 of the
    // coordinates, so 1e-5 of the scene's size (set by commit).
    double epsilon = 1e-6;
    size_t triangles() const { return mTriangles; }
    size_t meshes() const { return mMeshes.size(); }
    const std::vector<std::string>& names() const { return mNames; }
    glm::dvec3 lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};  // world box

private:
    struct Mesh {
        std::vector<glm::dvec3> points, normals;
        std::vector<glm::uvec3> triangles;
        int material = 0;
    };
    struct Embree;
    std::unique_ptr<Embree> mEmbree;
    std::vector<Mesh> mMeshes;  // by Embree geometry id
    std::vector<std::pair<glm::dvec3, glm::dvec3>> mBoxes;  // each mesh's world box
    std::vector<std::string> mNames;
    size_t mTriangles = 0;
};

struct LayeredContext;
struct WalkCounters;
// The radiance a mesh hit at x (seen along d) sends back: for each light, E * max(0, n.l) * (color / pi +
// specular * (shininess + 8) / (8 pi) * max(0, n.h)^shininess), E its irradiance times the transmittance
// through every absorbing layer of lc and 0 where a surface blocks it; plus color * environment (a constant
// environment's irradiance pi C, reflected by a Lambertian surface, without occlusion). Holdouts: 0.
glm::dvec3 meshRadiance(const Surfaces& s, const MeshHit& hit, const LayeredContext& lc, const glm::dvec3& x, const glm::dvec3& d,
                        const glm::dvec3& environment, WalkCounters& counters);

} // namespace brume
