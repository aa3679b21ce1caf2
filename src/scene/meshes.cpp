#include "brume/scene/meshes.h"
#include "brume/convert/convert.h"
#include "brume/core/error.h"

#include <cmath>

namespace brume {

namespace {
// Scale, then rotate about x, y and z in that order (degrees), then translate.
glm::dvec3 place(const MeshDesc& m, const glm::dvec3& p)
{
    glm::dvec3 q = p * m.scale;
    const double kDeg = 3.14159265358979323846 / 180.0;
    for (int axis = 0; axis < 3; ++axis) {
        const double a = m.rotateDeg[axis] * kDeg, c = std::cos(a), s = std::sin(a);
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        const double qu = q[u], qv = q[v];
        q[u] = c * qu - s * qv;
        q[v] = s * qu + c * qv;
    }
    return q + m.translate;
}
} // namespace

LoadedSurfaces loadSurfaces(const SceneDesc& scene, const std::string& sceneFile, const std::optional<Box>& volumes)
{
    LoadedSurfaces out;
    if (scene.meshes.empty() && !scene.ground) return out;
    out.surfaces = std::make_shared<Surfaces>();
    Surfaces& s = *out.surfaces;
    for (size_t i = 0; i < scene.meshes.size(); ++i) {
        const MeshDesc& md = scene.meshes[i];
        std::vector<glm::dvec3> points;
        std::vector<glm::uvec3> triangles;
        try {
            readTriangleMesh(md.file, points, triangles);
        } catch (const Error& e) {
            throw IoError(sceneFile + ": meshes[" + std::to_string(i) + "]: " + e.what());
        }
        for (glm::dvec3& p : points) {
            p = place(md, p);
            out.meshBox = out.meshBox ? Box{glm::min(out.meshBox->first, p), glm::max(out.meshBox->second, p)} : Box{p, p};
        }
        s.materials.push_back(md.material);
        s.add(points, triangles, int(s.materials.size() - 1), md.flat, md.file);
    }
    if (scene.ground) {
        std::optional<Box> all = volumes;
        if (out.meshBox) all = all ? Box{glm::min(all->first, out.meshBox->first), glm::max(all->second, out.meshBox->second)} : out.meshBox;
        const Box b = all.value_or(Box{glm::dvec3(-0.5), glm::dvec3(0.5)});
        const glm::dvec3 c = 0.5 * (b.first + b.second), size = b.second - b.first;
        const double half = 50.0 * std::max({size.x, size.y, size.z, 1e-6});
        const double y = scene.ground->height.value_or(b.first.y);
        const std::vector<glm::dvec3> quad{{c.x - half, y, c.z - half}, {c.x + half, y, c.z - half}, {c.x + half, y, c.z + half}, {c.x - half, y, c.z + half}};
        s.materials.push_back(scene.ground->material);
        s.add(quad, {{0, 2, 1}, {0, 3, 2}}, int(s.materials.size() - 1), true, "ground");
    }
    s.commit();
    return out;
}

} // namespace brume
