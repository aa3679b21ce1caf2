// A scene's meshes and ground plane, read and placed, in one Surfaces (render/surfaces.h).
#pragma once
#include "brume/render/surfaces.h"
#include "brume/scene/scene.h"

#include <memory>
#include <optional>
#include <utility>

namespace brume {

using Box = std::pair<glm::dvec3, glm::dvec3>;
struct LoadedSurfaces {
    std::shared_ptr<Surfaces> surfaces;  // none where the scene has no mesh and no ground
    std::optional<Box> meshBox;          // the meshes' world box (without the ground), for the camera's framing
};

// Reads every mesh of the scene (errors name "SCENE: meshes[i]"), places it, and adds the ground below the
// volumes' box `volumes` and the meshes.
LoadedSurfaces loadSurfaces(const SceneDesc& scene, const std::string& sceneFile, const std::optional<Box>& volumes);

} // namespace brume
