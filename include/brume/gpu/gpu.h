// The optional GPU path: the flat tree's upper levels in storage buffers, its leaves as 9^3 bricks in a 3D
// texture atlas, and a GLSL compute-shader raycaster (src/gpu/raycast.comp) in a headless EGL context
// (docs/gpu.md). Only src/gpu sees OpenGL; without libepoxy at build time every call here throws.
#pragma once
#include "brume/io/image.h"
#include "brume/render/renderer.h"
#include "brume/scene/camera.h"
#include "brume/scene/scene.h"

#include <memory>
#include <string>
#include <vector>

namespace brume {

// One OpenGL device EGL offers, as `brume info --device` lists it.
struct GpuDevice {
    std::string platform;  // "device N" (EGL_EXT_platform_device) or "surfaceless" (Mesa)
    std::string renderer, vendor, version;
    bool software = false;    // llvmpipe and other CPU drivers
    bool usable = false;      // an OpenGL 4.3 core context could be made
    std::string problem;      // why not, when not usable
    int max3DTexture = 0;
    double memoryBytes = 0;   // what the driver reports free, or 0 where it reports nothing
};
// Every device found, hardware first; an empty list when EGL finds none.
std::vector<GpuDevice> listGpuDevices();
// Whether this build has the GPU path at all.
bool gpuBuilt();

// How leaf values are stored and read.
enum class GpuFormat { R32F, R16F };
enum class GpuFetch {
    Exact,     // eight texelFetch reads per point and the interpolation in the shader, in float
    Hardware   // the texture unit's trilinear filter (on NVIDIA with 8-bit weights: docs/gpu.md)
};
struct GpuOptions {
    GpuFormat format = GpuFormat::R32F;
    GpuFetch fetch = GpuFetch::Exact;
    int device = -1;  // an index into listGpuDevices(); -1: the first usable one
};

// What the GPU computes for a plan, one --explain line each; throws UsageError naming what it does not
// render (lights, several grids, projections, isosurfaces, ...), so a frame is never silently different.
std::vector<std::string> gpuExplain(const RenderPlan& plan, const GpuOptions& opts);

// A context, the uploaded volume and the compiled raycaster for one plan; render() as many frames as
// wanted (cameras may change, the volume and the medium may not).
class GpuRenderer {
public:
    // Makes the context, checks the plan (gpuExplain), uploads and compiles. Throws UsageError when no
    // device can be used or the volume does not fit (naming the sizes).
    GpuRenderer(const RenderPlan& plan, const GpuOptions& opts);
    ~GpuRenderer();
    GpuRenderer(const GpuRenderer&) = delete;
    GpuRenderer& operator=(const GpuRenderer&) = delete;

    // One frame; adds rays and time (dispatch to finished, not the readback) to stats.
    Image render(const Camera& camera, const FilmDesc& film, RenderStats& stats);

    struct Facts {
        std::string device;
        double uploadSeconds = 0.0, compileSeconds = 0.0;
        double atlasBytes = 0.0, treeBytes = 0.0;
        int bricks[3] = {0, 0, 0};  // the atlas in bricks per axis
        double lastFrameSeconds = 0.0, lastReadbackSeconds = 0.0;
        double latticeSeconds = 0.0, latticeRays = 0.0;  // lit frames: building the lights' lattices
        int latticeStride = 0;
    };
    const Facts& facts() const;

    // What the shader reads at each voxel (for the layout test): its value, then the plain range of the
    // leaf-, lower- and upper-sized slot holding it (lo, hi each), 7 floats a voxel.
    std::vector<float> probe(const std::vector<Coord>& cells);

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

} // namespace brume
