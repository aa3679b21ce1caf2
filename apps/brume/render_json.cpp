#include "render_json.h"
#include "brume/core/error.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace brume {
namespace {

using json = nlohmann::json;

json vec(const glm::dvec3& v) { return json::array({v.x, v.y, v.z}); }

json facts(const FrameFacts& f)
{
    json j;
    const RenderPlan& p = *f.plan;
    j["plan"] = {{"emission", p.emission},
                 {"scattering", p.scattering},
                 {"multiple_scattering", p.multipleScattering},
                 {"lights", p.lights.size()},
                 {"layers", p.layers.size()},
                 {"environment", vec(p.environment)},
                 {"explain", p.explain},
                 {"chosen", f.chosen}};
    const Camera& c = *f.camera;
    j["camera"] = {{"type", c.type == CameraType::Perspective ? "persp" : "ortho"},
                   {"eye", vec(c.eye)},
                   {"look_at", vec(c.lookAt)},
                   {"up", vec(c.up)},
                   {"fov", c.fovDeg},
                   {"ortho_width", c.orthoWidth}};
    j["volumes"] = f.volumes;
    if (f.volume) {
        const Volume& v = *f.volume;
        j["volume"] = {{"file", v.file},
                       {"grid", v.gridName},
                       {"voxel_size", vec(v.voxelSize)},
                       {"leaves", v.tree.leaves.size()},
                       {"tree_bytes", v.tree.memoryBytes()},
                       {"load", {{"read_seconds", v.loadTimes.read},
                                 {"build_seconds", v.loadTimes.build},
                                 {"child_process", v.loadTimes.isolated}}}};
        const MediumDesc& m = *f.medium;
        j["medium"] = {{"sigma_a", vec(m.sigmaA)},
                       {"sigma_s", vec(m.sigmaS)},
                       {"density_scale", m.densityScale},
                       {"emission", vec(m.emission)},
                       {"g", m.g}};
    }
    return j;
}

} // namespace

std::string planJson(const FrameFacts& f) { return facts(f).dump(2); }

void writeStatsJson(const std::string& path, const FrameFacts& f, const RenderStats& s, int width, int height,
                    int threads, const std::string& output)
{
    json j = facts(f);
    j["output"] = output;
    j["width"] = width;
    j["height"] = height;
    j["threads"] = threads;
    j["stats"] = {{"seconds", s.seconds},
                  {"rays", s.rays},
                  {"cells", s.cells},
                  {"nodes", s.nodes},
                  {"samples", s.samples},
                  {"shadow_rays", s.shadowRays},
                  {"inscatter", s.inscatter},
                  {"inscatter_limited", s.inscatterLimited},
                  {"cache_lookups", s.cacheLookups},
                  {"cache_rays", s.cacheRays},
                  {"cache_seconds", s.cacheSeconds},
                  {"emission_lookups", s.emissionLookups},
                  {"color_lookups", s.colorLookups}};
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp);
        out << j.dump(2) << "\n";
        out.close();
        if (!out) {
            std::remove(tmp.c_str());
            throw IoError(path + ": cannot write the stats: " + std::strerror(errno));
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw IoError(path + ": cannot write the stats: " + std::strerror(errno));
    }
}

FrameFacts frameFacts(const Scene& scene)
{
    static const MediumDesc none;
    const bool any = !scene.desc.volumes.empty();
    return {&scene.camera, scene.volume(), scene.desc.volumes.size(), any ? &scene.desc.volumes[0].medium : &none, &scene.plan,
            scene.chosen};
}

void printExplain(const FrameFacts& f)
{
    for (const std::string& line : f.chosen) std::printf("plan: %s\n", line.c_str());
    for (const std::string& line : f.plan->explain) std::printf("plan: %s\n", line.c_str());
    const Camera& cam = *f.camera;
    std::printf("camera: %s eye %.17g,%.17g,%.17g look_at %.17g,%.17g,%.17g up %.17g,%.17g,%.17g fov %.17g ortho_width %.17g\n",
                cam.type == CameraType::Perspective ? "persp" : "ortho", cam.eye.x, cam.eye.y, cam.eye.z, cam.lookAt.x, cam.lookAt.y,
                cam.lookAt.z, cam.up.x, cam.up.y, cam.up.z, cam.fovDeg, cam.orthoWidth);
    if (!f.volume) return;
    const Volume& vol = *f.volume;
    std::printf("volume: %s grid '%s' voxel size %.17g,%.17g,%.17g volumes %zu\n", vol.file.c_str(), vol.gridName.c_str(),
                vol.voxelSize.x, vol.voxelSize.y, vol.voxelSize.z, f.volumes);
    const Volume::LoadTimes& lt = vol.loadTimes;
    std::printf("load: read %.3f s, tree built %.3f s (%zu leaves, %.1f MB)%s\n", lt.read, lt.build, vol.tree.leaves.size(),
                double(vol.tree.memoryBytes()) / 1e6,
                lt.isolated ? ", both in a child process that handed the tree over in shared memory" : "");
    const MediumDesc& m = *f.medium;
    const glm::dvec3 &a = m.sigmaA, &e = m.emission;
    std::printf("medium: sigma_a %.17g,%.17g,%.17g density_scale %.17g emission %.17g,%.17g,%.17g g %.17g\n", a.x, a.y, a.z,
                m.densityScale, e.x, e.y, e.z, m.g);
}

} // namespace brume
