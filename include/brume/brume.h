// brume as a library: a scene described in a SceneDesc (a scene file's, or one built in code) is loaded
// once by loadScene (every grid read through the checked child loader, the camera framed, the defaults a
// user did not give chosen and said, the plan made) and rendered by renderFrame as often as asked (a
// turntable, a viewer's frames, a notebook's). `brume render`, the viewer and the Python module call these
// and nothing else of the render core: the app only parses options and prints.
#pragma once
#include "brume/render/motion.h"
#include "brume/render/renderer.h"
#include "brume/scene/meshes.h"
#include "brume/scene/quality.h"
#include "brume/scene/scene.h"

#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace brume {

struct LoadOptions {
    // The scene file the description came from: errors name its entries ("SCENE: volumes[1]: ..."), meshes
    // resolve against it. Empty: a file rendered on its own.
    std::string sceneFile;
    bool strict = false;  // refuse a grid with NaN, infinite or negative voxels (otherwise read as 0 and warned)
    // A frame of a sequence: its number goes into the files' runs of # or $F, the camera keys are read at it,
    // and a blank frame is a warning rather than an error. None: the first key's frame, files as named.
    std::optional<int> frame;
    std::optional<Box> framing;  // the box an automatic camera frames (a sequence's union); none: the scene's own
    std::optional<ChosenCoefficients> chosen;  // the first volume's coefficients where they are chosen (a sequence's, once)
    // A file on its own whose medium and lights nobody gave takes the default look (a key light and a sky
    // fill, defaultKeyLight); shadowsGiven: a shadow setting was given, which the look then keeps.
    bool defaultLook = false, shadowsGiven = false;
    // A sequence's first pass: stop once the volumes are read and their medium chosen (densityBox and
    // chosenCoefficients are set; no plan).
    bool firstPass = false;
};

// Where a loaded scene's grids live; the plan points into it.
struct SceneStorage {
    std::deque<Volume> volumes;  // the density volumes, in the scene's order
    std::deque<Volume> grids;    // the further grids the media name (emission, temperature, components)
    std::deque<ColorGrid> colors;
    std::deque<VelocityGrid> velocities;
};

struct Scene {
    SceneDesc desc;  // as rendered: this frame's files, the default look's light, the coefficients chosen
    Camera camera;   // the scene's, framed over the volumes and meshes where it does not place itself
    RenderPlan plan;
    LoadedScene loaded;  // what the plan was made from
    // A keyframed camera over motion blur's shutter (time in frames from the frame); empty: it stands still.
    std::function<Camera(double)> cameraAt;
    std::vector<std::string> chosen;    // what was chosen for the user and why (the look, coefficients)
    std::vector<std::string> notes;     // what reading the files found (a level set, a grid without density)
    std::vector<std::string> warnings;  // voxels that are not a density, settings that draw nothing
    std::optional<Box> densityBox;      // the union of the volumes' density boxes; none without density
    std::optional<ChosenCoefficients> chosenCoefficients;  // the first volume's, where chosen from it
    std::shared_ptr<SceneStorage> storage;

    const Volume* volume() const { return storage && !storage->volumes.empty() ? &storage->volumes.front() : nullptr; }
};

// Loads what `desc` names and plans its frame. Throws IoError for files that cannot be read (naming the
// scene's entry), UsageError for settings brume does not compute, ValueError for a frame that can only be
// the background (naming the data's range; a warning instead for a frame of a sequence).
Scene loadScene(const SceneDesc& desc, const LoadOptions& options);

struct FrameRequest {
    std::optional<Camera> camera;  // default: the scene's, and its keyed motion (options.cameraAt)
    RenderOptions options;         // threads, progress, a tile of rows, a sparse sample of the pixels
};

// The frame on the CPU, with the EXR header's record of how it was made (stampFrame).
Image renderFrame(const Scene& scene, const FrameRequest& request, RenderStats& stats);

// The header a frame carries: its counters (brume/stats/..., which brume merge sums), brume's version, the
// command (or call) that made it, the plan's lines and the camera (as text and as Nuke's worldToCamera).
void stampFrame(Image& img, const Camera& camera, const std::string& command, const RenderPlan& plan, const RenderStats& stats);

// The cheapest setting of the frontier whose RMSE, estimated on a sparse sample of the frame's own pixels
// (about 1024) against the exact reference, is at most `target`, in this process on the loaded scene; its
// plan replaces the scene's. Returns the line that says what was chosen, measured and predicted.
std::string chooseSetting(Scene& scene, double target, const FrameRequest& request);

} // namespace brume
