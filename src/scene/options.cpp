#include "brume/scene/options.h"
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/scene/transfer.h"

#include <array>
#include <sstream>

namespace brume {

namespace {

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


const char* kOutput = "Output and volume";
const char* kCamera = "Camera (default: perspective on +z of the volume's centre, looking at it, whole volume in view; a volume thin along x or y is seen face on)";
const char* kMedium = "Medium (applied to every volume of a scene)";
const char* kLights = "Lights (given here, they replace the scene file's lights of that kind)";
const char* kIntegration = kIntegrationGroup;
const char* kTransfer = "Transfer function (direct volume rendering: colour and opacity from the value)";

const std::vector<SceneOption> kSceneOptions = {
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

} // namespace

const std::vector<SceneOption>& sceneOptions() { return kSceneOptions; }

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


} // namespace brume
