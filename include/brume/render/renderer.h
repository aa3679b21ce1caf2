// Renders a frame: one ray per pixel centre, tiles in parallel; the image depends on nothing but the scene.
#pragma once
#include "brume/io/image.h"
#include "brume/render/integrator.h"
#include "brume/render/iso.h"
#include "brume/render/layered.h"
#include "brume/render/medium.h"
#include "brume/render/mip.h"
#include "brume/render/pathtrace.h"
#include "brume/render/preintegrate.h"
#include "brume/render/slices.h"
#include "brume/scene/camera.h"
#include "brume/scene/scene.h"
#include "brume/volume/volume.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace brume {

struct RenderOptions {
    int threads = 0;        // 0: all cores
    bool progress = false;  // draw a progress bar (only on a terminal)
    // k > 1: only the pixels (x, y) with x % k == k / 2 and y % k == k / 2 are rendered (the others stay 0):
    // a sparse sample of the frame's own pixels, for estimating its error and time (--error).
    int pixelStep = 1;
    // Motion blur (RenderPlan::motionBlur): the camera at a time within the shutter, in frames from this
    // frame (a keyframed camera's path); empty: the camera does not move.
    std::function<Camera(double)> cameraAt = nullptr;
    // Rows [rowBegin, rowEnd) only (a tile of the frame, `brume render --tile`): the image holds those rows
    // as a part of the frame (Image::originY); rowEnd < 0: every row. A pixel does not depend on which
    // rows are rendered with it.
    int rowBegin = 0, rowEnd = -1;
    // [first, last) rows of a frame `height` rows high that are rendered.
    std::pair<int, int> rows(int height) const { return {std::max(0, rowBegin), rowEnd < 0 ? height : std::min(rowEnd, height)}; }
};

// The rows of tile `index` of `count` of a frame `height` rows high: bands of equal height (to a row).
inline std::pair<int, int> tileRows(int index, int count, int height)
{
    return {int(int64_t(index) * height / count), int(int64_t(index + 1) * height / count)};
}
// The rows [y0, y1) of a whole frame, as a part of it.
Image cropRows(const Image& frame, int y0, int y1);

// One volume of a scene, loaded: its density grid and the further grids its medium names (each with its
// own tree and transform), which outlive the plan.
struct SceneVolume {
    const Volume* density = nullptr;
    MediumDesc medium;
    std::map<std::string, const Volume*> grids;  // the grid of each kind of gridMediumKinds() the medium names, by kind
    const ColorGrid* color = nullptr;     // medium.colorGrid
    const VelocityGrid* velocity = nullptr;  // medium.velocityGrid (used with LoadedScene::motionBlur)
};

// What makePlan takes: the scene with every grid loaded.
struct LoadedScene {
    std::vector<SceneVolume> volumes;
    std::vector<LightDesc> lights;
    IntegratorDesc integrator;
    std::optional<SlicePlaneDesc> slicePlane;
    std::shared_ptr<const Surfaces> surfaces;  // the scene's meshes and ground, built (none: no surfaces)
    std::optional<MotionBlurDesc> motionBlur;
    // One density volume, its medium and lights: what tests and tools build most.
    static LoadedScene single(const Volume* vol, const MediumDesc& medium, const std::vector<LightDesc>& lights,
                              const IntegratorDesc& integ);
};

// How the camera rays are integrated.
enum class RayKernel {
    Background,  // nothing absorbs or emits: every ray sees the background
    ClosedForm,  // one layer, proportional: the closed-form kernels (integrator.h), specialised per effect
    Layered,     // any layers and providers: the layered exact integrator (layered.h)
    March,       // one layer, proportional, emission and absorption only: the classic march (integrator.h)
    LayeredMarch, // the march through any layers and providers, with single scattering (layered.h)
    Projection,  // maximum, minimum or average along each ray of one grid, exact (mip.h)
    PreIntegrated, // one layer, fixed segments read from a pre-integration table (preintegrate.h)
    Slices,      // object order: view-aligned slices composited back to front (slices.h)
    MotionMarch, // motion blur from velocity grids: the march with every layer read at its moved point (motion.h)
    Isosurface   // one grid's isosurfaces, exact crossings, shaded (iso.h)
};

// The whole plan of a frame, decided once from the loaded scene: effects that contribute nothing are off
// and cost nothing (the closed-form kernel is compiled without them).
// The transmittance caches a plan's frames have built, kept for its later frames (a turntable, a sequence
// over one volume): a cache depends only on its layer's grid, filter, light direction, stride and build,
// none of which a frame's camera changes. Shared by copies of the plan.
struct ShadowCacheStore;
class Surfaces;

struct RenderPlan {
    IntegratorDesc integrator;
    std::vector<Layer> layers;   // every grid the rays walk, with its provider
    RayKernel kernel = RayKernel::Background;
    bool emission = false;       // some layer emits
    bool scattering = false;     // single scattering: sigma_s > 0 and a light that delivers something
    bool multipleScattering = false;  // bounces > 0, sigma_s > 0 and a light or an environment
    bool colored = false;        // a colour grid multiplies sigma_s
    bool shadowCache = false;    // directional lights read a transmittance cache per absorbing layer
    std::vector<Light> lights;   // the lights that contribute to scattering
    glm::dvec3 environment{0.0}; // radiance seen behind the volume
    std::vector<std::string> explain;  // one line per effect: on or off, and why
    // Why the frame can only be the background although the scene asks for something (a transfer function
    // transparent over the data's values, every isovalue outside them), naming the data's range; empty
    // when something may be drawn. The caller refuses or warns (a frame of a sequence may be blank).
    std::string blank;
    std::vector<std::string> warnings;  // settings that draw nothing while others do (an isovalue outside the data)
    ProjectionMapping projection;      // RayKernel::Projection: which value, and how it becomes a pixel
    DvrShading shading;  // for the layers marked shaded, and the isosurfaces
    std::vector<IsoSurface> isosurfaces;  // RayKernel::Isosurface
    std::optional<SlicePaint> slice;      // a slice plane inside the frame (the layered kernel)
    std::vector<std::shared_ptr<const Volume>> owned;  // grids the plan derived (pre-classification)
    std::shared_ptr<ShadowCacheStore> shadowCaches;     // made by makePlan
    std::shared_ptr<const Surfaces> surfaces;  // meshes: the camera's volume segments end at their first hit
    std::optional<MotionBlurDesc> motionBlur;  // samples spread over the shutter (RenderOptions::cameraAt moves the camera)
    std::vector<const VelocityGrid*> velocities;  // per layer (RayKernel::MotionMarch; null: static)
};

// The parts of a frame's computation beyond one grid's emission and absorption (and directional lights'
// single scattering) that a device may lack: the GPU path refuses the first it does not have, by the name
// a user asks for it with.
enum class PlanPart {
    Isosurfaces, PreIntegration, ObjectOrder, VelocityMotion, MotionBlur, Meshes, MultipleScattering, PointLights,
    SlicePlane, SeveralGrids, Shading, GradientOpacity, ColourGrid
};
struct PlanPartUse {
    PlanPart part;
    const char* name;  // "isosurfaces (--iso)"
};
// What `plan` uses, in the order above.
std::vector<PlanPartUse> planParts(const RenderPlan& plan);

// Throws UsageError for what brume does not compute (a medium's grid that was not loaded, a march with
// multiple scattering).
RenderPlan makePlan(const LoadedScene& scene);
// Every layer's context for the plan's integrator and lights (no transmittance caches: renderFrame adds them).
LayeredContext frameContext(const RenderPlan& plan);

// The coefficients chosen for a volume whose medium gives none (docs/scene-format.md, "Units"): an
// optical depth of kChosenDepth across the volume's box (the mean of its three sides) at the volume's mean
// density; all of it absorption without lights, a share kChosenAlbedo of it scattering with them.
constexpr double kChosenDepth = 5.0, kChosenAlbedo = 0.8;
struct ChosenCoefficients {
    double sigmaT = 0, sigmaA = 0, sigmaS = 0;  // per unit density per world unit
    double meanDensity = 0, extent = 0;         // what they were chosen from
};
ChosenCoefficients chooseCoefficients(const Volume& vol, bool trilinear, bool lit);

// The default look, for a file rendered with no medium, light or scene (docs/cli.md): a key light from the
// upper left of the view, behind the camera, and a sky fill: the sky's light scattered once without
// shadows, which is emission sigma_s * sky per unit density (closed form, one multiply-add per segment).
constexpr double kKeyIntensity = 22.0;
const glm::dvec3 kKeyColor{1.0, 0.96, 0.9}, kSkyFill{0.10, 0.12, 0.16};
LightDesc defaultKeyLight(const Camera& cam);

struct RenderStats {
    uint64_t rays = 0;
    uint64_t cells = 0;    // segments the traversal handed to the integrator (cells and constant runs)
    uint64_t samples = 0;  // density samples of the march integrator
    uint64_t shadowRays = 0;    // during the frame
    uint64_t inscatter = 0;     // points where in-scattered light was evaluated
    uint64_t cacheLookups = 0;  // light transmittances read from a cache
    uint64_t emissionLookups = 0;  // emission and temperature grid values read
    uint64_t colorLookups = 0;     // colour grid values read
    uint64_t inscatterLimited = 0; // in-scattering pieces accepted at the refinement limit
    uint64_t cacheRays = 0;     // shadow rays that built the caches
    double cacheSeconds = 0.0;  // time to build them (included in seconds)
    uint64_t nodes = 0;  // nodes entered by the traversal
    double seconds = 0.0;
    double pixelSeconds = 0.0;  // the part of seconds spent on pixels (not on caches or the image's allocation)
};

Image renderFrame(const Camera& camera, const RenderPlan& plan, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats);
// makePlan, then renderFrame.
Image renderFrame(const Camera& camera, const LoadedScene& scene, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats);

// The frame loop every renderer shares: 16x16 tiles in parallel, one result per pixel from `pixel`, which
// is composited over the environment and the film background. Adds rays, counters and time to stats.
using PixelFn = std::function<RayResult(int x, int y, WalkCounters& counters)>;
Image renderTiles(int width, int height, const glm::dvec3& environment, const FilmDesc& film, const RenderOptions& opts,
                  RenderStats& stats, const PixelFn& pixel);

// integ.spp samples stratified over pixel (x, y), each with its own PCG32 stream keyed by (seed, pixel,
// sample), so the result does not depend on which thread computes it; returns the average of sample().
using SampleFn = std::function<RayResult(const glm::dvec3& o, const glm::dvec3& d, Rng& rng)>;
RayResult stratifiedPixel(const Camera& camera, const IntegratorDesc& integ, int x, int y, const SampleFn& sample);

// The deterministic jitter in [0, 1) used by the march for pixel (x, y).
double pixelJitter(uint64_t seed, int x, int y);

} // namespace brume
