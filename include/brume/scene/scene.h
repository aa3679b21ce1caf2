// What to render: a scene file's content, with the command line's overrides applied on top.
#pragma once
#include "brume/core/filter.h"
#include "brume/scene/camera.h"
#include "brume/scene/transfer.h"
#include "brume/volume/input.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace brume {

// Blinn-Phong shading of a transfer function's colour (render/shading.h).
struct ShadingDesc {
    bool on = false;
    double ambient = 0.2, diffuse = 0.8, specular = 0.3, shininess = 24.0;
    double gradientScale = 0.0;  // the gradient magnitude shaded fully; 0: a tenth of the largest value per voxel
    bool smoothNormals = true;   // trilinear: central differences interpolated; false: the interpolant's gradient
};

// One isosurface of a volume (render/iso.h).
struct IsoSurface {
    double value = 0.5;
    glm::dvec3 color{0.75, 0.75, 0.75};
    double opacity = 1.0;  // 1: opaque (the ray ends there); below 1, what lies behind shows through
};

struct MediumDesc {
    glm::dvec3 sigmaA{1.0};
    glm::dvec3 sigmaS{0.0};
    double g = 0.0;  // Henyey-Greenstein asymmetry in [-1, 1]
    glm::dvec3 emission{0.0};
    double densityScale = 1.0;
    // Emission from other grids of the same file (then `emission` is their colour, 1 where it is 0, and
    // emission proportional to density is off).
    std::string emissionGrid;     // e = emission * emission_scale * value
    std::string temperatureGrid;  // e = blackbody(value * temperature_scale + temperature_offset) * emission_scale
    double emissionScale = 1.0, temperatureScale = 1.0, temperatureOffset = 0.0;
    std::string colorGrid;  // a vec3 grid whose value multiplies sigma_s (the scattering colour)
    std::string velocityGrid;  // a vec3 grid of velocities (world units per second): motion blur
    // Direct volume rendering: colour and opacity from the grid's value (then sigma_a, sigma_s, emission and
    // density_scale are unused).
    std::optional<TransferFunction> transfer;
    // Pre-classification: the transfer function applied at the voxels and its extinction and associated
    // colour interpolated (default: post-classification, the value interpolated and then classified).
    bool preClassify = false;
    ShadingDesc shading;
    std::optional<GradientOpacity> gradientOpacity;  // multiplies the transfer function's extinction
    std::vector<IsoSurface> isosurfaces;  // surface-shaded display instead of the medium (render/iso.h)
    // False when neither the scene nor the command line gave sigma_a, sigma_s, emission or density_scale:
    // the renderer then chooses the coefficients from the volume (see chooseCoefficients).
    bool coefficientsGiven = false;
};

struct LightDesc {
    enum class Type { Directional, Point, Environment };
    Type type = Type::Directional;
    glm::dvec3 direction{0, 0, -1};  // directional: the way the light travels
    glm::dvec3 position{0.0};        // point
    glm::dvec3 color{1.0};
    double intensity = 1.0;
};

// How a mesh's surface looks (render/surfaces.h, docs/scene-format.md "meshes"): Lambertian `color` plus a
// normalised Blinn-Phong lobe of weight `specular` and exponent `shininess`; a holdout hides what lies
// behind it and adds neither colour nor alpha (a matte), yet still casts shadows.
struct SurfaceMaterial {
    glm::dvec3 color{0.8};
    double specular = 0.0;
    double shininess = 32.0;
    bool holdout = false;
};

// A triangle mesh in the scene (OBJ, PLY, STL, OFF, glTF: whatever the converter's assimp reader takes),
// placed by scale, then rotation about x, y and z in that order (degrees), then translation.
struct MeshDesc {
    std::string file;  // resolved against the scene file's folder
    glm::dvec3 scale{1.0}, rotateDeg{0.0}, translate{0.0};
    SurfaceMaterial material;
    bool flat = false;  // facet normals (default: vertex normals averaged over the faces around each vertex)
};

// A ground plane y = height (the scene's up is +y) under everything: a square 100 times the scene's size.
struct GroundDesc {
    std::optional<double> height;  // default: the bottom of the volumes' and meshes' box
    SurfaceMaterial material;
};

// Motion blur (render/motion.h): every pixel averages `samples` times spread over the shutter, in frames
// relative to the frame (open -0.25, close 0.25: a 180 degree shutter centred on the frame); a volume with
// a velocity grid is sampled at x - v(x) t / fps (t in frames, v in world units per second), and a
// keyframed camera moves over the shutter.
struct MotionBlurDesc {
    double open = -0.25, close = 0.25;
    double fps = 24.0;
    int samples = 16;
};

struct VolumeDesc {
    std::string file;  // resolved against the scene file's folder
    std::string grid;  // empty: the first float grid
    InputOptions read; // how the file is read (formats other than .vdb, point grids)
    MediumDesc medium;
};

// A keyframe of an animated camera (camera.keys): where it is at one frame.
struct CameraKey {
    double frame = 0.0;
    glm::dvec3 eye{0.0}, lookAt{0.0};
    std::optional<glm::dvec3> up;
    std::optional<double> fovDeg;
};

struct CameraDesc {
    CameraType type = CameraType::Perspective;
    std::optional<glm::dvec3> eye, lookAt;
    // Given: the view's up. None: +y, or +z where the framed view sees a thin volume face on (frameBox).
    std::optional<glm::dvec3> up;
    double fovDeg = 40.0;
    std::optional<double> orthoWidth;
    int width = 1280, height = 720;  // the image, in pixels (the scene file's film.width and film.height)
    std::vector<CameraKey> keys;     // frames strictly increasing; empty: a fixed camera

    // The camera at `frame`: eye, look-at, up and field of view interpolated linearly between the keys
    // around it (up renormalised), held at the first and last key outside them. Without keys, itself.
    CameraDesc atFrame(double frame) const;
    // The same pose alone (keys not empty), without copying the keys: what motion blur asks per sample.
    CameraKey poseAt(double frame) const;
};

// exact: closed form per cell or piece; march: fixed steps; preintegrated: fixed segments read from a
// pre-integration table (render/preintegrate.h); slices: the march's samples in object order, view-aligned
// planes composited back to front (render/slices.h).
enum class IntegratorType { Exact, March, PreIntegrated, Slices };

// How samples along a ray make a pixel, VTK's blend modes: the emission-absorption integral (composite),
// or the largest, smallest or average value (render/mip.h).
enum class Blend { Composite, Maximum, Minimum, Average };

// How a transmittance cache is built (render/shadow_cache.h): a sweep along the light (default) or an exact
// ray from every lattice point.
enum class CacheBuild { Sweep, Rays };

struct IntegratorDesc {
    IntegratorType type = IntegratorType::Exact;
    Filter filter = Filter::Trilinear;
    double step = 1.0;  // voxels: the march's step, the pre-integrated segment, the slices' spacing
    int tableSize = 256; // pre-integration table entries per axis
    uint64_t seed = 0;
    double threshold = 1e-6;  // stop once transmittance is below this, in every channel
    bool shadowCache = false;  // directional lights read a precomputed transmittance cache
    int shadowCacheStride = 1; // the cache holds every stride-th voxel (1, 2, 4 or 8)
    CacheBuild shadowCacheBuild = CacheBuild::Sweep;
    double shadowStep = 0.0;   // voxels: shadow rays marched at this step (0: exact shadow rays)
    int bounces = 0;           // multiple scattering: scattering events per path (0: none)
    int spp = 1;               // samples per pixel of the random walks
    bool globalMajorant = false;  // an ablation: the random walks' free paths against one majorant for the
                                  // whole grid (its largest value, its whole box) instead of the tree's
    Blend blend = Blend::Composite;
    bool backToFront = false;  // composite from the far end (the lecture's other order); the same image
};

// Where the image goes and what lies behind everything; its size is the camera's (CameraDesc), stored once.
struct FilmDesc {
    std::string output;
    glm::dvec4 background{0.0};  // straight (not premultiplied) colour and alpha
    // Extra EXR layers (render/aov.h, docs/production.md): beauty, alpha, depth, transmittance, emission,
    // direct, indirect, albedo, normal, position, samples.
    std::vector<std::string> aovs;
};

// A slice plane drawn inside a render (as ParaView's slice): the first volume's value on the plane, through
// its transfer function's colour or a grey ramp over its values, composited where each ray crosses it.
struct SlicePlaneDesc {
    glm::dvec3 point{0.0}, normal{0, 0, 1};
    double opacity = 1.0;
};

struct SceneDesc {
    CameraDesc camera;
    FilmDesc film;
    std::vector<VolumeDesc> volumes;
    std::vector<LightDesc> lights;
    IntegratorDesc integrator;
    std::optional<SlicePlaneDesc> slicePlane;
    std::vector<MeshDesc> meshes;
    std::optional<GroundDesc> ground;
    std::optional<MotionBlurDesc> motionBlur;
};

// The AOV layer names --aov and film.aovs take, and whether `name` is one.
constexpr const char* kAovNames = "beauty, alpha, depth, transmittance, emission, direct, indirect, albedo, normal, position, samples";
bool knownAov(const std::string& name);

// Parses a JSON scene file. Unknown keys, wrong types and out-of-range values throw IoError naming the file
// and the key (for example "scene.json: camera.fov_deg: expected a number").
SceneDesc parseSceneFile(const std::string& path);
SceneDesc parseSceneText(const std::string& text, const std::string& pathForMessages);

// Checks values that the command line can also set; throws ValueError naming the value.
void validateScene(const SceneDesc& scene);

} // namespace brume
