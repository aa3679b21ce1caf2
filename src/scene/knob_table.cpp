// Every knob of a scene: its key in the scene file, its option, its type, help and what it sets
// (scene/knobs.h). The scene file's sections in the order they apply; an option's place in its --help
// group is its place here.
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "brume/scene/knobs.h"
#include "brume/scene/transfer.h"

#include <sstream>

namespace brume {

namespace {

const char* kOutput = "Output and volume";
const char* kCamera = "Camera (default: perspective on +z of the volume's centre, looking at it, whole volume in view; a volume thin along x or y is seen face on)";
const char* kMedium = "Medium (applied to every volume of a scene)";
const char* kLights = "Lights (given here, they replace the scene file's lights of that kind)";
const char* kTransfer = "Transfer function (direct volume rendering: colour and opacity from the value)";
const char* kIntegration = kIntegrationGroup;
const char* kReading = "Reading the input (any format brume convert reads; see docs/convert.md)";

using T = KnobType;

Knob knob(KnobType type, const char* key, const char* option = nullptr, const char* value = "", const char* help = "")
{
    Knob k;
    k.type = type;
    k.key = key;
    k.option = option;
    k.value = value;
    k.help = help;
    return k;
}

// An object whose knobs set what `at` returns for its parent's target; an array of such objects, `at`
// appending one.
Knob object(KnobType type, const char* key, std::function<KnobTarget(KnobTarget)> at, std::vector<Knob> knobs)
{
    Knob k = knob(type, key);
    k.at = std::move(at);
    k.knobs = std::move(knobs);
    return k;
}

template <class From>
From* as(KnobTarget t) { return std::get<From*>(t); }

void replaceLights(SceneDesc& s, bool environment)
{
    std::vector<LightDesc> kept;
    for (const LightDesc& l : s.lights)
        if ((l.type == LightDesc::Type::Environment) != environment) kept.push_back(l);
    s.lights = kept;
}

bool endsWithJson(const std::string& t) { return t.size() > 5 && t.compare(t.size() - 5, 5, ".json") == 0; }

std::vector<Knob> materialKnobs()
{
    return {
        knob(T::Color, "color").sets<SurfaceMaterial>([](const KnobValue& v, SurfaceMaterial& m) { m.color = v.vec3(); }),
        knob(T::Number, "specular").sets<SurfaceMaterial>([](const KnobValue& v, SurfaceMaterial& m) { m.specular = v.number(); }),
        knob(T::Number, "shininess").sets<SurfaceMaterial>([](const KnobValue& v, SurfaceMaterial& m) { m.shininess = v.number(); }),
        knob(T::Flag, "holdout").sets<SurfaceMaterial>([](const KnobValue& v, SurfaceMaterial& m) { m.holdout = v.flag; }),
    };
}

Knob camera()
{
    return object(T::Object, "camera", [](KnobTarget t) { return t; }, {
        object(T::Array, "keys", [](KnobTarget t) -> KnobTarget { return &as<SceneDesc>(t)->camera.keys.emplace_back(); }, {
            knob(T::Number, "frame").needed().sets<CameraKey>([](const KnobValue& v, CameraKey& k) { k.frame = v.number(); }),
            knob(T::Numbers, "eye").counted(3).needed().sets<CameraKey>([](const KnobValue& v, CameraKey& k) { k.eye = v.vec3(); }),
            knob(T::Numbers, "look_at").counted(3).needed().sets<CameraKey>([](const KnobValue& v, CameraKey& k) { k.lookAt = v.vec3(); }),
            knob(T::Numbers, "up").counted(3).sets<CameraKey>([](const KnobValue& v, CameraKey& k) { k.up = v.vec3(); }),
            knob(T::Number, "fov_deg").sets<CameraKey>([](const KnobValue& v, CameraKey& k) { k.fovDeg = v.number(); }),
        }).notEmpty(),
        knob(T::Choice, "type", "--camera", "persp|ortho", "projection").of({{"persp", "perspective"}, {"ortho", "orthographic"}}).defaults("persp")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.type = v.choice == 0 ? CameraType::Perspective : CameraType::Orthographic; }),
        knob(T::Numbers, "eye", "--eye", "X,Y,Z", "camera position (world units)").counted(3).defaults("framed")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.eye = v.vec3(); }),
        knob(T::Numbers, "look_at", "--look-at", "X,Y,Z", "point the camera looks at").counted(3).defaults("the volume's centre")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.lookAt = v.vec3(); }),
        knob(T::Numbers, "up", "--up", "X,Y,Z", "up direction").counted(3).defaults("0,1,0 (0,0,1 where a volume thin along x or y is seen face on)")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.up = v.vec3(); }),
        knob(T::Number, "fov_deg", "--fov", "DEG", "horizontal field of view, perspective").defaults("40")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.fovDeg = v.number(); }),
        knob(T::Number, "ortho_width", "--ortho-width", "W", "horizontal extent of the view in world units, orthographic").defaults("framed")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.orthoWidth = v.number(); }),
    });
}

Knob film()
{
    return object(T::Object, "film", [](KnobTarget t) { return t; }, {
        knob(T::Integer, "width").range(1, 32768).sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.width = int(v.integer()); }),
        knob(T::Integer, "height").range(1, 32768).sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.camera.height = int(v.integer()); }),
        knob(T::Text, "output", "-o,--output", "FILE", "image to write (.exr or .png); required unless the scene names one")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.film.output = v.text; }),
        knob(T::Text, nullptr, "--res", "WxH", "image size in pixels").defaults("1280x720").sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
            const auto r = parseResolution(v.text, v.where);
            s.camera.width = r[0];
            s.camera.height = r[1];
        }),
        knob(T::Numbers, "background", "--background", "R,G,B,A", "colour behind the volume, straight alpha").counted(4).defaults("0,0,0,0")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.film.background = {v.numbers[0], v.numbers[1], v.numbers[2], v.numbers[3]}; }),
        knob(T::Names, "aovs", "--aov", "LAYER,...",
             "extra EXR layers (docs/production.md): depth (depth.Z: along the view to where the transmittance falls to 1/2, "
             "or the first surface; infinite where neither), normal (N.X/Y/Z at the first surface), position (P.X/Y/Z at the "
             "depth point), transmittance, emission, direct (light scattered or reflected once), indirect (the random walks' "
             "further bounces), albedo (.R/G/B each), samples (samples.Y: segments and samples per pixel); beauty and alpha "
             "are the main R, G, B, A")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.film.aovs = v.names; }),
    });
}

Knob reading()
{
    return object(T::Object, "read", [](KnobTarget t) -> KnobTarget { return &as<VolumeDesc>(t)->read; }, {
        knob(T::Choice, "from", "--from", "FORMAT", "vdb, nvdb, nifti, nrrd, mrc, dicom, metaimage, vtk, vti, cube, raw or mesh, where neither the extension nor the content says")
            .of({{"vdb"}, {"nvdb"}, {"nifti"}, {"nrrd"}, {"mrc"}, {"dicom"}, {"metaimage"}, {"vtk"}, {"vti"}, {"cube"}, {"raw"}, {"mesh"}})
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.from = v.text; }),
        knob(T::Integers, "dims", "--dims", "X,Y,Z", "raw: the array's size").counted(3).range(1, 65536)
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { for (int k = 0; k < 3; ++k) o.dims[k] = int(v.numbers[size_t(k)]); }),
        knob(T::Text, "type", "--type", "T", "raw: u8, i8, u16, i16, u32, i32, u64, i64, f32 or f64")
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.type = v.text; }),
        knob(T::Choice, "endian", "--endian", "little|big", "raw: byte order (default little)").of({{"little"}, {"big"}})
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.bigEndian = v.choice == 1; }),
        knob(T::Integer, "header_bytes", "--header-bytes", "N", "raw: bytes to skip before the array (a header brume does not read)").range(0, double(1LL << 50))
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.headerBytes = (unsigned long long)v.integer(); }),
        knob(T::Numbers, "spacing", "--spacing", "SX,SY,SZ", "raw: voxel size per axis (default --voxel-size)").counted(3).positiveOnly()
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { for (int k = 0; k < 3; ++k) o.spacing[k] = v.numbers[size_t(k)]; }),
        knob(T::Numbers, "origin", "--origin", "X,Y,Z", "raw: the first voxel's centre (default 0,0,0)").counted(3)
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) {
                for (int k = 0; k < 3; ++k) o.origin[k] = v.numbers[size_t(k)];
                o.hasOrigin = true;
            }),
        knob(T::Text, "series", "--series", "UID", "DICOM: the series to read where a folder holds several (info lists them)")
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.series = v.text; }),
        knob(T::Number, "voxel_size", "--voxel-size", "S", "raw: voxel size (default 1); meshes: voxel size (default: diagonal / 256); point grids: the voxel size they are rasterised at (default: their own)")
            .positiveOnly().sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.voxelSize = v.number(); }),
        knob(T::Number, "half_width", "--half-width", "W", "meshes: narrow band half width in voxels (default 3)").range(1, 100)
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.halfWidth = v.number(); }),
        knob(T::Flag, "fog", "--fog", "", "meshes: a fog volume (density 1 inside, a ramp across the band)")
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.fog = v.flag; }),
        knob(T::Flag, "volume_check", "--no-volume-check", "", "meshes: accept a conversion that does not enclose the closed mesh's volume (by default it fails and, for convert, writes nothing)")
            .gives(false).sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.checkVolume = v.flag; }),
        knob(T::Number, "point_radius", "--point-radius", "R", "point grids without a 'pscale' attribute: each point a sphere of world radius R (default: each point goes into the voxel that holds it)")
            .positiveOnly().sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.pointRadius = v.number(); }),
        knob(T::Number, "point_density", "--point-density", "D", "point grids without a 'density' attribute: each point's density (default 1)")
            .positiveOnly().sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.pointDensity = v.number(); }),
        knob(T::Flag, "keep_nan", "--keep-nan", "", "dense volumes: keep NaN and infinite values (default: refuse the file)")
            .sets<InputOptions>([](const KnobValue& v, InputOptions& o) { o.keepNaN = v.flag; }),
    });
}

// Sets a colour coefficient of the medium: given, so none is chosen from the volume.
template <glm::dvec3 MediumDesc::*field>
void coefficient(const KnobValue& v, VolumeDesc& d)
{
    d.medium.*field = v.vec3();
    d.medium.coefficientsGiven = true;
}

Knob shading()
{
    auto factor = [](const char* key, double ShadingDesc::*field) {
        Knob k = knob(T::Number, key);
        k.target = int(KnobTarget(static_cast<VolumeDesc*>(nullptr)).index());
        k.apply = [field](const KnobValue& v, KnobTarget t) { as<VolumeDesc>(t)->medium.shading.*field = v.number(); };
        return k;
    };
    return object(T::Object, "shading", [](KnobTarget t) { as<VolumeDesc>(t)->medium.shading.on = true; return t; }, {
        knob(T::Choice, nullptr, "--shade", "on|off",
             "on: Blinn-Phong shading of --tf's colour with the scene's lights (a headlight where there are none), the "
             "field's gradient as the normal, blended in by its magnitude (docs/transfer-functions.md)").of({{"off"}, {"on"}}).defaults("off")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.shading.on = v.choice == 1; }),
        factor("ambient", &ShadingDesc::ambient),
        factor("diffuse", &ShadingDesc::diffuse),
        factor("specular", &ShadingDesc::specular),
        factor("shininess", &ShadingDesc::shininess),
        knob(T::Text, nullptr, "--shade-factors", "KA,KD,KS,N", "ambient, diffuse and specular factors and the shininess").defaults("0.2,0.8,0.3,24")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                const auto f = parseList(v.text, v.where);
                if (f.size() != 4 || f[0] < 0 || f[1] < 0 || f[2] < 0 || f[3] < 0)
                    throw ValueError(v.where + ": expected four numbers KA,KD,KS,N, none negative, got '" + v.text + "'");
                ShadingDesc& sh = d.medium.shading;
                sh.on = true;
                sh.ambient = f[0];
                sh.diffuse = f[1];
                sh.specular = f[2];
                sh.shininess = f[3];
            }),
        knob(T::Choice, "normals", "--shade-normals", "smooth|exact",
             "trilinear normals: smooth (central differences at the voxels, interpolated, as VTK) or exact (the interpolant's "
             "own gradient, which jumps across cell faces)").of({{"smooth"}, {"exact"}}).defaults("smooth")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                d.medium.shading.on = true;
                d.medium.shading.smoothNormals = v.choice == 0;
            }),
        knob(T::Number, "gradient_scale", "--shade-gradient", "G", "the gradient magnitude (value per world unit) shaded fully; weaker gradients are blended "
             "towards the unshaded colour").positiveOnly().defaults("a tenth of the largest value per voxel")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                d.medium.shading.on = true;
                d.medium.shading.gradientScale = v.number();
            }),
    });
}

Knob isosurfaces()
{
    return object(T::Array, "isosurfaces", [](KnobTarget t) -> KnobTarget {
        MediumDesc& m = as<VolumeDesc>(t)->medium;
        m.coefficientsGiven = true;
        return &m.isosurfaces.emplace_back();
    }, {
        knob(T::Number, "value").needed().sets<IsoSurface>([](const KnobValue& v, IsoSurface& i) { i.value = v.number(); }),
        knob(T::Color, "color").sets<IsoSurface>([](const KnobValue& v, IsoSurface& i) { i.color = v.vec3(); }),
        knob(T::Number, "opacity").sets<IsoSurface>([](const KnobValue& v, IsoSurface& i) { i.opacity = v.number(); }),
    }).notEmpty();
}

Knob medium()
{
    return object(T::Object, "medium", [](KnobTarget t) { return t; }, {
        knob(T::Color, "sigma_a", "--sigma-a", "R,G,B", "absorption per unit density per world unit; one number means grey").in(kMedium)
            .defaults("chosen from the volume").sets<VolumeDesc>(coefficient<&MediumDesc::sigmaA>),
        knob(T::Color, "emission", "--emission", "R,G,B", "emitted radiance per unit density per world unit").in(kMedium).defaults("0")
            .sets<VolumeDesc>(coefficient<&MediumDesc::emission>),
        knob(T::Number, "density_scale", "--density-scale", "S", "multiplies the grid's values").in(kMedium).defaults("1")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                d.medium.densityScale = v.number();
                d.medium.coefficientsGiven = true;
            }),
        knob(T::Color, "sigma_s", "--sigma-s", "R,G,B", "scattering per unit density per world unit").in(kMedium).defaults("chosen from the volume")
            .sets<VolumeDesc>(coefficient<&MediumDesc::sigmaS>),
        knob(T::Number, "g", "--g", "G", "Henyey-Greenstein asymmetry in [-1, 1] (0: isotropic)").in(kMedium).defaults("0")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.g = v.number(); }),
        knob(T::Text, "emission_grid").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.emissionGrid = v.text; }),
        knob(T::Number, "emission_scale").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.emissionScale = v.number(); }),
        knob(T::Text, "temperature_grid").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.temperatureGrid = v.text; }),
        knob(T::Number, "temperature_scale").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.temperatureScale = v.number(); }),
        knob(T::Number, "temperature_offset").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.temperatureOffset = v.number(); }),
        knob(T::Text, "color_grid").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.colorGrid = v.text; }),
        knob(T::Text, "velocity_grid", "--velocity", "NAME", "vec3 grid of velocities (world units per second) that moves the volume under --motion-blur").in(kOutput)
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.velocityGrid = v.text; }),
        knob(T::Text, "transfer_function", "--tf", "SPEC|FILE.json",
             "colour and opacity over the value, piecewise linear: \"v:r,g,b,a;v:r,g,b,a;...\" (a point may be v:a, white), a "
             "3D Slicer preset (CT-AAA, CT-Bone, CT-Soft-Tissue, MR-Angio, MR-Default), a colormap (gray, viridis, magma, "
             "inferno, plasma, cividis: across --tf-range, extinction rising to 0.5 per world unit) or a JSON file {\"unit_distance\": d0, \"points\": [[v, r, g, b, a], ...]}; opacity is extinction per world unit "
             "unless a unit distance is given (docs/transfer-functions.md)")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                // The inline form, or a .json file (in a scene file, beside it).
                const std::string& t = v.text;
                d.medium.transfer = endsWithJson(t) ? readTransferFunctionFile(t[0] == '/' ? t : v.folder + t) : parseTransferFunction(t, v.where);
                d.medium.coefficientsGiven = true;
            }),
        knob(T::Choice, "classification", "--classify", "post|pre",
             "post: interpolate the value, then apply --tf; pre: apply --tf at the voxels and interpolate extinction and "
             "associated colour (docs/transfer-functions.md)").of({{"post"}, {"pre"}}).defaults("post")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.preClassify = v.choice == 1; }),
        shading(),
        isosurfaces(),
        knob(T::Numbers, nullptr, "--iso", "V[,V...]",
             "isosurfaces at the values V (positive, increasing): each ray's crossings of the reconstructed field, exact "
             "(the cubic's roots in trilinear cells, voxel faces with nearest), shaded with the scene's lights or a headlight "
             "(docs/isosurfaces-and-slices.md)")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                d.medium.isosurfaces.clear();
                for (double x : v.numbers) d.medium.isosurfaces.emplace_back().value = x;
                d.medium.coefficientsGiven = true;
            }),
        knob(T::Text, nullptr, "--iso-color", "R,G,B[;R,G,B...]", "the isosurfaces' colours, one for all or one per value").defaults("0.75,0.75,0.75")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                std::vector<glm::dvec3> colours;
                std::stringstream ss(v.text);
                for (std::string item; std::getline(ss, item, ';');) {
                    const auto c = parseList(item, v.where);
                    if (c.size() != 3 || c[0] < 0 || c[1] < 0 || c[2] < 0)
                        throw ValueError(v.where + ": expected R,G,B (not negative), got '" + item + "'");
                    colours.push_back({c[0], c[1], c[2]});
                }
                std::vector<IsoSurface>& isos = d.medium.isosurfaces;
                if (isos.empty()) throw ValueError(v.where + ": give --iso first");
                if (colours.size() != 1 && colours.size() != isos.size()) throw ValueError(v.where + ": one colour, or one per --iso value");
                for (size_t k = 0; k < isos.size(); ++k) isos[k].color = colours[colours.size() == 1 ? 0 : k];
            }),
        knob(T::Numbers, nullptr, "--iso-opacity", "A[,A...]", "the isosurfaces' opacities in (0, 1], one for all or one per value").defaults("1")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                std::vector<IsoSurface>& isos = d.medium.isosurfaces;
                const std::vector<double>& a = v.numbers;
                if (isos.empty()) throw ValueError(v.where + ": give --iso first");
                if (a.size() != 1 && a.size() != isos.size()) throw ValueError(v.where + ": one opacity, or one per --iso value");
                for (size_t k = 0; k < isos.size(); ++k) isos[k].opacity = a[a.size() == 1 ? 0 : k];
            }),
        knob(T::Text, "gradient_opacity", "--tf-gradient", "G:A;G:A;...",
             "VTK's gradient opacity: a factor A in [0, 1] over the gradient magnitude G (value per world unit), piecewise "
             "linear, multiplying --tf's extinction at each sample (march or slices)")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.medium.gradientOpacity = parseGradientOpacity(v.text, v.where); }),
        knob(T::Numbers, nullptr, "--tf-range", "LO,HI", "the values a colormap spans (its 0..1)").counted(2).defaults("the data's value range")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                if (!(v.numbers[1] > v.numbers[0])) throw ValueError(v.where + ": expected LO,HI with LO < HI, got '" + v.text + "'");
                std::optional<TransferFunction>& tf = d.medium.transfer;
                if (!tf || !tf->relative) throw ValueError(v.where + ": applies to a colormap (--tf gray, viridis, magma, inferno, plasma or cividis)");
                tf->rangeGiven = true;
                tf->rangeLo = v.numbers[0];
                tf->rangeHi = v.numbers[1];
            }),
        knob(T::Number, nullptr, "--tf-unit-distance", "D",
             "opacity is per distance D (world units), as VTK's ScalarOpacityUnitDistance: extinction -ln(1 - a) / D, so a step "
             "of length d has opacity 1 - (1 - a)^(d / D)").defaults("0: opacity is extinction")
            .sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) {
                if (!d.medium.transfer) throw ValueError(v.where + ": no transfer function (give --tf)");
                d.medium.transfer->unitDistance = v.number();
                validateTransferFunction(*d.medium.transfer, v.where);
            }),
    });
}

Knob volumes()
{
    return object(T::Array, "volumes", [](KnobTarget t) -> KnobTarget { return &as<SceneDesc>(t)->volumes.emplace_back(); }, {
        knob(T::Path, "file").needed().sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.file = v.text; }),
        knob(T::Text, "grid", "--grid", "NAME|#I", "grid to render: by name (the first of that name), or #I the I-th grid of the file as brume info numbers them")
            .in(kOutput).defaults("the first float grid").sets<VolumeDesc>([](const KnobValue& v, VolumeDesc& d) { d.grid = v.text; }),
        reading().in(kReading),
        medium(),
    });
}

Knob lights()
{
    return object(T::Array, "lights", [](KnobTarget t) -> KnobTarget { return &as<SceneDesc>(t)->lights.emplace_back(); }, {
        knob(T::Choice, "type").needed().of({{"directional"}, {"point"}, {"environment"}}).sets<LightDesc>([](const KnobValue& v, LightDesc& l) {
            l.type = v.choice == 0 ? LightDesc::Type::Directional : v.choice == 1 ? LightDesc::Type::Point : LightDesc::Type::Environment;
        }),
        knob(T::Numbers, "direction").counted(3).forType("directional").sets<LightDesc>([](const KnobValue& v, LightDesc& l) { l.direction = v.vec3(); }),
        knob(T::Numbers, "position").counted(3).forType("point").needed().sets<LightDesc>([](const KnobValue& v, LightDesc& l) { l.position = v.vec3(); }),
        knob(T::Color, "color").sets<LightDesc>([](const KnobValue& v, LightDesc& l) { l.color = v.vec3(); }),
        knob(T::Number, "intensity").sets<LightDesc>([](const KnobValue& v, LightDesc& l) { l.intensity = v.number(); }),
        knob(T::Text, nullptr, "--light", "DX,DY,DZ[,R,G,B]", "a directional light travelling along D with irradiance R,G,B (default 1); repeatable")
            .in(kLights).repeated().sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                if (v.index == 0) replaceLights(s, false);
                const auto n = parseList(v.text, v.where);
                if (n.size() != 3 && n.size() != 6) throw ValueError(v.where + ": expected DX,DY,DZ or DX,DY,DZ,R,G,B, got '" + v.text + "'");
                LightDesc& l = s.lights.emplace_back();
                l.direction = {n[0], n[1], n[2]};
                if (n.size() == 6) l.color = {n[3], n[4], n[5]};
            }),
        knob(T::Color, nullptr, "--env", "R,G,B", "a constant environment of radiance R,G,B, seen behind the volume").in(kLights)
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                replaceLights(s, true);
                LightDesc& l = s.lights.emplace_back();
                l.type = LightDesc::Type::Environment;
                l.color = v.vec3();
            }),
    });
}

Knob integrator()
{
    Knob k = object(T::Object, "integrator", [](KnobTarget t) { return t; }, {
        knob(T::Choice, "blend", "--blend", "composite|max|min|average",
             "composite: the emission-absorption integral; max: maximum intensity projection, the largest value along each ray; "
             "min: the smallest, average: the mean value of the data each ray crosses (all exact; through --tf if given, else "
             "grey)").of({{"composite"}, {"max"}, {"min"}, {"average"}}).defaults("composite")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                const Blend b[] = {Blend::Composite, Blend::Maximum, Blend::Minimum, Blend::Average};
                s.integrator.blend = b[v.choice];
            }),
        knob(T::Choice, "order", "--order", "front-to-back|back-to-front",
             "compositing order: front to back (with early termination) or back to front (every piece, from the far end); "
             "the same image to rounding").of({{"front-to-back"}, {"back-to-front"}}).defaults("front-to-back")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.backToFront = v.choice == 1; }),
        knob(T::Choice, "type", "--integrator", "exact|march|preintegrated|slices",
             "exact: closed form per cell along a hierarchical DDA; march: fixed steps with a jittered start; preintegrated: "
             "segments of --step voxels read from a pre-integration table (one volume, no lights); slices: the march's "
             "samples in object order, view-aligned planes composited back to front (no lights)")
            .of({{"exact"}, {"march"}, {"preintegrated"}, {"slices"}}).defaults("exact")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                const IntegratorType t[] = {IntegratorType::Exact, IntegratorType::March, IntegratorType::PreIntegrated, IntegratorType::Slices};
                s.integrator.type = t[v.choice];
            }),
        knob(T::Choice, "filter", "--filter", "nearest|trilinear", "density reconstruction").of({{"nearest"}, {"trilinear"}}).defaults("trilinear")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.filter = v.choice == 0 ? Filter::Nearest : Filter::Trilinear; }),
        knob(T::Number, "step", "--step", "S", "march step, pre-integrated segment or slice spacing, in voxels").defaults("1")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.step = v.number(); }),
        knob(T::Integer, "table_size", "--table-size", "N", "pre-integration table entries per axis (2 to 4096)").range(2, 4096).defaults("256")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.tableSize = int(v.integer()); }),
        knob(T::Integer, "bounces", "--bounces", "N", "multiple scattering: scattering events per path (0: none)").range(0, 1000).defaults("0")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.bounces = int(v.integer()); }),
        knob(T::Choice, "majorant", "--majorant", "tree|global",
             "random walks: free paths against the tree's per-node majorants (empty space skipped) or, as an ablation, one "
             "majorant for the whole grid (its largest value over its whole box)").of({{"tree"}, {"global"}}).defaults("tree")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.globalMajorant = v.choice == 1; }),
        knob(T::Integer, "spp", "--spp", "N", "samples per pixel of the random walks, stratified").range(1, 1 << 20).defaults("1")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.spp = int(v.integer()); }),
        knob(T::Integer, "shadow_cache_stride", "--shadow-cache-stride", "S",
             "the transmittance cache holds every S-th voxel (1, 2, 4 or 8), S^3 times cheaper to build, interpolated between (implies --shadow-cache)")
            .range(1, 8).defaults("1").sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                if (8 % v.integer()) throw ValueError(v.where + ": expected 1, 2, 4 or 8, got " + std::to_string(v.integer()));
                s.integrator.shadowCache = true;
                s.integrator.shadowCacheStride = int(v.integer());
            }),
        knob(T::Choice, "shadow_cache_build", "--shadow-cache-build", "sweep|rays",
             "how the transmittance cache is built: sweep (each point from its upstream neighbours along the light, one short "
             "exact piece each) or rays (an exact shadow ray from every point, slower, exact to float storage) (implies "
             "--shadow-cache)").of({{"sweep"}, {"rays"}}).defaults("sweep")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                s.integrator.shadowCache = true;
                s.integrator.shadowCacheBuild = v.choice == 1 ? CacheBuild::Rays : CacheBuild::Sweep;
            }),
        knob(T::Flag, "shadow_cache", "--shadow-cache", "", "lights (directional and point) read a per-voxel transmittance cache built once, kept across a turntable's frames")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.shadowCache = v.flag; }),
        knob(T::Flag, nullptr, "--no-shadow-cache", "", "exact shadow rays even where the scene asks for the cache").gives(false)
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.shadowCache = v.flag; }),
        knob(T::Number, "shadow_step", "--shadow-step", "S",
             "march shadow rays at S voxels (jittered) instead of integrating them exactly (faster; interpolation error instead of exact shadow rays)")
            .defaults("0: exact").sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.shadowStep = v.number(); }),
        knob(T::Number, "threshold", "--threshold", "T", "stop a ray once its transmittance is below T in every channel").defaults("1e-6")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.threshold = v.number(); }),
        knob(T::Integer, "seed", "--seed", "N", "seed of the march's jitter and the random walks").range(0, 9007199254740991.0).defaults("0")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.integrator.seed = uint64_t(v.integer()); }),
    });
    k.group = kIntegration;
    return k;
}

Knob slicePlane()
{
    Knob k = object(T::Object, "slice_plane", [](KnobTarget t) { as<SceneDesc>(t)->slicePlane = SlicePlaneDesc{}; return t; }, {
        knob(T::Numbers, nullptr, "--slice-plane", "PX,PY,PZ,NX,NY,NZ",
             "a slice plane drawn inside the render (as ParaView's slice): the first volume's value on the plane through P "
             "with normal N, coloured by --tf's colour or a grey ramp over the values, composited where each ray crosses it "
             "(exact integrator)").counted(6).sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                SlicePlaneDesc& sp = s.slicePlane ? *s.slicePlane : s.slicePlane.emplace();
                sp.point = {v.numbers[0], v.numbers[1], v.numbers[2]};
                sp.normal = {v.numbers[3], v.numbers[4], v.numbers[5]};
            }),
        knob(T::Numbers, "point").counted(3).sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.slicePlane->point = v.vec3(); }),
        knob(T::Numbers, "normal").counted(3).sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.slicePlane->normal = v.vec3(); }),
        knob(T::Number, "opacity", "--slice-opacity", "A", "the slice plane's opacity in (0, 1]").defaults("1")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                if (!s.slicePlane) throw ValueError(v.where + ": give --slice-plane first");
                s.slicePlane->opacity = v.number();
            }),
    });
    k.group = kTransfer;
    return k;
}

Knob meshes()
{
    return object(T::Array, "meshes", [](KnobTarget t) -> KnobTarget { return &as<SceneDesc>(t)->meshes.emplace_back(); }, {
        knob(T::Path, "file").needed().sets<MeshDesc>([](const KnobValue& v, MeshDesc& m) { m.file = v.text; }),
        knob(T::Color, "scale").sets<MeshDesc>([](const KnobValue& v, MeshDesc& m) { m.scale = v.vec3(); }),
        knob(T::Numbers, "rotate_deg").counted(3).sets<MeshDesc>([](const KnobValue& v, MeshDesc& m) { m.rotateDeg = v.vec3(); }),
        knob(T::Numbers, "translate").counted(3).sets<MeshDesc>([](const KnobValue& v, MeshDesc& m) { m.translate = v.vec3(); }),
        object(T::Object, "material", [](KnobTarget t) -> KnobTarget { return &as<MeshDesc>(t)->material; }, materialKnobs()),
        knob(T::Choice, "normals").of({{"smooth"}, {"flat"}}).sets<MeshDesc>([](const KnobValue& v, MeshDesc& m) { m.flat = v.choice == 1; }),
    });
}

Knob ground()
{
    return object(T::Object, "ground", [](KnobTarget t) { as<SceneDesc>(t)->ground = GroundDesc{}; return t; }, {
        knob(T::Number, "height").sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) { s.ground->height = v.number(); }),
        object(T::Object, "material", [](KnobTarget t) -> KnobTarget { return &as<SceneDesc>(t)->ground->material; }, materialKnobs()),
    });
}

Knob motionBlur()
{
    Knob k = object(T::Object, "motion_blur", [](KnobTarget t) { as<SceneDesc>(t)->motionBlur = MotionBlurDesc{}; return t; }, {
        knob(T::Numbers, "shutter", "--motion-blur", "OPEN,CLOSE",
             "motion blur over the shutter from OPEN to CLOSE frames around the frame (-0.25,0.25: 180 degrees): velocity grids "
             "(--velocity) move the volume, a keyframed camera moves along its keys").counted(2)
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                MotionBlurDesc& mb = s.motionBlur ? *s.motionBlur : s.motionBlur.emplace();  // over the scene's fps and samples
                mb.open = v.numbers[0];
                mb.close = v.numbers[1];
            }),
        knob(T::Integer, "samples", "--motion-samples", "N", "times per pixel spread over the shutter (with --motion-blur)").range(1, 4096).defaults("16")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                if (!s.motionBlur) throw ValueError(v.where + " goes with --motion-blur (or a scene's motion_blur)");
                s.motionBlur->samples = int(v.integer());
            }),
        knob(T::Number, "fps", "--fps", "F", "frames per second: velocities are per second, the shutter in frames (with --motion-blur)").defaults("24")
            .sets<SceneDesc>([](const KnobValue& v, SceneDesc& s) {
                if (!s.motionBlur) throw ValueError(v.where + " goes with --motion-blur (or a scene's motion_blur)");
                s.motionBlur->fps = v.number();
            }),
    });
    k.group = kIntegration;
    return k;
}

// Gives every knob without a group its object's.
void inherit(Knob& k, const char* group)
{
    if (!k.group) k.group = group;
    for (Knob& c : k.knobs) inherit(c, k.group);
}

} // namespace

const Knob& sceneKnobs()
{
    static const Knob root = [] {
        Knob r = object(T::Object, nullptr, [](KnobTarget t) { return t; },
                        {camera().in(kCamera), film().in(kOutput), volumes().in(kTransfer), lights().in(kLights), integrator(), slicePlane(),
                         meshes(), ground(), motionBlur()});
        inherit(r, kOutput);
        return r;
    }();
    return root;
}

const std::vector<const char*>& optionGroups()
{
    static const std::vector<const char*> groups = {kOutput, kCamera, kMedium, kLights, kTransfer, kIntegration, kReading};
    return groups;
}

} // namespace brume
