#include "brume/gpu/gpu.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/io/image.h"
#include "brume/render/motion.h"
#include "brume/render/renderer.h"
#include "brume/scene/scene.h"
#include "brume/volume/volume.h"
#include "brume/convert/convert.h"
#include "commands.h"
#include "input_options.h"
#include "render_json.h"
#include "frontier.h"
#include "cli.h"
#include "frames.h"
#include "scene_meshes.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <cstdlib>
#include <filesystem>
#include <deque>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace brume {

namespace {

const char* kRenderAbout =
    "Renders FILE with a camera that frames it, or the scene described by SCENE.json; options given here\n"
    "override the scene file. FILE is a .vdb file (its first float grid, or --grid NAME; other scalar\n"
    "grids and point grids are read as density) or anything brume convert reads (NanoVDB, NIfTI, NRRD,\n"
    "MRC/CCP4, raw arrays, meshes), converted in memory with the placement convert gives it. .exr is\n"
    "linear RGBA float (premultiplied alpha), .png is 8-bit sRGB with straight alpha. Options take their\n"
    "value as the next argument or after '=' (--res=640x360).\n";

glm::dvec3 toVec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Every volume of the scene, or a usage error when it has none.
std::vector<VolumeDesc>& volumesFor(SceneDesc& s, const char* option)
{
    if (s.volumes.empty()) throw UsageError(std::string("render: the scene has no volume for ") + option);
    return s.volumes;
}

// A colour coefficient of every volume's medium: given, so none is chosen from the volume.
void setCoefficient(SceneDesc& s, const char* option, const std::string& text, glm::dvec3 MediumDesc::*field)
{
    const glm::dvec3 value = toVec(parseColor(text, option));
    for (VolumeDesc& d : volumesFor(s, option)) {
        d.medium.*field = value;
        d.medium.coefficientsGiven = true;
    }
}

void replaceLights(SceneDesc& s, bool environment)
{
    std::vector<LightDesc> kept;
    for (const LightDesc& l : s.lights)
        if ((l.type == LightDesc::Type::Environment) != environment) kept.push_back(l);
    s.lights = kept;
}

// One option that sets part of the scene: declared once, with its name, value, help, default and what it
// sets (applied over the scene file's values, after a --quality preset).
struct SceneOption {
    const char* names;  // CLI11 names: "-o,--output"
    const char* value;  // shown in --help
    const char* group;
    const char* help;
    const char* def;    // shown in --help; empty: none
    bool repeatable;    // every value is applied; otherwise the last
    void (*apply)(const std::vector<std::string>& values, SceneDesc& s);
};

const char* kOutput = "Output and volume";
const char* kCamera = "Camera (default: perspective on +z of the volume's centre, looking at it, whole volume in view; a volume thin along x or y is seen face on)";
const char* kMedium = "Medium (applied to every volume of a scene)";
const char* kLights = "Lights (given here, they replace the scene file's lights of that kind)";
const char* kIntegration = "Integration";
const char* kTransfer = "Transfer function (direct volume rendering: colour and opacity from the value)";

const SceneOption kSceneOptions[] = {
    {"-o,--output", "FILE", kOutput, "image to write (.exr or .png); required unless the scene names one", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.film.output = v.back(); }},
    {"--grid", "NAME|#I", kOutput, "grid to render: by name (the first of that name), or #I the I-th grid of the file as brume info numbers them", "the first float grid", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { for (VolumeDesc& d : volumesFor(s, "--grid")) d.grid = v.back(); }},
    {"--velocity", "NAME", kOutput, "vec3 grid of velocities (world units per second) that moves the volume under --motion-blur", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { for (VolumeDesc& d : volumesFor(s, "--velocity")) d.medium.velocityGrid = v.back(); }},
    {"--res", "WxH", kOutput, "image size in pixels", "1280x720", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         auto r = parseResolution(v.back(), "--res");
         s.camera.width = r[0];
         s.camera.height = r[1];
     }},
    {"--background", "R,G,B,A", kOutput, "colour behind the volume, straight alpha", "0,0,0,0", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         auto b = parseList(v.back(), "--background");
         if (b.size() != 4) throw UsageError("--background: expected R,G,B,A");
         s.film.background = {b[0], b[1], b[2], b[3]};
     }},
    {"--aov", "LAYER,...", kOutput,
     "extra EXR layers (docs/production.md): depth (depth.Z: along the view to where the transmittance falls to 1/2, "
     "or the first surface; infinite where neither), normal (N.X/Y/Z at the first surface), position (P.X/Y/Z at the "
     "depth point), transmittance, emission, direct (light scattered or reflected once), indirect (the random walks' "
     "further bounces), albedo (.R/G/B each), samples (samples.Y: segments and samples per pixel); beauty and alpha "
     "are the main R, G, B, A", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         s.film.aovs.clear();
         std::stringstream ss(v.back());
         for (std::string a; std::getline(ss, a, ',');) s.film.aovs.push_back(a);
     }},
    {"--camera", "persp|ortho", kCamera, "projection", "persp", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& c = v.back();
         if (c == "persp" || c == "perspective") s.camera.type = CameraType::Perspective;
         else if (c == "ortho" || c == "orthographic") s.camera.type = CameraType::Orthographic;
         else throw UsageError("--camera: expected persp or ortho, got '" + c + "'");
     }},
    {"--eye", "X,Y,Z", kCamera, "camera position (world units)", "framed", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.camera.eye = toVec(parseVec3(v.back(), "--eye")); }},
    {"--look-at", "X,Y,Z", kCamera, "point the camera looks at", "the volume's centre", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.camera.lookAt = toVec(parseVec3(v.back(), "--look-at")); }},
    {"--up", "X,Y,Z", kCamera, "up direction", "0,1,0 (0,0,1 where a volume thin along x or y is seen face on)", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.camera.up = toVec(parseVec3(v.back(), "--up")); }},
    {"--fov", "DEG", kCamera, "horizontal field of view, perspective", "40", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.camera.fovDeg = parseNumber(v.back(), "--fov"); }},
    {"--ortho-width", "W", kCamera, "horizontal extent of the view in world units, orthographic", "framed", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.camera.orthoWidth = parseNumber(v.back(), "--ortho-width"); }},
    {"--sigma-a", "R,G,B", kMedium, "absorption per unit density per world unit; one number means grey", "chosen from the volume", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { setCoefficient(s, "--sigma-a", v.back(), &MediumDesc::sigmaA); }},
    {"--emission", "R,G,B", kMedium, "emitted radiance per unit density per world unit", "0", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { setCoefficient(s, "--emission", v.back(), &MediumDesc::emission); }},
    {"--density-scale", "S", kMedium, "multiplies the grid's values", "1", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const double scale = parseNumber(v.back(), "--density-scale");
         for (VolumeDesc& d : volumesFor(s, "--density-scale")) {
             d.medium.densityScale = scale;
             d.medium.coefficientsGiven = true;
         }
     }},
    {"--sigma-s", "R,G,B", kMedium, "scattering per unit density per world unit", "chosen from the volume", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { setCoefficient(s, "--sigma-s", v.back(), &MediumDesc::sigmaS); }},
    {"--g", "G", kMedium, "Henyey-Greenstein asymmetry in [-1, 1] (0: isotropic)", "0", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         for (VolumeDesc& d : volumesFor(s, "--g")) d.medium.g = parseNumber(v.back(), "--g");
     }},
    {"--light", "DX,DY,DZ[,R,G,B]", kLights, "a directional light travelling along D with irradiance R,G,B (default 1); repeatable", "", true,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         replaceLights(s, false);
         for (const std::string& text : v) {
             auto n = parseList(text, "--light");
             if (n.size() != 3 && n.size() != 6) throw UsageError("--light: expected DX,DY,DZ or DX,DY,DZ,R,G,B, got '" + text + "'");
             LightDesc l;
             l.direction = {n[0], n[1], n[2]};
             if (n.size() == 6) l.color = {n[3], n[4], n[5]};
             s.lights.push_back(l);
         }
     }},
    {"--env", "R,G,B", kLights, "a constant environment of radiance R,G,B, seen behind the volume", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         replaceLights(s, true);
         LightDesc l;
         l.type = LightDesc::Type::Environment;
         l.color = toVec(parseColor(v.back(), "--env"));
         s.lights.push_back(l);
     }},
    {"--tf", "SPEC|FILE.json", kTransfer,
     "colour and opacity over the value, piecewise linear: \"v:r,g,b,a;v:r,g,b,a;...\" (a point may be v:a, white), a "
     "3D Slicer preset (CT-AAA, CT-Bone, CT-Soft-Tissue, MR-Angio, MR-Default), a colormap (gray, viridis, magma, "
     "inferno, plasma, cividis: across --tf-range, extinction rising to 0.5 per world unit) or a JSON file {\"unit_distance\": d0, \"points\": [[v, r, g, b, a], ...]}; opacity is extinction per world unit "
     "unless a unit distance is given (docs/transfer-functions.md)", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& t = v.back();
         const bool file = t.size() > 5 && t.compare(t.size() - 5, 5, ".json") == 0;
         TransferFunction tf;
         try {
             tf = file ? readTransferFunctionFile(t) : parseTransferFunction(t, "--tf");
         } catch (const ValueError& e) {
             throw UsageError(e.what());
         }
         for (VolumeDesc& d : volumesFor(s, "--tf")) {
             d.medium.transfer = tf;
             d.medium.coefficientsGiven = true;
         }
     }},
    {"--classify", "post|pre", kTransfer,
     "post: interpolate the value, then apply --tf; pre: apply --tf at the voxels and interpolate extinction and "
     "associated colour (docs/transfer-functions.md)", "post", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& c = v.back();
         if (c != "pre" && c != "post") throw UsageError("--classify: expected post or pre, got '" + c + "'");
         for (VolumeDesc& d : volumesFor(s, "--classify")) d.medium.preClassify = c == "pre";
     }},
    {"--shade", "on|off", kTransfer,
     "on: Blinn-Phong shading of --tf's colour with the scene's lights (a headlight where there are none), the "
     "field's gradient as the normal, blended in by its magnitude (docs/transfer-functions.md)", "off", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& o = v.back();
         if (o != "on" && o != "off") throw UsageError("--shade: expected on or off, got '" + o + "'");
         for (VolumeDesc& d : volumesFor(s, "--shade")) d.medium.shading.on = o == "on";
     }},
    {"--shade-factors", "KA,KD,KS,N", kTransfer, "ambient, diffuse and specular factors and the shininess", "0.2,0.8,0.3,24", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const auto f = parseList(v.back(), "--shade-factors");
         if (f.size() != 4 || f[0] < 0 || f[1] < 0 || f[2] < 0 || f[3] < 0)
             throw UsageError("--shade-factors: expected four numbers KA,KD,KS,N, none negative, got '" + v.back() + "'");
         for (VolumeDesc& d : volumesFor(s, "--shade-factors")) {
             ShadingDesc& sh = d.medium.shading;
             sh.on = true;
             sh.ambient = f[0];
             sh.diffuse = f[1];
             sh.specular = f[2];
             sh.shininess = f[3];
         }
     }},
    {"--shade-normals", "smooth|exact", kTransfer,
     "trilinear normals: smooth (central differences at the voxels, interpolated, as VTK) or exact (the interpolant's "
     "own gradient, which jumps across cell faces)", "smooth", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& n = v.back();
         if (n != "smooth" && n != "exact") throw UsageError("--shade-normals: expected smooth or exact, got '" + n + "'");
         for (VolumeDesc& d : volumesFor(s, "--shade-normals")) {
             d.medium.shading.on = true;
             d.medium.shading.smoothNormals = n == "smooth";
         }
     }},
    {"--shade-gradient", "G", kTransfer, "the gradient magnitude (value per world unit) shaded fully; weaker gradients are blended "
     "towards the unshaded colour", "a tenth of the largest value per voxel", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const double g = parseNumber(v.back(), "--shade-gradient");
         if (!(g > 0)) throw UsageError("--shade-gradient: expected a positive number, got '" + v.back() + "'");
         for (VolumeDesc& d : volumesFor(s, "--shade-gradient")) {
             d.medium.shading.on = true;
             d.medium.shading.gradientScale = g;
         }
     }},
    {"--iso", "V[,V...]", kTransfer,
     "isosurfaces at the values V (positive, increasing): each ray's crossings of the reconstructed field, exact "
     "(the cubic's roots in trilinear cells, voxel faces with nearest), shaded with the scene's lights or a headlight "
     "(docs/isosurfaces-and-slices.md)", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const auto vals = parseList(v.back(), "--iso");
         for (VolumeDesc& d : volumesFor(s, "--iso")) {
             d.medium.isosurfaces.clear();
             for (double x : vals) {
                 IsoSurface iso;
                 iso.value = x;
                 d.medium.isosurfaces.push_back(iso);
             }
             d.medium.coefficientsGiven = true;
         }
     }},
    {"--iso-color", "R,G,B[;R,G,B...]", kTransfer, "the isosurfaces' colours, one for all or one per value", "0.75,0.75,0.75", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         std::vector<glm::dvec3> colours;
         std::stringstream ss(v.back());
         for (std::string item; std::getline(ss, item, ';');) {
             const auto c = parseList(item, "--iso-color");
             if (c.size() != 3 || c[0] < 0 || c[1] < 0 || c[2] < 0)
                 throw UsageError("--iso-color: expected R,G,B (not negative), got '" + item + "'");
             colours.push_back({c[0], c[1], c[2]});
         }
         for (VolumeDesc& d : volumesFor(s, "--iso-color")) {
             if (d.medium.isosurfaces.empty()) throw UsageError("--iso-color: give --iso first");
             if (colours.size() != 1 && colours.size() != d.medium.isosurfaces.size())
                 throw UsageError("--iso-color: one colour, or one per --iso value");
             for (size_t k = 0; k < d.medium.isosurfaces.size(); ++k) d.medium.isosurfaces[k].color = colours[colours.size() == 1 ? 0 : k];
         }
     }},
    {"--iso-opacity", "A[,A...]", kTransfer, "the isosurfaces' opacities in (0, 1], one for all or one per value", "1", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const auto a = parseList(v.back(), "--iso-opacity");
         for (VolumeDesc& d : volumesFor(s, "--iso-opacity")) {
             if (d.medium.isosurfaces.empty()) throw UsageError("--iso-opacity: give --iso first");
             if (a.size() != 1 && a.size() != d.medium.isosurfaces.size())
                 throw UsageError("--iso-opacity: one opacity, or one per --iso value");
             for (size_t k = 0; k < d.medium.isosurfaces.size(); ++k) d.medium.isosurfaces[k].opacity = a[a.size() == 1 ? 0 : k];
         }
     }},
    {"--slice-plane", "PX,PY,PZ,NX,NY,NZ", kTransfer,
     "a slice plane drawn inside the render (as ParaView's slice): the first volume's value on the plane through P "
     "with normal N, coloured by --tf's colour or a grey ramp over the values, composited where each ray crosses it "
     "(exact integrator)", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const auto p = parseList(v.back(), "--slice-plane");
         if (p.size() != 6) throw UsageError("--slice-plane: expected PX,PY,PZ,NX,NY,NZ, got '" + v.back() + "'");
         SlicePlaneDesc sp = s.slicePlane.value_or(SlicePlaneDesc{});
         sp.point = {p[0], p[1], p[2]};
         sp.normal = {p[3], p[4], p[5]};
         s.slicePlane = sp;
     }},
    {"--slice-opacity", "A", kTransfer, "the slice plane's opacity in (0, 1]", "1", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         if (!s.slicePlane) throw UsageError("--slice-opacity: give --slice-plane first");
         s.slicePlane->opacity = parseNumber(v.back(), "--slice-opacity");
     }},
    {"--tf-gradient", "G:A;G:A;...", kTransfer,
     "VTK's gradient opacity: a factor A in [0, 1] over the gradient magnitude G (value per world unit), piecewise "
     "linear, multiplying --tf's extinction at each sample (march or slices)", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         GradientOpacity go;
         try {
             go = parseGradientOpacity(v.back(), "--tf-gradient");
         } catch (const ValueError& e) {
             throw UsageError(e.what());
         }
         for (VolumeDesc& d : volumesFor(s, "--tf-gradient")) d.medium.gradientOpacity = go;
     }},
    {"--tf-range", "LO,HI", kTransfer, "the values a colormap spans (its 0..1)", "the data's value range", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const auto r = parseList(v.back(), "--tf-range");
         if (r.size() != 2 || !(r[1] > r[0])) throw UsageError("--tf-range: expected LO,HI with LO < HI, got '" + v.back() + "'");
         for (VolumeDesc& d : volumesFor(s, "--tf-range")) {
             if (!d.medium.transfer || !d.medium.transfer->relative)
                 throw UsageError("--tf-range: applies to a colormap (--tf gray, viridis, magma, inferno, plasma or cividis)");
             d.medium.transfer->rangeGiven = true;
             d.medium.transfer->rangeLo = r[0];
             d.medium.transfer->rangeHi = r[1];
         }
     }},
    {"--tf-unit-distance", "D", kTransfer,
     "opacity is per distance D (world units), as VTK's ScalarOpacityUnitDistance: extinction -ln(1 - a) / D, so a step "
     "of length d has opacity 1 - (1 - a)^(d / D)", "0: opacity is extinction", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const double d0 = parseNumber(v.back(), "--tf-unit-distance");
         for (VolumeDesc& d : volumesFor(s, "--tf-unit-distance")) {
             if (!d.medium.transfer) throw UsageError("--tf-unit-distance: no transfer function (give --tf)");
             d.medium.transfer->unitDistance = d0;
             try {
                 validateTransferFunction(*d.medium.transfer, "--tf-unit-distance");
             } catch (const ValueError& e) {
                 throw UsageError(e.what());
             }
         }
     }},
    {"--blend", "composite|max|min|average", kIntegration,
     "composite: the emission-absorption integral; max: maximum intensity projection, the largest value along each ray; "
     "min: the smallest, average: the mean value of the data each ray crosses (all exact; through --tf if given, else "
     "grey)", "composite", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& b = v.back();
         if (b == "composite") s.integrator.blend = Blend::Composite;
         else if (b == "max") s.integrator.blend = Blend::Maximum;
         else if (b == "min") s.integrator.blend = Blend::Minimum;
         else if (b == "average") s.integrator.blend = Blend::Average;
         else throw UsageError("--blend: expected composite, max, min or average, got '" + b + "'");
     }},
    {"--order", "front-to-back|back-to-front", kIntegration,
     "compositing order: front to back (with early termination) or back to front (every piece, from the far end); "
     "the same image to rounding", "front-to-back", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& o = v.back();
         if (o == "front-to-back") s.integrator.backToFront = false;
         else if (o == "back-to-front") s.integrator.backToFront = true;
         else throw UsageError("--order: expected front-to-back or back-to-front, got '" + o + "'");
     }},
    {"--integrator", "exact|march|preintegrated|slices", kIntegration,
     "exact: closed form per cell along a hierarchical DDA; march: fixed steps with a jittered start; preintegrated: "
     "segments of --step voxels read from a pre-integration table (one volume, no lights); slices: the march's "
     "samples in object order, view-aligned planes composited back to front (no lights)", "exact", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& t = v.back();
         if (t == "exact") s.integrator.type = IntegratorType::Exact;
         else if (t == "march") s.integrator.type = IntegratorType::March;
         else if (t == "preintegrated") s.integrator.type = IntegratorType::PreIntegrated;
         else if (t == "slices") s.integrator.type = IntegratorType::Slices;
         else throw UsageError("--integrator: expected exact, march, preintegrated or slices, got '" + t + "'");
     }},
    {"--filter", "nearest|trilinear", kIntegration, "density reconstruction", "trilinear", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& f = v.back();
         if (f == "nearest") s.integrator.filter = Filter::Nearest;
         else if (f == "trilinear") s.integrator.filter = Filter::Trilinear;
         else throw UsageError("--filter: expected nearest or trilinear, got '" + f + "'");
     }},
    {"--step", "S", kIntegration, "march step, pre-integrated segment or slice spacing, in voxels", "1", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.step = parseNumber(v.back(), "--step"); }},
    {"--table-size", "N", kIntegration, "pre-integration table entries per axis (2 to 4096)", "256", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.tableSize = int(parseInteger(v.back(), "--table-size", 2, 4096)); }},
    {"--bounces", "N", kIntegration, "multiple scattering: scattering events per path (0: none)", "0", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.bounces = int(parseInteger(v.back(), "--bounces", 0, 1000)); }},
    {"--majorant", "tree|global", kIntegration,
     "random walks: free paths against the tree's per-node majorants (empty space skipped) or, as an ablation, one "
     "majorant for the whole grid (its largest value over its whole box)",
     "tree", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& m = v.back();
         if (m != "tree" && m != "global") throw UsageError("--majorant: expected tree or global, got '" + m + "'");
         s.integrator.globalMajorant = m == "global";
     }},
    {"--spp", "N", kIntegration, "samples per pixel of the random walks, stratified", "1", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.spp = int(parseInteger(v.back(), "--spp", 1, 1 << 20)); }},
    {"--motion-blur", "OPEN,CLOSE", kIntegration,
     "motion blur over the shutter from OPEN to CLOSE frames around the frame (-0.25,0.25: 180 degrees): velocity grids "
     "(--velocity) move the volume, a keyframed camera moves along its keys", "", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         auto b = parseList(v.back(), "--motion-blur");
         if (b.size() != 2) throw UsageError("--motion-blur: expected OPEN,CLOSE in frames");
         MotionBlurDesc& mb = s.motionBlur ? *s.motionBlur : s.motionBlur.emplace();  // over the scene's fps and samples
         mb.open = b[0];
         mb.close = b[1];
     }},
    {"--motion-samples", "N", kIntegration, "times per pixel spread over the shutter (with --motion-blur)", "16", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         if (!s.motionBlur) throw UsageError("--motion-samples goes with --motion-blur (or a scene's motion_blur)");
         s.motionBlur->samples = int(parseInteger(v.back(), "--motion-samples", 1, 4096));
     }},
    {"--fps", "F", kIntegration, "frames per second: velocities are per second, the shutter in frames (with --motion-blur)", "24", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         if (!s.motionBlur) throw UsageError("--fps goes with --motion-blur (or a scene's motion_blur)");
         s.motionBlur->fps = parseNumber(v.back(), "--fps");
     }},
    {"--shadow-cache-stride", "S", kIntegration,
     "the transmittance cache holds every S-th voxel (1, 2, 4 or 8), S^3 times cheaper to build, interpolated between (implies --shadow-cache)",
     "1", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         long st = parseInteger(v.back(), "--shadow-cache-stride", 1, 8);
         if (8 % st) throw UsageError("--shadow-cache-stride: expected 1, 2, 4 or 8, got " + std::to_string(st));
         s.integrator.shadowCache = true;
         s.integrator.shadowCacheStride = int(st);
     }},
    {"--shadow-cache-build", "sweep|rays", kIntegration,
     "how the transmittance cache is built: sweep (each point from its upstream neighbours along the light, one short "
     "exact piece each) or rays (an exact shadow ray from every point, slower, exact to float storage) (implies "
     "--shadow-cache)",
     "sweep", false,
     [](const std::vector<std::string>& v, SceneDesc& s) {
         const std::string& b = v.back();
         if (b != "sweep" && b != "rays") throw UsageError("--shadow-cache-build: expected sweep or rays, got '" + b + "'");
         s.integrator.shadowCache = true;
         s.integrator.shadowCacheBuild = b == "rays" ? CacheBuild::Rays : CacheBuild::Sweep;
     }},
    {"--shadow-step", "S", kIntegration,
     "march shadow rays at S voxels (jittered) instead of integrating them exactly (faster; interpolation error instead of exact shadow rays)",
     "0: exact", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.shadowStep = parseNumber(v.back(), "--shadow-step"); }},
    {"--threshold", "T", kIntegration, "stop a ray once its transmittance is below T in every channel", "1e-6", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.threshold = parseNumber(v.back(), "--threshold"); }},
    {"--seed", "N", kIntegration, "seed of the march's jitter and the random walks", "0", false,
     [](const std::vector<std::string>& v, SceneDesc& s) { s.integrator.seed = uint64_t(parseInteger(v.back(), "--seed", 0, 9007199254740991L)); }},
};

const SceneOption* findSceneOption(const std::string& name)
{
    for (const SceneOption& o : kSceneOptions) {
        std::string names = o.names;
        size_t at = names.find(name);
        if (at != std::string::npos && (at + name.size() == names.size() || names[at + name.size()] == ',') &&
            (at == 0 || names[at - 1] == ','))
            return &o;
    }
    return nullptr;
}

// What the command line asked for.
struct RenderArgs {
    std::string input;
    InputOptions read;  // how FILE (or every volume of a scene, when given) is read
    bool readGiven = false;
    std::vector<std::pair<const SceneOption*, std::vector<std::string>>> values;  // as given, in declaration order
    std::string quality, error, statsJson;
    std::string device = "cpu", gpuFormat = "r32f", gpuFilter = "exact";
    int turntable = 0;
    std::string frames;  // --frames A-B
    bool resume = false;
    std::string commandLine;  // as given, for the EXR header
    std::string tile;         // --tile I/N
    std::optional<int> onlyFrame;  // --frame F: one frame of the --frames sequence
    std::string sequenceFile;      // --sequence-file: the sequence's first pass, stored
    int tileIndex = 0, tileCount = 0;  // tileCount 0: the whole frame
    // One frame of a sequence (set by renderSequence): the frame number put into the files' patterns, the
    // box the camera frames (the whole sequence's), or where to put this frame's box instead of rendering.
    std::optional<int> frame;
    std::optional<std::pair<glm::dvec3, glm::dvec3>> framing;
    std::optional<std::pair<glm::dvec3, glm::dvec3>>* boundsOut = nullptr;
    // A sequence's medium, where its coefficients are chosen from the volume: chosen once (from the frame
    // with the largest box), then given to every frame.
    std::optional<ChosenCoefficients> chosenIn;
    std::optional<ChosenCoefficients>* chosenOut = nullptr;
    int threads = 0;
    bool quiet = false, explain = false, shadowCache = false, noShadowCache = false, strict = false, dryRun = false, json = false;

    bool given(const char* name) const
    {
        const SceneOption* o = findSceneOption(name);
        for (const auto& [opt, v] : values)
            if (opt == o) return true;
        return false;
    }
    // Sets option o as if it had been given last: the choice of --error.
    void set(const SceneOption* o, const std::string& value)
    {
        for (auto& [opt, v] : values)
            if (opt == o) { v = {value}; return; }
        values.push_back({o, {value}});
    }
};

// Declares every render option on `app`, reading into `ra`.
void declareRenderOptions(CLI::App& app, RenderArgs& ra)
{
    app.add_option("FILE", ra.input, "a volume file or SCENE.json")->required()->type_name("");
    for (const SceneOption& o : kSceneOptions) {
        const SceneOption* opt = &o;
        CLI::Option* added = app.add_option_function<std::vector<std::string>>(
                                   o.names, [&ra, opt](const std::vector<std::string>& v) {
                                       ra.values.push_back({opt, opt->repeatable ? v : std::vector<std::string>{v.back()}});
                                   },
                                   o.help)
                                 ->type_name(o.value)
                                 ->group(o.group)
                                 ->allow_extra_args(false);
        if (*o.def) added->default_str(o.def);
    }
    const char* integration = kIntegration;
    app.add_flag("--shadow-cache", ra.shadowCache, "lights (directional and point) read a per-voxel transmittance cache built once, kept across a turntable's frames")->group(integration);
    app.add_flag("--no-shadow-cache", ra.noShadowCache, "exact shadow rays even where the scene asks for the cache")->group(integration);
    app.add_option("--quality", ra.quality,
                   "draft | preview | final | reference: presets from the measured frontier (docs/accuracy.md); options given "
                   "explicitly override them")
        ->type_name("Q")
        ->group(integration);
    app.add_option("--error", ra.error,
                   "pick the cheapest setting whose RMSE, estimated on a sparse sample of the frame's own pixels against "
                   "the exact reference, is at most E; prints what it chose (docs/cli.md)")
        ->type_name("E")
        ->group(integration);
    addInputOptions(app, ra.read, &ra.readGiven);
    const char* running = "Running";
    app.add_option("--threads", ra.threads, "worker threads (default: all cores); the image is the same for any N")
        ->type_name("N")
        ->check(CLI::Range(1, 1024))
        ->group(running);
    app.add_flag("--strict", ra.strict, "refuse a grid with NaN, infinite or negative voxels (default: render them as 0)")->group(running);
    app.add_flag("--explain", ra.explain, "print what each ray computes (the plan) and why, then render")->group(running);
    app.add_flag("--dry-run", ra.dryRun, "load and plan as for a render, print --explain's lines, render nothing")->group(running);
    app.add_flag("--json", ra.json, "with --explain or --dry-run: print the plan, view, volume and medium as JSON")->group(running);
    app.add_option("--stats-json", ra.statsJson, "also write the plan, counters and times of the frame as JSON to FILE")
        ->type_name("FILE")
        ->group(running);
    app.add_flag("-q,--quiet", ra.quiet, "no progress bar, warnings or summary line")->group(running);
    app.add_option("--frames", ra.frames,
                   "render frames A to B of a sequence: the frame number goes into FILE's (or the scene's volume files') "
                   "and OUT's run of # (zero-padded to its length) or $F / $F4 (padded to 4), OUT without one gets it "
                   "before the extension; an automatic camera frames the whole sequence, and a chosen medium is chosen once for it "
                   "(docs/cli.md)")
        ->type_name("A-B");
    app.add_flag("--resume", ra.resume, "with --frames: skip the frames whose output file exists (outputs are whole or absent)");
    app.add_option("--frame", ra.onlyFrame,
                   "with --frames A-B: render frame F only, framed and with the medium chosen as for the whole sequence "
                   "(a farm's task)")
        ->type_name("F");
    app.add_option("--sequence-file", ra.sequenceFile,
                   "with --frames: read the sequence's first pass (its box, the medium chosen for it) from FILE, or make it "
                   "and write it there when FILE does not exist, so that tasks of one sequence frame it once (docs/farm.md)")
        ->type_name("FILE");
    app.add_option("--tile", ra.tile,
                   "render part I (0 to N-1) of N bands of rows into an EXR holding that data window of the frame; "
                   "brume merge assembles the parts, equal bit for bit to the whole frame (docs/farm.md)")
        ->type_name("I/N");
    app.add_option("--turntable", ra.turntable,
                   "render N frames around the volume (the camera turned about its up axis through the look-at point, "
                   "360/N degrees apart) to OUT with the frame number before the extension, or in place of a run of #")
        ->type_name("N")
        ->check(CLI::Range(1, 100000))
        ->group(running);
    const char* gpu = "GPU";
    app.add_option("--device", ra.device,
                   "cpu | gpu | gpu:N: the GLSL raycaster on the first usable OpenGL 4.3 device EGL finds, or device N of "
                   "brume info --device (docs/gpu.md)")
        ->type_name("D")
        ->default_str("cpu")
        ->group(gpu);
    app.add_option("--gpu-format", ra.gpuFormat, "r32f | r16f: the atlas's texel format (r16f halves its memory; error in docs/gpu.md)")
        ->type_name("F")
        ->default_str("r32f")
        ->check(CLI::IsMember({"r32f", "r16f"}))
        ->group(gpu);
    app.add_option("--gpu-filter", ra.gpuFilter,
                   "exact | hardware: trilinear values from eight texel reads interpolated in the shader, or from the texture "
                   "unit's filter (faster; 8-bit weights on NVIDIA)")
        ->type_name("F")
        ->default_str("exact")
        ->check(CLI::IsMember({"exact", "hardware"}))
        ->group(gpu);
}

// The GPU options from --device and --gpu-*; nullopt for the CPU.
std::optional<GpuOptions> gpuOptions(const RenderArgs& ra)
{
    if (ra.device == "cpu") {
        if (ra.gpuFormat != "r32f" || ra.gpuFilter != "exact") throw UsageError("--gpu-format and --gpu-filter go with --device gpu");
        return std::nullopt;
    }
    GpuOptions g;
    if (ra.device.rfind("gpu:", 0) == 0) {
        const std::string n = ra.device.substr(4);
        if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos || n.size() > 3)
            throw UsageError("--device: expected cpu, gpu or gpu:N, got '" + ra.device + "'");
        g.device = std::stoi(n);
    } else if (ra.device != "gpu") {
        throw UsageError("--device: expected cpu, gpu or gpu:N, got '" + ra.device + "'");
    }
    g.format = ra.gpuFormat == "r16f" ? GpuFormat::R16F : GpuFormat::R32F;
    g.fetch = ra.gpuFilter == "hardware" ? GpuFetch::Hardware : GpuFetch::Exact;
    return g;
}

// The camera turned by `turn` (a share of a full turn) about its up axis through its look-at point.
Camera turned(const Camera& cam, double turn)
{
    Camera c = cam;
    const glm::dvec3 axis = glm::normalize(cam.up), v = cam.eye - cam.lookAt;
    const double a = 2.0 * M_PI * turn, ca = std::cos(a), sa = std::sin(a);
    // Rodrigues' rotation of the eye's offset.
    const glm::dvec3 r = v * ca + glm::cross(axis, v) * sa + axis * glm::dot(axis, v) * (1.0 - ca);
    c.eye = cam.lookAt + r;
    c.prepare();
    return c;
}

bool endsWith(const std::string& s, const std::string& tail)
{
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Applies command-line values over the scene's: a --quality preset first, so that explicit options
// override it. Each preset sets every knob; a scene only pays for the knobs its effects use (see
// docs/accuracy.md for the measured frontier behind them).
void applyOverrides(const RenderArgs& ra, SceneDesc& s)
{
    if (!ra.quality.empty()) {
        const std::string& q = ra.quality;
        IntegratorDesc& g = s.integrator;
        g.type = IntegratorType::Exact;
        g.shadowCacheStride = 1;
        // Draft: nearest is the cheaper filter for emission-absorption; with lights the trilinear filter's
        // cached cells are both faster and closer (docs/performance.md).
        if (q == "draft") { g.filter = s.lights.empty() ? Filter::Nearest : Filter::Trilinear; g.threshold = 1e-3; g.shadowCache = true; g.shadowCacheStride = 4; g.spp = 4; }
        else if (q == "preview") { g.filter = Filter::Trilinear; g.threshold = 1e-4; g.shadowCache = true; g.shadowCacheStride = 2; g.spp = 16; }
        else if (q == "final") { g.filter = Filter::Trilinear; g.threshold = 1e-6; g.shadowCache = false; g.spp = 256; }
        else if (q == "reference") { g.filter = Filter::Trilinear; g.threshold = 0; g.shadowCache = false; g.spp = 1024; }
        else throw UsageError("--quality: expected draft, preview, final or reference, got '" + q + "'");
    }
    if (ra.readGiven)
        for (VolumeDesc& v : s.volumes) v.read = ra.read;
    if (ra.shadowCache && ra.noShadowCache) throw UsageError("--shadow-cache and --no-shadow-cache contradict each other");
    if (ra.noShadowCache && ra.given("--shadow-cache-stride"))
        throw UsageError("--shadow-cache-stride and --no-shadow-cache contradict each other");
    if (ra.noShadowCache && ra.given("--shadow-cache-build"))
        throw UsageError("--shadow-cache-build and --no-shadow-cache contradict each other");
    const SceneDesc before = s;
    for (const auto& [o, v] : ra.values) o->apply(v, s);
    if (ra.shadowCache) s.integrator.shadowCache = true;
    if (ra.noShadowCache) s.integrator.shadowCache = false;
    try {
        validateScene(s);
    } catch (const ValueError& e) {
        // The scene file was valid (its reader checks it): an option made it wrong. The message names the
        // option as typed, not the scene key it sets: the first option after which the scene fails.
        SceneDesc t = before;
        for (const auto& [o, v] : ra.values) {
            o->apply(v, t);
            try {
                validateScene(t);
            } catch (const ValueError& f) {
                std::string name = o->names, why = f.what();
                name = name.substr(name.rfind(',') + 1);
                // The scene's messages start with the key: "volumes[0].medium.sigma_a must ...", "camera: ...".
                const size_t key = why.find_first_of(" :");
                if (key != std::string::npos) why = why.substr(why[key] == ':' ? key + 2 : key + 1);
                throw UsageError(name + " " + v.back() + ": " + why);
            }
        }
        throw UsageError(e.what());
    }
    for (size_t i = 0; i < s.volumes.size(); ++i)
        if (!s.volumes[i].medium.velocityGrid.empty() && !s.motionBlur)
            throw UsageError((ra.given("--velocity") ? "--velocity " + s.volumes[i].medium.velocityGrid
                                                     : "volumes[" + std::to_string(i) + "].medium.velocity_grid") +
                             " moves the volume over a shutter, which only motion blur opens: give --motion-blur OPEN,CLOSE too");
}

std::string human(double v)
{
    char buf[32];
    if (v >= 1e9) std::snprintf(buf, sizeof buf, "%.2fG", v / 1e9);
    else if (v >= 1e6) std::snprintf(buf, sizeof buf, "%.2fM", v / 1e6);
    else if (v >= 1e3) std::snprintf(buf, sizeof buf, "%.1fk", v / 1e3);
    else std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
}

// The setting `args` (render options) parsed by the same declarations as the command line.
RenderArgs parseSetting(const std::string& input, const std::vector<std::string>& args)
{
    RenderArgs r;
    CLI::App app;
    setUpCommand(app);
    declareRenderOptions(app, r);
    std::vector<std::string> all{input};
    all.insert(all.end(), args.begin(), args.end());
    parseCommand(app, "render", all);
    return r;
}

// --error TARGET, in this process on the loaded scene: each setting of the frontier renders a sparse,
// regular sample of the frame's own pixels (about 1024 of them), as does the reference (exact shadows,
// trilinear; random walks at 4 x 256 spp); the sample's RMSE estimates the frame's. Its time predicts the
// frame's: the part that grows with the pixels scaled by their count, plus what does not (a transmittance
// cache's build, which a chosen cache keeps for the frame). Settings are measured in order of their
// predicted cost, each predicted from a measured neighbour on its curve (effort ratios: a cache's in its
// build, the others' per pixel); the search stops once a measured setting meets the target and no
// unmeasured one is predicted cheaper. When none meets it, the reference's settings render the frame.
int renderWith(const RenderArgs& ra);

RenderPlan chooseForError(const RenderArgs& ra, const SceneDesc& scene, const LoadedScene& loaded, const RenderPlan& plan,
                          const Camera& cam, const RenderOptions& baseOpts)
{
    const double target = parseNumber(ra.error, "--error");
    if (!(target > 0)) throw UsageError("--error: expected a positive RMSE, got '" + ra.error + "'");
    if (!ra.quality.empty()) throw UsageError("--error and --quality choose the same settings; give one");
    const auto start = std::chrono::steady_clock::now();
    const double pixels = double(cam.width) * double(cam.height);
    const int step = std::max(1, int(std::sqrt(pixels / 1024.0)));
    RenderOptions opts = baseOpts;
    opts.progress = false;
    opts.pixelStep = step;
    auto planFor = [&](const std::vector<std::string>& args) {
        SceneDesc s = scene;
        const RenderArgs choice = parseSetting(ra.input, args);
        for (const auto& [o, v] : choice.values) o->apply(v, s);
        if (choice.shadowCache) s.integrator.shadowCache = true;
        if (choice.noShadowCache) s.integrator.shadowCache = false;
        LoadedScene l = loaded;
        l.integrator = s.integrator;
        try {
            return makePlan(l);
        } catch (const ValueError& e) {
            throw UsageError(e.what());
        }
    };
    // A frame's time: what it builds first (fixed: caches), the per-pixel part, and the rest (the full-size
    // image's allocation and the like: tens of ms, which the frame pays once).
    struct Timed { Image image; double fixed = 0, perPixel = 0, perCall = 0; };
    auto run = [&](const RenderPlan& p) {
        RenderStats st;
        Timed t{renderFrame(cam, p, scene.film, opts, st)};
        t.fixed = st.cacheSeconds;
        t.perPixel = st.pixelSeconds / double(std::max<uint64_t>(1, st.rays));
        t.perCall = std::max(0.0, st.seconds - st.cacheSeconds - st.pixelSeconds);
        return t;
    };
    auto sampleRmse = [&](const Image& a, const Image& b) {
        double sum = 0.0;
        size_t n = 0;
        for (int y = step / 2; y < cam.height; y += step)
            for (int x = step / 2; x < cam.width; x += step) {
                const float *pa = a.pixel(x, y), *pb = b.pixel(x, y);
                for (int c = 0; c < 4; ++c) sum += double(pa[c] - pb[c]) * double(pa[c] - pb[c]);
                n += 4;
            }
        return std::sqrt(sum / double(std::max<size_t>(1, n)));
    };
    SceneProbe probe;
    probe.scattering = plan.scattering;
    probe.multiple = plan.multipleScattering;
    probe.emission = plan.emission;
    probe.layers = int(plan.layers.size());
    const int maxSpp = 256;
    // The reference: as frontier.h's, on the sample.
    Image reference;
    double referencePerPixel = 0;
    // Early termination at 1e-6 changes a pixel by at most 1e-6 of what lies behind: the reference keeps it
    // for targets of 1e-4 and above (it is several times cheaper), and goes without it below.
    const std::string refThreshold = target >= 1e-4 ? "1e-6" : "0";
    const std::vector<std::string> exact{"--integrator", "exact", "--filter", "trilinear", "--threshold", refThreshold,
                                         "--no-shadow-cache", "--shadow-step", "0"};
    if (!probe.multiple) {
        Timed r = run(planFor(exact));
        reference = std::move(r.image);
        referencePerPixel = r.perPixel;
    } else {
        auto half = [&](const char* seed) {
            std::vector<std::string> a{"--spp", std::to_string(2 * maxSpp), "--seed", seed, "--threshold", refThreshold, "--no-shadow-cache", "--shadow-step", "0"};
            return run(planFor(a));
        };
        Timed a = half("101"), b = half("202");
        reference = std::move(a.image);
        for (size_t i = 0; i < reference.rgba.size(); ++i) reference.rgba[i] = 0.5f * (reference.rgba[i] + b.image.rgba[i]);
        referencePerPixel = 0.5 * (a.perPixel + b.perPixel) / double(4 * maxSpp);  // per sample
    }
    const std::vector<Setting> settings = frontierSettings(probe, maxSpp);
    struct Candidate {
        const Setting* s;
        bool measured = false;
        double predicted = 0, fixed = 0, perCallAndPixels = 0, err = 0;
        std::unique_ptr<RenderPlan> plan;
    };
    std::vector<Candidate> cands;
    for (const Setting& st : settings) cands.push_back({&st, false, 0.0, 0.0, 0.0, 0.0, nullptr});
    // A prediction from the nearest measured setting of the same method, by the ratio of efforts; the
    // exact shadows and the random walks from the reference; a method with nothing measured yet: 0 for its
    // first (cheapest) setting, so that it is measured, and unknown (infinite) for the rest.
    auto predict = [&](size_t i) {
        const Candidate& c = cands[i];
        if (c.measured) return c.predicted;
        const Candidate* near = nullptr;
        for (const Candidate& o : cands)
            if (o.measured && o.s->method == c.s->method &&
                (!near || std::abs(std::log(o.s->effort / c.s->effort)) < std::abs(std::log(near->s->effort / c.s->effort))))
                near = &o;
        if (near) {
            const double ratio = c.s->effort / near->s->effort;
            return c.s->effortInBuild ? near->fixed * ratio + near->perCallAndPixels : (near->fixed + near->perCallAndPixels) * ratio;
        }
        if (c.s->method == "exact shadows") return referencePerPixel * pixels;
        if (c.s->method == "random walk") return referencePerPixel * pixels * c.s->effort;
        for (size_t k = 0; k < cands.size(); ++k)
            if (cands[k].s->method == c.s->method) return k == i ? 0.0 : std::numeric_limits<double>::infinity();
        return 0.0;
    };
    int measured = 0;
    Candidate* best = nullptr;
    for (;;) {
        size_t next = cands.size();
        double nextCost = std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < cands.size(); ++i) {
            if (cands[i].measured) continue;
            const double p = predict(i);
            if (p < nextCost) {
                nextCost = p;
                next = i;
            }
        }
        if (next == cands.size() || (best && best->predicted <= nextCost)) break;
        Candidate& c = cands[next];
        c.plan = std::make_unique<RenderPlan>(planFor(c.s->args));
        Timed t = run(*c.plan);
        c.measured = true;
        ++measured;
        c.fixed = t.fixed;
        c.perCallAndPixels = t.perCall + t.perPixel * pixels;
        c.predicted = c.fixed + c.perCallAndPixels;
        c.err = sampleRmse(reference, t.image);
        if (c.err <= target && (!best || c.predicted < best->predicted)) {
            if (best) best->plan.reset();  // keep only the chosen plan (and its caches)
            best = &c;
        } else {
            c.plan.reset();
        }
    }
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[512];
    RenderPlan chosen;
    if (best) {
        std::snprintf(line, sizeof line,
                      "%s, %s (RMSE %.3g on %d x %d sampled pixels against the exact reference; predicted %.3g s for the frame; "
                      "chosen in %.3g s, %.3g s of it building the cache the frame keeps; %d of %zu settings measured)",
                      best->s->method.c_str(), best->s->label.c_str(), best->err, (cam.width + step - 1 - step / 2) / step,
                      (cam.height + step - 1 - step / 2) / step, best->predicted, took, best->fixed, measured, settings.size());
        chosen = std::move(*cands[size_t(best - cands.data())].plan);
    } else {
        std::snprintf(line, sizeof line, "the reference's settings: no setting reached RMSE %s on the sampled pixels (chosen in %.3g s)",
                      ra.error.c_str(), took);
        chosen = planFor(probe.multiple ? std::vector<std::string>{"--quality", "reference"} : exact);
    }
    if (!ra.quiet) std::fprintf(stderr, "brume: --error %s: %s\n", ra.error.c_str(), line);
    return chosen;
}

} // namespace

namespace {

// --frames A-B: each frame rendered as its own render (its files' patterns filled in), after a first pass
// that loads every frame for the box of its density, so that an automatic camera frames the whole sequence
// and does not jump; --resume skips the frames whose output exists.
// A sequence's first pass in a file (--sequence-file): its frames, the union of their boxes and the medium
// chosen for it, every number to 17 digits (read back bit for bit).
void writeSequenceFile(const std::string& path, int a, int b, const std::optional<std::pair<glm::dvec3, glm::dvec3>>& box,
                       const std::optional<ChosenCoefficients>& chosen, int chosenFrame)
{
    nlohmann::json j;
    j["frames"] = {a, b};
    if (box) j["box"] = {{box->first.x, box->first.y, box->first.z}, {box->second.x, box->second.y, box->second.z}};
    if (chosen)
        j["chosen"] = {{"frame", chosenFrame}, {"sigma_t", chosen->sigmaT}, {"sigma_a", chosen->sigmaA}, {"sigma_s", chosen->sigmaS},
                       {"mean_density", chosen->meanDensity}, {"extent", chosen->extent}};
    const std::string tmp = path + ".tmp" + std::to_string(getpid());
    {
        std::ofstream out(tmp);
        out << j.dump(1) << "\n";
        if (!out) throw IoError(path + ": cannot write the sequence file");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw IoError(path + ": cannot write the sequence file");
    }
}

void readSequenceFile(const std::string& path, int a, int b, std::optional<std::pair<glm::dvec3, glm::dvec3>>& box,
                      std::optional<ChosenCoefficients>& chosen, int& chosenFrame)
{
    try {
        std::ifstream in(path);
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.at("frames").at(0).get<int>() != a || j.at("frames").at(1).get<int>() != b)
            throw IoError(path + ": a sequence file for frames " + std::to_string(j["frames"][0].get<int>()) + "-" +
                          std::to_string(j["frames"][1].get<int>()) + ", not " + std::to_string(a) + "-" + std::to_string(b));
        if (j.contains("box")) {
            const auto& x = j["box"];
            box = std::make_pair(glm::dvec3(x[0][0].get<double>(), x[0][1].get<double>(), x[0][2].get<double>()),
                                 glm::dvec3(x[1][0].get<double>(), x[1][1].get<double>(), x[1][2].get<double>()));
        }
        if (j.contains("chosen")) {
            const auto& c = j["chosen"];
            ChosenCoefficients cc;
            cc.sigmaT = c.at("sigma_t").get<double>();
            cc.sigmaA = c.at("sigma_a").get<double>();
            cc.sigmaS = c.at("sigma_s").get<double>();
            cc.meanDensity = c.at("mean_density").get<double>();
            cc.extent = c.at("extent").get<double>();
            chosen = cc;
            chosenFrame = c.at("frame").get<int>();
        }
    } catch (const nlohmann::json::exception& e) {
        throw IoError(path + ": not a sequence file (" + std::string(e.what()) + ")");
    }
}

int renderSequence(const RenderArgs& ra)
{
    const auto [a, b] = parseFrames(ra.frames, "--frames");
    if (ra.turntable > 0) throw UsageError("--frames and --turntable both make a sequence of frames; give one");
    if (!ra.error.empty()) throw UsageError("--error chooses for one frame: it does not go with --frames");
    if (ra.onlyFrame && (*ra.onlyFrame < a || *ra.onlyFrame > b))
        throw UsageError("--frame " + std::to_string(*ra.onlyFrame) + " is not in --frames " + ra.frames);
    const bool framed = !(ra.given("--eye") && ra.given("--look-at"));
    // The first pass: every frame's box, and the medium chosen from the frame with the largest box where
    // no coefficient is given (or both from --sequence-file).
    std::optional<std::pair<glm::dvec3, glm::dvec3>> box;
    std::optional<ChosenCoefficients> chosen;
    double largest = -1.0;
    int chosenFrame = -1;
    const bool stored = !ra.sequenceFile.empty() && std::filesystem::exists(ra.sequenceFile);
    if (stored) readSequenceFile(ra.sequenceFile, a, b, box, chosen, chosenFrame);
    // Where no file name has a frame number, every frame holds the same volumes: one frame says it all
    // (a keyframed camera around a still volume loads it once here, not once a frame).
    bool moving = hasFramePattern(ra.input);
    if (endsWith(ra.input, ".json"))
        for (const VolumeDesc& v : parseSceneFile(ra.input).volumes) moving = moving || hasFramePattern(v.file);
    for (int f = a; f <= (moving ? b : a) && !stored; ++f) {
        RenderArgs p = ra;
        p.frame = f;
        p.quiet = true;
        std::optional<std::pair<glm::dvec3, glm::dvec3>> one;
        std::optional<ChosenCoefficients> c;
        p.boundsOut = &one;
        p.chosenOut = &c;
        renderWith(p);
        if (!one) continue;
        box = box ? std::make_pair(glm::min(box->first, one->first), glm::max(box->second, one->second)) : *one;
        const glm::dvec3 size = one->second - one->first;
        if (c && size.x * size.y * size.z > largest) {
            largest = size.x * size.y * size.z;
            chosen = c;
            chosenFrame = f;
        }
    }
    if (!ra.sequenceFile.empty() && !stored) writeSequenceFile(ra.sequenceFile, a, b, box, chosen, chosenFrame);
    if (chosen && !ra.quiet)
        std::fprintf(stderr, "brume: note: --frames: the medium is chosen once, from frame %d (the largest box), for every frame\n",
                     chosenFrame);
    int rendered = 0, skipped = 0;
    for (int f = ra.onlyFrame.value_or(a); f <= (ra.onlyFrame ? *ra.onlyFrame : b); ++f) {
        RenderArgs fr = ra;
        fr.frame = f;
        if (box && framed) fr.framing = box;
        fr.chosenIn = chosen;
        if (ra.resume) {
            // The output this frame writes, found the way renderWith finds it.
            std::string out;
            for (const auto& [o, v] : ra.values)
                if (o == findSceneOption("-o")) out = v.back();
            if (out.empty() && endsWith(ra.input, ".json")) out = parseSceneFile(ra.input).film.output;
            const std::string file = frameFile(out, f);
            if (!out.empty() && std::filesystem::exists(file)) {
                ++skipped;
                if (!ra.quiet) std::fprintf(stderr, "brume: frame %d: %s exists, skipped (--resume)\n", f, file.c_str());
                continue;
            }
        }
        if (!ra.quiet) std::fprintf(stderr, "brume: frame %d (%d of %d)\n", f, f - a + 1, b - a + 1);
        renderWith(fr);
        ++rendered;
    }
    if (!ra.quiet)
        std::fprintf(stderr, "brume: frames %d-%d: %d rendered, %d skipped (--resume)\n", a, b, rendered, skipped);
    return 0;
}

} // namespace

int renderCommand(const std::vector<std::string>& args)
{
    RenderArgs ra;
    CLI::App app(kRenderAbout, "brume render");
    setUpCommand(app);
    declareRenderOptions(app, ra);
    if (!parseCommand(app, "render", args)) return 0;
    ra.commandLine = "brume render";
    for (const std::string& a : args) ra.commandLine += " " + a;
    if (ra.dryRun) ra.explain = true;
    setLibraryWarnings(!ra.quiet);
    if (ra.json && !ra.explain) throw UsageError("--json goes with --explain or --dry-run");
    if (!ra.error.empty() && ra.device != "cpu") throw UsageError("--error chooses among the CPU's methods: it does not go with --device gpu");
    if (!ra.tile.empty()) {
        const size_t slash = ra.tile.find('/');
        if (slash == std::string::npos) throw UsageError("--tile: expected I/N, got '" + ra.tile + "'");
        ra.tileCount = int(parseInteger(ra.tile.substr(slash + 1), "--tile", 1, 1 << 20));
        ra.tileIndex = int(parseInteger(ra.tile.substr(0, slash), "--tile", 0, ra.tileCount - 1));
        if (ra.turntable > 0) throw UsageError("--tile renders part of one frame: not with --turntable");
        if (!ra.error.empty()) throw UsageError("--tile: --error chooses from timings, which differ between tasks: give the setting instead");
        if (ra.device != "cpu") throw UsageError("--tile renders on the CPU");
    }
    if (!ra.frames.empty()) return renderSequence(ra);
    if (ra.resume) throw UsageError("--resume goes with --frames");
    if (ra.onlyFrame || !ra.sequenceFile.empty()) throw UsageError("--frame and --sequence-file go with --frames");
    return renderWith(ra);
}

namespace {

// The EXR header: the frame's counters (brume/stats/...), brume's version, the command line, the plan's method lines, the camera (as text and as
// Nuke's worldToCamera: OpenEXR's row-vector matrix, camera looking down -z).
void stampImage(Image& img, const Camera& c, const std::string& commandLine, const RenderPlan& plan, const RenderStats& st)
{
    // The frame's counters and times, which brume merge sums over a frame's parts.
    auto stat = [&](const char* name, double v) {
        char b[64];
        std::snprintf(b, sizeof b, "%.17g", v);
        img.attributes.emplace_back(std::string(kStatsPrefix) + name, b);
    };
    stat("rays", double(st.rays));
    stat("cells", double(st.cells));
    stat("samples", double(st.samples));
    stat("shadow_rays", double(st.shadowRays));
    stat("inscatter", double(st.inscatter));
    stat("cache_rays", double(st.cacheRays));
    stat("seconds", st.seconds);
    stat("cache_seconds", st.cacheSeconds);
    stat("pixel_seconds", st.pixelSeconds);
    img.attributes.emplace_back("brume/version", BRUME_VERSION);
    img.attributes.emplace_back("brume/command", commandLine);
    std::string settings;
    for (const std::string& line : plan.explain) settings += (settings.empty() ? "" : "\n") + line;
    img.attributes.emplace_back("brume/plan", settings);
    char b[400];
    std::snprintf(b, sizeof b, "%s eye %.9g,%.9g,%.9g look_at %.9g,%.9g,%.9g up %.9g,%.9g,%.9g fov_deg %.9g ortho_width %.9g",
                  c.type == CameraType::Perspective ? "persp" : "ortho", c.eye.x, c.eye.y, c.eye.z, c.lookAt.x, c.lookAt.y, c.lookAt.z,
                  c.up.x, c.up.y, c.up.z, c.fovDeg, c.orthoWidth);
    img.attributes.emplace_back("brume/camera", b);
    // Camera axes: right, up, back (= -forward); world -> camera is the transpose of that rotation after
    // the translation by -eye; row-vector form: p_cam = p_world * M.
    const glm::dvec3 r = c.right(), u = c.upVector(), k = -c.forward();
    const glm::dvec3 t(-glm::dot(r, c.eye), -glm::dot(u, c.eye), -glm::dot(k, c.eye));
    img.worldToCamera = {float(r.x), float(u.x), float(k.x), 0.f, float(r.y), float(u.y), float(k.y), 0.f,
                         float(r.z), float(u.z), float(k.z), 0.f, float(t.x), float(t.y), float(t.z), 1.f};
}

int renderWith(const RenderArgs& ra)
{
    SceneDesc scene;
    if (endsWith(ra.input, ".json")) {
        scene = parseSceneFile(ra.input);
    } else {
        VolumeDesc v;
        v.file = ra.input;
        scene.volumes.push_back(v);
    }
    const int threads = ra.threads;
    const std::optional<GpuOptions> gpu = gpuOptions(ra);
    // A keyframed camera at this frame (the first key's without --frames); options given override it.
    const CameraDesc keyed = scene.camera;
    const double frameNumber = ra.frame ? double(*ra.frame) : keyed.keys.empty() ? 0.0 : keyed.keys.front().frame;
    if (!scene.camera.keys.empty()) scene.camera = scene.camera.atFrame(frameNumber);
    applyOverrides(ra, scene);
    if (scene.film.output.empty()) throw UsageError("render: missing -o OUT.exr|OUT.png");
    if (ra.tileCount > 0 && !endsWith(scene.film.output, ".exr"))
        throw UsageError("--tile writes a part of the frame as an EXR data window: the output must be .exr");
    if (ra.frame) {
        for (VolumeDesc& v : scene.volumes)
            if (hasFramePattern(v.file)) v.file = frameFile(v.file, *ra.frame);
        scene.film.output = frameFile(scene.film.output, *ra.frame);
    }
    checkWritable(scene.film.output);

    // A volume named by a scene: its errors say which scene entry named it. Every grid read (densities,
    // emission, temperature, colour) is checked for voxels that are not a density: refused with --strict,
    // otherwise counted for one warning line.
    const bool fromScene = endsWith(ra.input, ".json");
    SanitizeReport bad;
    std::string badGrids;
    auto screen = [&](Volume v) {
        const SanitizeReport& s = v.sanitized;
        if (ra.strict && s.total())
            throw IoError(v.file + ": grid '" + v.gridName + "' has " + std::to_string(s.total()) +
                          " voxels that are not a density (" + std::to_string(s.nan) + " NaN, " + std::to_string(s.infinite) +
                          " infinite, " + std::to_string(s.negative) + " negative; --strict)");
        if (s.total()) {
            bad.nan += s.nan;
            bad.infinite += s.infinite;
            bad.negative += s.negative;
            badGrids += (badGrids.empty() ? "" : ", ") + v.file + " '" + v.gridName + "'";
        }
        return v;
    };
    auto load = [&](size_t i, const std::string& grid) {
        // Values read as values (not densities) keep a scan's part below 0, stored shifted (volume.h).
        const MediumDesc& md = scene.volumes[i].medium;
        if (md.transfer || !md.isosurfaces.empty() || scene.integrator.blend != Blend::Composite)
            scene.volumes[i].read.keepNegative = true;
        try {
            return screen(readVolume(scene.volumes[i].file, grid, scene.volumes[i].read));
        } catch (const IoError& e) {
            if (!fromScene) throw;
            throw IoError(ra.input + ": volumes[" + std::to_string(i) + "]: " + e.what());
        }
    };
    std::optional<Volume> vol;
    MediumDesc medium;
    if (!scene.volumes.empty()) {
        vol = load(0, scene.volumes[0].grid);
        // A level set with nothing else asked of it shows its zero surface (the value levelSetZero, volume.h).
        MediumDesc& first = scene.volumes[0].medium;
        const bool zeroSurface = vol->levelSetZero > 0.0 && !first.coefficientsGiven && first.isosurfaces.empty() &&
                                 scene.integrator.blend == Blend::Composite && scene.integrator.type == IntegratorType::Exact;
        if (zeroSurface) {
            IsoSurface iso;
            iso.value = vol->levelSetZero;
            first.isosurfaces.push_back(iso);
            first.coefficientsGiven = true;
        }
        medium = first;
        if (!ra.quiet) {
            for (const std::string& n : vol->notes) std::fprintf(stderr, "brume: %s\n", n.c_str());
            if (!vol->tree.hasDensity())
                std::fprintf(stderr, "brume: note: %s: grid '%s' holds no density; the image is the background\n",
                             vol->file.c_str(), vol->gridName.c_str());
            if (vol->levelSetZero > 0.0)
                std::fprintf(stderr, "brume: note: %s: grid '%s' is a level set, stored as %g - distance: %s\n", vol->file.c_str(),
                             vol->gridName.c_str(), vol->levelSetZero,
                             zeroSurface ? ("rendering its zero surface (--iso " + std::to_string(vol->levelSetZero) + ")").c_str()
                                         : "rendered as that field (--iso at the half-width shows its zero surface)");
        }
    }

    // Further volumes, each with its own medium (the first is `vol`).
    std::deque<Volume> others;
    for (size_t i = 1; i < scene.volumes.size(); ++i) others.push_back(load(i, scene.volumes[i].grid));

    const CameraDesc& cd = scene.camera;
    Camera cam;
    glm::dvec3 lo(-0.5), hi(0.5);
    if (vol) vol->densityBoundsWorld(scene.integrator.filter == Filter::Trilinear, lo, hi);
    for (const Volume& v : others) {
        glm::dvec3 a, b;
        v.densityBoundsWorld(scene.integrator.filter == Filter::Trilinear, a, b);
        lo = glm::min(lo, a);
        hi = glm::max(hi, b);
    }
    if (ra.framing) {
        lo = ra.framing->first;
        hi = ra.framing->second;
    }
    // Meshes (and the ground): built once; the camera frames the meshes with the volumes.
    const bool volumes = vol || !others.empty();
    const LoadedSurfaces meshes = loadSurfaces(scene, ra.input, volumes ? std::make_optional(std::make_pair(lo, hi)) : std::nullopt);
    if (meshes.meshBox) {
        lo = volumes ? glm::min(lo, meshes.meshBox->first) : meshes.meshBox->first;
        hi = volumes ? glm::max(hi, meshes.meshBox->second) : meshes.meshBox->second;
    }
    cam = frameBox(lo, hi, cd.type, cd.fovDeg, cd.width, cd.height);
    if (cd.lookAt) cam.lookAt = *cd.lookAt;
    if (cd.eye) cam.eye = *cd.eye;
    // The framed view's up (+z where a thin volume is seen along x or y) unless an up or an eye is given.
    if (cd.eye || ra.given("--up") || cd.up != glm::dvec3(0, 1, 0)) cam.up = cd.up;
    if (cd.orthoWidth) cam.orthoWidth = *cd.orthoWidth;
    try {
        cam.prepare();
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }

    // A file with no medium, light or scene: the default look (a key light and a sky fill, with the
    // transmittance cache at every 4th voxel unless a shadow option says otherwise). A medium that gives no
    // coefficient: coefficients chosen from the volume. Both are said by --explain and in a note.
    const bool defaultLook = !fromScene && vol && !medium.coefficientsGiven && !ra.given("--g") && scene.integrator.blend == Blend::Composite &&
                             scene.lights.empty();
    std::vector<std::string> chosenLines;
    if (defaultLook) {
        scene.lights.push_back(defaultKeyLight(cam));
        const bool shadowOption = ra.shadowCache || ra.noShadowCache || ra.given("--shadow-cache-stride") || ra.given("--shadow-cache-build") ||
                                  ra.given("--shadow-step") || !ra.quality.empty();
        if (!shadowOption) {
            scene.integrator.shadowCache = true;
            scene.integrator.shadowCacheStride = 4;
        }
        chosenLines.push_back("look: default (a file, and no medium, light or scene given): a key light from the upper left of "
                              "the view and a sky fill scattered without shadows; give --sigma-a, --light or a scene for your own");
    }
    auto choose = [&](MediumDesc& m, const Volume& v, size_t i) {
        if (m.coefficientsGiven) return;
        // A sequence's frames take one choice (renderSequence's), so that the medium does not change.
        ChosenCoefficients c = i == 0 && ra.chosenIn
                                   ? *ra.chosenIn
                                   : chooseCoefficients(v, scene.integrator.filter == Filter::Trilinear, !scene.lights.empty() || defaultLook);
        if (!(c.sigmaT > 0.0)) return;
        if (i == 0 && ra.chosenOut && v.tree.hasDensity()) *ra.chosenOut = c;
        m.sigmaA = glm::dvec3(c.sigmaA);
        m.sigmaS = glm::dvec3(c.sigmaS);
        if (defaultLook) m.emission = m.sigmaS * kSkyFill;
        char b[320];
        std::snprintf(b, sizeof b,
                      "medium%s: chosen from the volume (no coefficient given): sigma_a %.4g, sigma_s %.4g per unit density "
                      "per world unit, an optical depth of %g across its %.4g-unit box at its mean density %.4g",
                      scene.volumes.size() > 1 ? ("[" + std::to_string(i) + "]").c_str() : "", c.sigmaA, c.sigmaS, kChosenDepth,
                      c.extent, c.meanDensity);
        chosenLines.push_back(b);
    };
    if (vol) {
        choose(medium, *vol, 0);
        scene.volumes[0].medium = medium;
    }
    for (size_t i = 0; i < others.size(); ++i) choose(scene.volumes[i + 1].medium, others[i], i + 1);
    if (ra.boundsOut) {  // a sequence's first pass: the box of this frame's density, none where it has none
        std::optional<std::pair<glm::dvec3, glm::dvec3>> box;
        auto add = [&](const Volume& v) {
            if (!v.tree.hasDensity()) return;
            glm::dvec3 a, b;
            v.densityBoundsWorld(scene.integrator.filter == Filter::Trilinear, a, b);
            box = box ? std::make_pair(glm::min(box->first, a), glm::max(box->second, b)) : std::make_pair(a, b);
        };
        if (vol) add(*vol);
        for (const Volume& v : others) add(v);
        *ra.boundsOut = box;
        return 0;
    }

    RenderOptions opts;
    opts.threads = threads;
    opts.progress = !ra.quiet;
    if (ra.tileCount > 0) {
        if (ra.tileCount > cam.height)
            throw UsageError("--tile: " + std::to_string(ra.tileCount) + " parts of a frame " + std::to_string(cam.height) + " rows high");
        std::tie(opts.rowBegin, opts.rowEnd) = tileRows(ra.tileIndex, ra.tileCount, cam.height);
    }
    // Motion blur with a keyframed camera: the camera at each sample's time, unless the command line placed it.
    if (scene.motionBlur && !keyed.keys.empty() && !ra.given("--eye") && !ra.given("--look-at") && !ra.given("--fov"))
        opts.cameraAt = [keyed, frameNumber, cam](double tf) {
            const CameraKey k = keyed.poseAt(frameNumber + tf);
            Camera c = cam;
            c.eye = k.eye;
            c.lookAt = k.lookAt;
            c.up = *k.up;
            c.fovDeg = *k.fovDeg;
            c.prepare();
            return c;
        };
    // The grids each medium names live in that volume's file; each keeps its own tree and transform.
    LoadedScene loaded;
    loaded.lights = scene.lights;
    loaded.integrator = scene.integrator;
    loaded.slicePlane = scene.slicePlane;
    loaded.surfaces = meshes.surfaces;
    std::deque<Volume> grids;
    std::deque<ColorGrid> colors;
    std::deque<VelocityGrid> velocities;
    loaded.motionBlur = scene.motionBlur;
    for (size_t i = 0; i < scene.volumes.size(); ++i) {
        const VolumeDesc& vd = scene.volumes[i];
        const MediumDesc& md = vd.medium;
        SceneVolume sv{i == 0 ? &*vol : &others[i - 1], md};
        const bool named = !md.emissionGrid.empty() || !md.temperatureGrid.empty() || !md.colorGrid.empty() || !md.velocityGrid.empty();
        if (named && inputFormat(vd.file, vd.read.from) != "vdb")
            throw UsageError("emission, temperature and colour grids are further grids of a .vdb file; " + vd.file + " is not one");
        if (!md.emissionGrid.empty()) sv.emission = &grids.emplace_back(load(i, md.emissionGrid));
        if (!md.temperatureGrid.empty()) sv.temperature = &grids.emplace_back(load(i, md.temperatureGrid));
        const bool lit = !scene.lights.empty() && glm::any(glm::greaterThan(md.sigmaS, glm::dvec3(0.0)));
        if (!md.colorGrid.empty() && lit) {
            ColorGrid& cg = colors.emplace_back();
            int k = 0;
            for (Volume& c : loadVectorComponents(vd.file, md.colorGrid)) cg.component[k++] = &grids.emplace_back(screen(std::move(c)));
            sv.color = &cg;
        }
        if (!md.velocityGrid.empty() && scene.motionBlur) {
            VelocityGrid& vg = velocities.emplace_back();
            int k = 0;
            for (Volume& c : loadVectorComponents(vd.file, md.velocityGrid, true)) vg.part[k++] = &grids.emplace_back(screen(std::move(c)));
            sv.velocity = &vg;
        }
        loaded.volumes.push_back(sv);
    }
    RenderPlan plan;
    try {
        plan = makePlan(loaded);
    } catch (const ValueError& e) {
        throw UsageError(e.what());
    }
    // Settings that cannot draw anything of this data: refused, naming its values; a frame of a sequence
    // may be legitimately blank (the smoke has not started), so there it is a warning.
    if (!ra.quiet)
        for (const std::string& w : plan.warnings) std::fprintf(stderr, "brume: warning: %s\n", w.c_str());
    if (!plan.blank.empty()) {
        if (!ra.frame) throw ValueError(plan.blank);
        if (!ra.quiet) std::fprintf(stderr, "brume: warning: frame %d: %s\n", *ra.frame, plan.blank.c_str());
    }
    if (!ra.error.empty() && !ra.dryRun) plan = chooseForError(ra, scene, loaded, plan, cam, opts);
    if (gpu && !scene.film.aovs.empty()) throw UsageError("--aov: the layers are written by the CPU path (no --device gpu)");
    std::string outExt = scene.film.output.substr(std::min(scene.film.output.size(), scene.film.output.rfind('.') + 1));
    for (char& c : outExt) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (!scene.film.aovs.empty() && outExt != "exr")
        throw UsageError("--aov: the layers are written as channels of an EXR; " + scene.film.output + " is not one (write OUT.exr)");
    // What the GPU does with the plan, or its refusal, before any note.
    const std::vector<std::string> gpuLines = gpu ? gpuExplain(plan, *gpu) : std::vector<std::string>{};
    if (!ra.quiet && !ra.explain)
        for (const std::string& line : chosenLines) std::fprintf(stderr, "brume: note: %s\n", line.c_str());
    if (bad.total() && !ra.quiet)
        std::fprintf(stderr, "brume: warning: %zu voxels are not a density (%zu NaN, %zu infinite, %zu negative) in %s; rendered as 0\n",
                     bad.total(), bad.nan, bad.infinite, bad.negative, badGrids.c_str());
    FrameFacts facts{&cam, vol ? &*vol : nullptr, scene.volumes.size(), &medium, &plan, chosenLines};
    if (ra.explain && ra.json) {
        std::printf("%s\n", planJson(facts).c_str());
    } else if (ra.explain) {
        for (const std::string& line : chosenLines) std::printf("plan: %s\n", line.c_str());
        for (const std::string& line : plan.explain) std::printf("plan: %s\n", line.c_str());
        // The view and the first volume's voxel, exactly, so that other tools (brume bench --peer) can match them.
        std::printf("camera: %s eye %.17g,%.17g,%.17g look_at %.17g,%.17g,%.17g up %.17g,%.17g,%.17g fov %.17g ortho_width %.17g\n",
                    cam.type == CameraType::Perspective ? "persp" : "ortho", cam.eye.x, cam.eye.y, cam.eye.z, cam.lookAt.x,
                    cam.lookAt.y, cam.lookAt.z, cam.up.x, cam.up.y, cam.up.z, cam.fovDeg, cam.orthoWidth);
        if (vol) {
            std::printf("volume: %s grid '%s' voxel size %.17g,%.17g,%.17g volumes %zu\n", vol->file.c_str(),
                        vol->gridName.c_str(), vol->voxelSize.x, vol->voxelSize.y, vol->voxelSize.z, scene.volumes.size());
            const Volume::LoadTimes& lt = vol->loadTimes;
            std::printf("load: read %.3f s, tree built %.3f s (%zu leaves, %.1f MB)%s\n", lt.read, lt.build,
                        vol->tree.leaves.size(), double(vol->tree.memoryBytes()) / 1e6,
                        lt.isolated ? ", both in a child process that handed the tree over in shared memory" : "");
            const glm::dvec3 &a = medium.sigmaA, &e = medium.emission;
            std::printf("medium: sigma_a %.17g,%.17g,%.17g density_scale %.17g emission %.17g,%.17g,%.17g g %.17g\n", a.x, a.y,
                        a.z, medium.densityScale, e.x, e.y, e.z, medium.g);
        }
    }
    if (gpu && ra.explain && !ra.json)
        for (const std::string& line : gpuLines) std::printf("plan: %s\n", line.c_str());
    if (ra.dryRun) return 0;
    RenderStats stats;
    std::unique_ptr<GpuRenderer> gpuRenderer;
    if (gpu) {
        gpuRenderer = std::make_unique<GpuRenderer>(plan, *gpu);
        const GpuRenderer::Facts& f = gpuRenderer->facts();
        if (!ra.quiet)
        {
            std::fprintf(stderr, "brume: gpu: %s; upload %.3f s (atlas %dx%dx%d bricks, %.1f MiB; tree %.1f MiB), compile %.3f s\n",
                         f.device.c_str(), f.uploadSeconds, f.bricks[0], f.bricks[1], f.bricks[2], f.atlasBytes / 1048576.0,
                         f.treeBytes / 1048576.0, f.compileSeconds);
            if (f.latticeRays > 0)
                std::fprintf(stderr, "brume: gpu: light lattices at every %d%s voxel: %s walks in %.3f s\n", f.latticeStride,
                             f.latticeStride == 1 ? "" : "th", human(f.latticeRays).c_str(), f.latticeSeconds);
        }
    }
    auto frame = [&](const Camera& c, RenderStats& st) {
        Image img = gpuRenderer ? gpuRenderer->render(c, scene.film, st) : renderFrame(c, plan, scene.film, opts, st);
        stampImage(img, c, ra.commandLine, plan, st);
        if (ra.tileCount > 0) img.attributes.emplace_back("brume/tile", std::to_string(ra.tileIndex) + "/" + std::to_string(ra.tileCount));
        return img;
    };
    if (ra.turntable > 0) {
        double device = 0.0;  // the GPU's own time, dispatch to finished, without the readback
        for (int k = 0; k < ra.turntable; ++k) {
            RenderStats st;
            const std::string out = frameFile(scene.film.output, k);
            writeImage(out, frame(turned(cam, double(k) / ra.turntable), st));
            stats.rays += st.rays;
            stats.seconds += st.seconds;
            stats.cacheRays += st.cacheRays;
            stats.cacheSeconds += st.cacheSeconds;
            if (gpuRenderer) device += gpuRenderer->facts().lastFrameSeconds;
            if (!ra.quiet && isatty(2))
                std::fprintf(stderr, "brume: turntable frame %d/%d in %.3f s -> %s\n", k + 1, ra.turntable, st.seconds, out.c_str());
        }
        if (!ra.quiet) {
            std::fprintf(stderr, "brume: turntable of %d frames %dx%d in %.3f s (%.2f ms a frame, %.1f frames/s) -> %s\n", ra.turntable,
                         cam.width, cam.height, stats.seconds, 1e3 * stats.seconds / ra.turntable, ra.turntable / std::max(stats.seconds, 1e-9),
                         frameFile(scene.film.output, 0).c_str());
            if (stats.cacheSeconds > 0.0)
                std::fprintf(stderr, "brume: transmittance caches: %s rays in %.3f s of that, built for the first frame and reused by the others\n",
                             human(stats.cacheRays).c_str(), stats.cacheSeconds);
            if (gpuRenderer)
                std::fprintf(stderr, "brume: on the device: %.2f ms a frame (%.1f frames/s) without the readback\n", 1e3 * device / ra.turntable,
                             ra.turntable / std::max(device, 1e-9));
        }
        return 0;
    }
    Image img = frame(cam, stats);
    writeImage(scene.film.output, img);
    const int nThreads = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
    if (!ra.statsJson.empty())
        writeStatsJson(ra.statsJson, facts, stats, img.width, img.height, nThreads, scene.film.output);
    if (!ra.quiet && gpuRenderer) {
        const GpuRenderer::Facts& f = gpuRenderer->facts();
        std::fprintf(stderr, "brume: %dx%d in %.3f s on the gpu (frame %.2f ms, readback %.2f ms) -> %s\n", img.width, img.height,
                     stats.seconds, 1e3 * f.lastFrameSeconds, 1e3 * f.lastReadbackSeconds, scene.film.output.c_str());
    } else if (!ra.quiet) {
        std::string samples = scene.integrator.type == IntegratorType::March
                                  ? ", " + human(double(stats.samples)) + " samples"
                                  : std::string();
        samples += ", " + human(double(stats.shadowRays)) + " shadow rays, " + human(double(stats.inscatter)) +
                   " scatter events, " + human(double(stats.emissionLookups)) + " emission lookups, " +
                   human(double(stats.colorLookups)) + " colour lookups";
        if (stats.inscatterLimited)
            samples += ", " + human(double(stats.inscatterLimited)) + " in-scattering pieces at the refinement limit";
        if (stats.cacheRays)
            samples += " (+" + human(double(stats.cacheRays)) + " building the transmittance cache in " +
                       std::to_string(stats.cacheSeconds).substr(0, 5) + " s)";
        std::fprintf(stderr, "brume: %dx%d in %.3f s (%d threads): %s rays, %s cells (%s cells/s)%s -> %s\n",
                     img.width, img.height, stats.seconds, nThreads, human(double(stats.rays)).c_str(),
                     human(double(stats.cells)).c_str(), human(double(stats.cells) / std::max(stats.seconds, 1e-9)).c_str(),
                     samples.c_str(), scene.film.output.c_str());
    }
    return 0;
}

} // namespace

} // namespace brume
