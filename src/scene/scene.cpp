#include "brume/scene/scene.h"
#include "brume/core/error.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace brume {
namespace {

using json = nlohmann::json;

// Reads typed values from a JSON object, naming the file and the key path in every error.
class Reader {
public:
    Reader(const std::string& file) : mFile(file) {}

    [[noreturn]] void fail(const std::string& key, const std::string& what) const
    {
        throw IoError(mFile + ": " + key + ": " + what);
    }

    void checkKeys(const json& obj, const std::string& path, const std::set<std::string>& allowed) const
    {
        if (!obj.is_object()) fail(path.empty() ? "(top level)" : path, "expected an object");
        for (auto it = obj.begin(); it != obj.end(); ++it)
            if (!allowed.count(it.key())) fail(join(path, it.key()), "unknown key");
    }

    static std::string join(const std::string& path, const std::string& key)
    {
        return path.empty() ? key : path + "." + key;
    }

    double number(const json& v, const std::string& key) const
    {
        if (!v.is_number()) fail(key, "expected a number");
        double d = v.get<double>();
        if (!std::isfinite(d)) fail(key, "expected a finite number");
        return d;
    }

    std::string string(const json& v, const std::string& key) const
    {
        if (!v.is_string()) fail(key, "expected a string");
        return v.get<std::string>();
    }

    glm::dvec3 vec3(const json& v, const std::string& key) const
    {
        if (!v.is_array() || v.size() != 3) fail(key, "expected an array of 3 numbers");
        return {number(v[0], key), number(v[1], key), number(v[2], key)};
    }

    // [r, g, b] or one number meaning grey.
    glm::dvec3 color(const json& v, const std::string& key) const
    {
        if (v.is_number()) return glm::dvec3(number(v, key));
        return vec3(v, key);
    }

    glm::dvec4 vec4(const json& v, const std::string& key) const
    {
        if (!v.is_array() || v.size() != 4) fail(key, "expected an array of 4 numbers");
        return {number(v[0], key), number(v[1], key), number(v[2], key), number(v[3], key)};
    }

    long integer(const json& v, const std::string& key, long lo, long hi) const
    {
        if (!v.is_number_integer()) fail(key, "expected an integer");
        long i = v.get<long>();
        if (i < lo || i > hi) fail(key, std::to_string(i) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return i;
    }

private:
    std::string mFile;
};

// A volume's "read" object: how its file is read, as render's and convert's input options say.
InputOptions readOptions(const Reader& rd, const json& r, const std::string& p)
{
    rd.checkKeys(r, p, {"from", "dims", "type", "endian", "voxel_size", "header_bytes", "spacing", "origin", "series", "half_width",
                        "fog", "volume_check", "point_radius", "point_density", "keep_nan"});
    InputOptions o;
    auto boolean = [&](const char* key) {
        if (!r[key].is_boolean()) rd.fail(p + "." + key, "expected true or false");
        return r[key].get<bool>();
    };
    auto positive = [&](const char* key) {
        double v = rd.number(r[key], p + "." + key);
        if (!(v > 0)) rd.fail(p + "." + key, "must be positive");
        return v;
    };
    if (r.contains("from")) {
        o.from = rd.string(r["from"], p + ".from");
        static const std::set<std::string> known = {"vdb", "nvdb", "nifti", "nrrd", "mrc", "dicom", "metaimage", "vtk", "vti", "cube", "raw", "mesh"};
        if (!known.count(o.from))
            rd.fail(p + ".from", "expected vdb, nvdb, nifti, nrrd, mrc, dicom, metaimage, vtk, vti, cube, raw or mesh, got \"" + o.from + "\"");
    }
    if (r.contains("dims")) {
        const json& d = r["dims"];
        if (!d.is_array() || d.size() != 3) rd.fail(p + ".dims", "expected an array of 3 integers");
        for (int k = 0; k < 3; ++k) o.dims[k] = int(rd.integer(d[size_t(k)], p + ".dims", 1, 65536));
    }
    if (r.contains("type")) o.type = rd.string(r["type"], p + ".type");
    if (r.contains("endian")) {
        std::string e = rd.string(r["endian"], p + ".endian");
        if (e != "little" && e != "big") rd.fail(p + ".endian", "expected \"little\" or \"big\"");
        o.bigEndian = e == "big";
    }
    if (r.contains("voxel_size")) o.voxelSize = positive("voxel_size");
    if (r.contains("header_bytes")) o.headerBytes = (unsigned long long)rd.integer(r["header_bytes"], p + ".header_bytes", 0, 1L << 50);
    if (r.contains("spacing")) {
        glm::dvec3 v = rd.vec3(r["spacing"], p + ".spacing");
        for (int k = 0; k < 3; ++k) {
            if (!(v[k] > 0)) rd.fail(p + ".spacing", "must be positive");
            o.spacing[k] = v[k];
        }
    }
    if (r.contains("origin")) {
        glm::dvec3 v = rd.vec3(r["origin"], p + ".origin");
        for (int k = 0; k < 3; ++k) o.origin[k] = v[k];
        o.hasOrigin = true;
    }
    if (r.contains("series")) o.series = rd.string(r["series"], p + ".series");
    if (r.contains("half_width")) {
        o.halfWidth = rd.number(r["half_width"], p + ".half_width");
        if (!(o.halfWidth >= 1 && o.halfWidth <= 100)) rd.fail(p + ".half_width", "must be in [1, 100] voxels");
    }
    if (r.contains("fog")) o.fog = boolean("fog");
    if (r.contains("volume_check")) o.checkVolume = boolean("volume_check");
    if (r.contains("point_radius")) o.pointRadius = positive("point_radius");
    if (r.contains("point_density")) o.pointDensity = positive("point_density");
    if (r.contains("keep_nan")) o.keepNaN = boolean("keep_nan");
    return o;
}

std::string folderOf(const std::string& path)
{
    size_t slash = path.rfind('/');
    return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

} // namespace

SceneDesc parseSceneText(const std::string& text, const std::string& file)
{
    json root;
    try {
        root = json::parse(text);
    } catch (const json::exception& e) {  // syntax errors, and numbers beyond a double (1e400)
        std::string msg = e.what();
        size_t colon = msg.find(": ");
        throw IoError(file + ": not valid JSON (" + (colon == std::string::npos ? msg : msg.substr(colon + 2)) + ")");
    }
    Reader rd(file);
    SceneDesc s;
    rd.checkKeys(root, "", {"camera", "film", "volumes", "lights", "integrator", "slice_plane", "meshes", "ground", "motion_blur"});
    auto material = [&](const json& m, const std::string& mp, SurfaceMaterial& out) {
        rd.checkKeys(m, mp, {"color", "specular", "shininess", "holdout"});
        if (m.contains("color")) out.color = rd.color(m["color"], mp + ".color");
        if (m.contains("specular")) out.specular = rd.number(m["specular"], mp + ".specular");
        if (m.contains("shininess")) out.shininess = rd.number(m["shininess"], mp + ".shininess");
        if (m.contains("holdout")) {
            if (!m["holdout"].is_boolean()) rd.fail(mp + ".holdout", "expected true or false");
            out.holdout = m["holdout"].get<bool>();
        }
    };
    if (root.contains("meshes")) {
        const json& ms = root["meshes"];
        if (!ms.is_array()) rd.fail("meshes", "expected an array");
        for (size_t i = 0; i < ms.size(); ++i) {
            const std::string p = "meshes[" + std::to_string(i) + "]";
            const json& m = ms[i];
            rd.checkKeys(m, p, {"file", "scale", "rotate_deg", "translate", "material", "normals"});
            MeshDesc md;
            if (!m.contains("file")) rd.fail(p + ".file", "missing");
            md.file = rd.string(m["file"], p + ".file");
            if (!md.file.empty() && md.file[0] != '/') md.file = folderOf(file) + md.file;
            if (m.contains("scale")) md.scale = rd.color(m["scale"], p + ".scale");
            if (m.contains("rotate_deg")) md.rotateDeg = rd.vec3(m["rotate_deg"], p + ".rotate_deg");
            if (m.contains("translate")) md.translate = rd.vec3(m["translate"], p + ".translate");
            if (m.contains("material")) material(m["material"], p + ".material", md.material);
            if (m.contains("normals")) {
                const std::string n = rd.string(m["normals"], p + ".normals");
                if (n != "smooth" && n != "flat") rd.fail(p + ".normals", "expected \"smooth\" or \"flat\", got \"" + n + "\"");
                md.flat = n == "flat";
            }
            s.meshes.push_back(md);
        }
    }
    if (root.contains("ground")) {
        const json& g = root["ground"];
        rd.checkKeys(g, "ground", {"height", "material"});
        GroundDesc gd;
        if (g.contains("height")) gd.height = rd.number(g["height"], "ground.height");
        if (g.contains("material")) material(g["material"], "ground.material", gd.material);
        s.ground = gd;
    }
    if (root.contains("motion_blur")) {
        const json& b = root["motion_blur"];
        rd.checkKeys(b, "motion_blur", {"shutter", "fps", "samples"});
        MotionBlurDesc mb;
        if (b.contains("shutter")) {
            const json& sh = b["shutter"];
            if (!sh.is_array() || sh.size() != 2) rd.fail("motion_blur.shutter", "expected [open, close] in frames");
            mb.open = rd.number(sh[0], "motion_blur.shutter");
            mb.close = rd.number(sh[1], "motion_blur.shutter");
        }
        if (b.contains("fps")) mb.fps = rd.number(b["fps"], "motion_blur.fps");
        if (b.contains("samples")) mb.samples = int(rd.integer(b["samples"], "motion_blur.samples", 1, 4096));
        s.motionBlur = mb;
    }
    if (root.contains("slice_plane")) {
        const json& p = root["slice_plane"];
        rd.checkKeys(p, "slice_plane", {"point", "normal", "opacity"});
        SlicePlaneDesc sp;
        if (p.contains("point")) sp.point = rd.vec3(p["point"], "slice_plane.point");
        if (p.contains("normal")) sp.normal = rd.vec3(p["normal"], "slice_plane.normal");
        if (p.contains("opacity")) sp.opacity = rd.number(p["opacity"], "slice_plane.opacity");
        s.slicePlane = sp;
    }

    if (root.contains("camera")) {
        const json& c = root["camera"];
        rd.checkKeys(c, "camera", {"type", "eye", "look_at", "up", "fov_deg", "ortho_width", "keys"});
        if (c.contains("keys")) {
            const json& ks = c["keys"];
            if (!ks.is_array() || ks.empty()) rd.fail("camera.keys", "expected a non-empty array of keys");
            for (size_t i = 0; i < ks.size(); ++i) {
                const std::string at = "camera.keys[" + std::to_string(i) + "]";
                const json& k = ks[i];
                rd.checkKeys(k, at, {"frame", "eye", "look_at", "up", "fov_deg"});
                if (!k.contains("frame") || !k.contains("eye") || !k.contains("look_at"))
                    rd.fail(at, "expected \"frame\", \"eye\" and \"look_at\"");
                CameraKey key;
                key.frame = rd.number(k["frame"], at + ".frame");
                key.eye = rd.vec3(k["eye"], at + ".eye");
                key.lookAt = rd.vec3(k["look_at"], at + ".look_at");
                if (k.contains("up")) key.up = rd.vec3(k["up"], at + ".up");
                if (k.contains("fov_deg")) key.fovDeg = rd.number(k["fov_deg"], at + ".fov_deg");
                if (!s.camera.keys.empty() && !(key.frame > s.camera.keys.back().frame))
                    rd.fail(at + ".frame", "expected frames in increasing order");
                s.camera.keys.push_back(key);
            }
        }
        if (c.contains("type")) {
            std::string t = rd.string(c["type"], "camera.type");
            if (t == "persp" || t == "perspective") s.camera.type = CameraType::Perspective;
            else if (t == "ortho" || t == "orthographic") s.camera.type = CameraType::Orthographic;
            else rd.fail("camera.type", "expected \"persp\" or \"ortho\", got \"" + t + "\"");
        }
        if (c.contains("eye")) s.camera.eye = rd.vec3(c["eye"], "camera.eye");
        if (c.contains("look_at")) s.camera.lookAt = rd.vec3(c["look_at"], "camera.look_at");
        if (c.contains("up")) s.camera.up = rd.vec3(c["up"], "camera.up");
        if (c.contains("fov_deg")) s.camera.fovDeg = rd.number(c["fov_deg"], "camera.fov_deg");
        if (c.contains("ortho_width")) s.camera.orthoWidth = rd.number(c["ortho_width"], "camera.ortho_width");
    }
    if (root.contains("film")) {
        const json& f = root["film"];
        rd.checkKeys(f, "film", {"width", "height", "output", "background", "aovs"});
        if (f.contains("width")) s.camera.width = int(rd.integer(f["width"], "film.width", 1, 32768));
        if (f.contains("height")) s.camera.height = int(rd.integer(f["height"], "film.height", 1, 32768));
        if (f.contains("output")) s.film.output = rd.string(f["output"], "film.output");
        if (f.contains("background")) s.film.background = rd.vec4(f["background"], "film.background");
        if (f.contains("aovs")) {
            if (!f["aovs"].is_array()) rd.fail("film.aovs", "expected an array of layer names");
            for (size_t i = 0; i < f["aovs"].size(); ++i) s.film.aovs.push_back(rd.string(f["aovs"][i], "film.aovs"));
        }
    }
    if (root.contains("volumes")) {
        const json& vs = root["volumes"];
        if (!vs.is_array()) rd.fail("volumes", "expected an array");
        for (size_t i = 0; i < vs.size(); ++i) {
            std::string p = "volumes[" + std::to_string(i) + "]";
            const json& v = vs[i];
            rd.checkKeys(v, p, {"file", "grid", "read", "medium"});
            VolumeDesc vd;
            if (!v.contains("file")) rd.fail(p + ".file", "missing");
            vd.file = rd.string(v["file"], p + ".file");
            if (!vd.file.empty() && vd.file[0] != '/') vd.file = folderOf(file) + vd.file;
            if (v.contains("grid")) vd.grid = rd.string(v["grid"], p + ".grid");
            if (v.contains("read")) vd.read = readOptions(rd, v["read"], p + ".read");
            if (v.contains("medium")) {
                const json& m = v["medium"];
                std::string mp = p + ".medium";
                rd.checkKeys(m, mp, {"sigma_a", "sigma_s", "g", "emission", "density_scale", "emission_grid", "emission_scale",
                                     "temperature_grid", "temperature_scale", "temperature_offset", "color_grid", "velocity_grid",
                                     "transfer_function", "classification", "shading", "gradient_opacity", "isosurfaces"});
                vd.medium.coefficientsGiven = m.contains("sigma_a") || m.contains("sigma_s") || m.contains("emission") ||
                                              m.contains("density_scale");
                if (m.contains("sigma_a")) vd.medium.sigmaA = rd.color(m["sigma_a"], mp + ".sigma_a");
                if (m.contains("sigma_s")) vd.medium.sigmaS = rd.color(m["sigma_s"], mp + ".sigma_s");
                if (m.contains("g")) vd.medium.g = rd.number(m["g"], mp + ".g");
                if (m.contains("emission")) vd.medium.emission = rd.color(m["emission"], mp + ".emission");
                if (m.contains("transfer_function")) {
                    // The inline form, or a .json file beside the scene.
                    const std::string key = mp + ".transfer_function", text = rd.string(m["transfer_function"], key);
                    const bool isFile = text.size() > 5 && text.compare(text.size() - 5, 5, ".json") == 0;
                    vd.medium.coefficientsGiven = true;
                    try {
                        vd.medium.transfer = isFile ? readTransferFunctionFile(text[0] == '/' ? text : folderOf(file) + text)
                                                  : parseTransferFunction(text, file + ": " + key);
                    } catch (const ValueError& e) {
                        throw IoError(e.what());
                    }
                }
                if (m.contains("isosurfaces")) {
                    const json& list = m["isosurfaces"];
                    const std::string ip = mp + ".isosurfaces";
                    if (!list.is_array() || list.empty()) rd.fail(ip, "expected a non-empty array of {\"value\", \"color\", \"opacity\"}");
                    for (size_t i = 0; i < list.size(); ++i) {
                        const std::string q = ip + "[" + std::to_string(i) + "]";
                        rd.checkKeys(list[i], q, {"value", "color", "opacity"});
                        IsoSurface iso;
                        if (!list[i].contains("value")) rd.fail(q, "needs a value");
                        iso.value = rd.number(list[i]["value"], q + ".value");
                        if (list[i].contains("color")) iso.color = rd.color(list[i]["color"], q + ".color");
                        if (list[i].contains("opacity")) iso.opacity = rd.number(list[i]["opacity"], q + ".opacity");
                        vd.medium.isosurfaces.push_back(iso);
                    }
                    vd.medium.coefficientsGiven = true;
                }
                if (m.contains("gradient_opacity")) {
                    const std::string key = mp + ".gradient_opacity";
                    try {
                        vd.medium.gradientOpacity = parseGradientOpacity(rd.string(m["gradient_opacity"], key), file + ": " + key);
                    } catch (const ValueError& e) {
                        throw IoError(e.what());
                    }
                }
                if (m.contains("shading")) {
                    const json& sh = m["shading"];
                    const std::string sp = mp + ".shading";
                    rd.checkKeys(sh, sp, {"ambient", "diffuse", "specular", "shininess", "gradient_scale", "normals"});
                    ShadingDesc& d = vd.medium.shading;
                    d.on = true;
                    if (sh.contains("ambient")) d.ambient = rd.number(sh["ambient"], sp + ".ambient");
                    if (sh.contains("diffuse")) d.diffuse = rd.number(sh["diffuse"], sp + ".diffuse");
                    if (sh.contains("specular")) d.specular = rd.number(sh["specular"], sp + ".specular");
                    if (sh.contains("shininess")) d.shininess = rd.number(sh["shininess"], sp + ".shininess");
                    if (sh.contains("gradient_scale")) d.gradientScale = rd.number(sh["gradient_scale"], sp + ".gradient_scale");
                    if (sh.contains("normals")) {
                        const std::string n = rd.string(sh["normals"], sp + ".normals");
                        if (n != "smooth" && n != "exact") rd.fail(sp + ".normals", "expected \"smooth\" or \"exact\", got \"" + n + "\"");
                        d.smoothNormals = n == "smooth";
                    }
                    if (d.ambient < 0 || d.diffuse < 0 || d.specular < 0 || d.shininess < 0 || d.gradientScale < 0)
                        rd.fail(sp, "factors, shininess and gradient_scale must be 0 or more");
                }
                if (m.contains("classification")) {
                    const std::string c = rd.string(m["classification"], mp + ".classification");
                    if (c != "pre" && c != "post") rd.fail(mp + ".classification", "expected \"pre\" or \"post\", got \"" + c + "\"");
                    vd.medium.preClassify = c == "pre";
                }
                if (m.contains("color_grid")) vd.medium.colorGrid = rd.string(m["color_grid"], mp + ".color_grid");
                if (m.contains("velocity_grid")) vd.medium.velocityGrid = rd.string(m["velocity_grid"], mp + ".velocity_grid");
                if (m.contains("emission_grid")) vd.medium.emissionGrid = rd.string(m["emission_grid"], mp + ".emission_grid");
                if (m.contains("temperature_grid")) vd.medium.temperatureGrid = rd.string(m["temperature_grid"], mp + ".temperature_grid");
                if (m.contains("emission_scale")) vd.medium.emissionScale = rd.number(m["emission_scale"], mp + ".emission_scale");
                if (m.contains("temperature_scale")) vd.medium.temperatureScale = rd.number(m["temperature_scale"], mp + ".temperature_scale");
                if (m.contains("temperature_offset")) vd.medium.temperatureOffset = rd.number(m["temperature_offset"], mp + ".temperature_offset");
                if (m.contains("density_scale")) vd.medium.densityScale = rd.number(m["density_scale"], mp + ".density_scale");
            }
            s.volumes.push_back(vd);
        }
    }
    if (root.contains("lights")) {
        const json& ls = root["lights"];
        if (!ls.is_array()) rd.fail("lights", "expected an array");
        for (size_t i = 0; i < ls.size(); ++i) {
            std::string p = "lights[" + std::to_string(i) + "]";
            const json& l = ls[i];
            if (!l.is_object()) rd.fail(p, "expected an object");
            if (!l.contains("type")) rd.fail(p + ".type", "missing");
            std::string t = rd.string(l["type"], p + ".type");
            LightDesc ld;
            if (t == "directional") {
                ld.type = LightDesc::Type::Directional;
                rd.checkKeys(l, p, {"type", "direction", "color", "intensity"});
                if (l.contains("direction")) ld.direction = rd.vec3(l["direction"], p + ".direction");
            } else if (t == "point") {
                ld.type = LightDesc::Type::Point;
                rd.checkKeys(l, p, {"type", "position", "color", "intensity"});
                if (!l.contains("position")) rd.fail(p + ".position", "missing");
                ld.position = rd.vec3(l["position"], p + ".position");
            } else if (t == "environment") {
                ld.type = LightDesc::Type::Environment;
                rd.checkKeys(l, p, {"type", "color", "intensity"});
            } else {
                rd.fail(p + ".type", "expected \"directional\", \"point\" or \"environment\", got \"" + t + "\"");
            }
            if (l.contains("color")) ld.color = rd.color(l["color"], p + ".color");
            if (l.contains("intensity")) ld.intensity = rd.number(l["intensity"], p + ".intensity");
            s.lights.push_back(ld);
        }
    }
    if (root.contains("integrator")) {
        const json& g = root["integrator"];
        rd.checkKeys(g, "integrator", {"type", "filter", "step", "seed", "threshold", "shadow_cache", "shadow_cache_stride", "shadow_cache_build", "shadow_step", "bounces", "spp", "blend", "order", "table_size"});
        if (g.contains("type")) {
            std::string t = rd.string(g["type"], "integrator.type");
            if (t == "exact") s.integrator.type = IntegratorType::Exact;
            else if (t == "march") s.integrator.type = IntegratorType::March;
            else if (t == "preintegrated") s.integrator.type = IntegratorType::PreIntegrated;
            else if (t == "slices") s.integrator.type = IntegratorType::Slices;
            else rd.fail("integrator.type", "expected \"exact\", \"march\", \"preintegrated\" or \"slices\", got \"" + t + "\"");
        }
        if (g.contains("filter")) {
            std::string t = rd.string(g["filter"], "integrator.filter");
            if (t == "nearest") s.integrator.filter = Filter::Nearest;
            else if (t == "trilinear") s.integrator.filter = Filter::Trilinear;
            else rd.fail("integrator.filter", "expected \"nearest\" or \"trilinear\", got \"" + t + "\"");
        }
        if (g.contains("step")) s.integrator.step = rd.number(g["step"], "integrator.step");
        if (g.contains("table_size")) s.integrator.tableSize = int(rd.integer(g["table_size"], "integrator.table_size", 2, 4096));
        if (g.contains("seed")) s.integrator.seed = uint64_t(rd.integer(g["seed"], "integrator.seed", 0, 9007199254740991L));
        if (g.contains("threshold")) s.integrator.threshold = rd.number(g["threshold"], "integrator.threshold");
        if (g.contains("shadow_step")) s.integrator.shadowStep = rd.number(g["shadow_step"], "integrator.shadow_step");
        if (g.contains("blend")) {
            const std::string b = rd.string(g["blend"], "integrator.blend");
            if (b == "composite") s.integrator.blend = Blend::Composite;
            else if (b == "max") s.integrator.blend = Blend::Maximum;
            else if (b == "min") s.integrator.blend = Blend::Minimum;
            else if (b == "average") s.integrator.blend = Blend::Average;
            else rd.fail("integrator.blend", "expected \"composite\", \"max\", \"min\" or \"average\"");
        }
        if (g.contains("order")) {
            const std::string o = rd.string(g["order"], "integrator.order");
            if (o == "front-to-back" || o == "back-to-front") s.integrator.backToFront = o == "back-to-front";
            else rd.fail("integrator.order", "expected \"front-to-back\" or \"back-to-front\"");
        }
        if (g.contains("bounces")) s.integrator.bounces = int(rd.integer(g["bounces"], "integrator.bounces", 0, 1000));
        if (g.contains("spp")) s.integrator.spp = int(rd.integer(g["spp"], "integrator.spp", 1, 1 << 20));
        if (g.contains("shadow_cache_stride")) {
            s.integrator.shadowCacheStride = int(rd.integer(g["shadow_cache_stride"], "integrator.shadow_cache_stride", 1, 8));
            if (8 % s.integrator.shadowCacheStride) rd.fail("integrator.shadow_cache_stride", "expected 1, 2, 4 or 8");
        }
        if (g.contains("shadow_cache_build")) {
            const std::string b = rd.string(g["shadow_cache_build"], "integrator.shadow_cache_build");
            if (b != "sweep" && b != "rays") rd.fail("integrator.shadow_cache_build", "expected \"sweep\" or \"rays\"");
            s.integrator.shadowCacheBuild = b == "rays" ? CacheBuild::Rays : CacheBuild::Sweep;
        }
        if (g.contains("shadow_cache")) {
            if (!g["shadow_cache"].is_boolean()) rd.fail("integrator.shadow_cache", "expected true or false");
            s.integrator.shadowCache = g["shadow_cache"].get<bool>();
        }
    }
    try {
        validateScene(s);
    } catch (const ValueError& e) {
        throw IoError(file + ": " + e.what());
    }
    return s;
}

SceneDesc parseSceneFile(const std::string& path)
{
    std::ifstream in(path);
    if (!in) throw IoError(path + ": cannot open scene file");
    std::stringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw IoError(path + ": cannot read scene file");
    return parseSceneText(ss.str(), path);
}

void validateScene(const SceneDesc& s)
{
    auto nonNegative = [](const glm::dvec3& v) { return v.x >= 0 && v.y >= 0 && v.z >= 0; };
    for (size_t i = 0; i < s.volumes.size(); ++i) {
        const MediumDesc& m = s.volumes[i].medium;
        std::string p = "volumes[" + std::to_string(i) + "].medium.";
        if (!nonNegative(m.sigmaA)) throw ValueError(p + "sigma_a must not be negative");
        if (!nonNegative(m.emission)) throw ValueError(p + "emission must not be negative");
        if (!(m.densityScale >= 0.0)) throw ValueError(p + "density_scale must not be negative");
        if (!nonNegative(m.sigmaS)) throw ValueError(p + "sigma_s must not be negative");
        if (!(m.emissionScale >= 0.0)) throw ValueError(p + "emission_scale must not be negative");
        if (!(m.g >= -1.0 && m.g <= 1.0)) throw ValueError(p + "g must be in [-1, 1]");
        for (size_t k = 0; k < m.isosurfaces.size(); ++k) {
            const IsoSurface& iso = m.isosurfaces[k];
            const std::string q = p + "isosurfaces[" + std::to_string(k) + "]";
            if (!std::isfinite(iso.value)) throw ValueError(q + ": the value must be finite");
            if (k > 0 && !(iso.value > m.isosurfaces[k - 1].value)) throw ValueError(q + ": values must increase strictly");
            if (!(iso.opacity > 0.0 && iso.opacity <= 1.0)) throw ValueError(q + ": the opacity must be in (0, 1]");
            if (!nonNegative(iso.color)) throw ValueError(q + ": the colour must not be negative");
        }
    }
    for (size_t i = 0; i < s.lights.size(); ++i) {
        const LightDesc& l = s.lights[i];
        std::string p = "lights[" + std::to_string(i) + "].";
        if (!nonNegative(l.color)) throw ValueError(p + "color must not be negative");
        if (!(l.intensity >= 0.0)) throw ValueError(p + "intensity must not be negative");
        if (l.type == LightDesc::Type::Directional && !(glm::length(l.direction) > 0.0))
            throw ValueError(p + "direction must not be zero");
    }
    if (!(s.integrator.step > 0.0)) throw ValueError("integrator.step must be positive");
    if (!(s.integrator.shadowStep >= 0.0 && s.integrator.shadowStep < 1e9))
        throw ValueError("integrator.shadow_step must be 0 (exact shadows) or a positive step in voxels");
    if (!(s.integrator.threshold >= 0.0 && s.integrator.threshold < 1.0)) throw ValueError("integrator.threshold must be in [0, 1)");
    if (s.camera.type == CameraType::Perspective && !(s.camera.fovDeg > 0.0 && s.camera.fovDeg < 180.0))
        throw ValueError("camera.fov_deg must be in (0, 180)");
    if (s.camera.orthoWidth && !(*s.camera.orthoWidth > 0.0)) throw ValueError("camera.ortho_width must be positive");
    if (s.camera.eye && s.camera.lookAt && *s.camera.eye == *s.camera.lookAt)
        throw ValueError("camera: eye and look_at are the same point");
    if (long(s.camera.width) * long(s.camera.height) > 268435456L)
        throw ValueError("film: " + std::to_string(s.camera.width) + "x" + std::to_string(s.camera.height) + " is larger than 256 megapixels");
    for (const std::string& a : s.film.aovs)
        if (!knownAov(a)) throw ValueError("film.aovs: expected one of " + std::string(kAovNames) + ", got '" + a + "'");
    auto checkMaterial = [&](const SurfaceMaterial& m, const std::string& p) {
        if (!nonNegative(m.color)) throw ValueError(p + ".color must not be negative");
        if (!(m.specular >= 0.0 && m.specular <= 1.0)) throw ValueError(p + ".specular must be in [0, 1]");
        if (!(m.shininess >= 1.0 && m.shininess <= 1e4)) throw ValueError(p + ".shininess must be in [1, 10000]");
    };
    for (size_t i = 0; i < s.meshes.size(); ++i) {
        const MeshDesc& m = s.meshes[i];
        const std::string p = "meshes[" + std::to_string(i) + "]";
        checkMaterial(m.material, p + ".material");
        if (!(m.scale.x != 0.0 && m.scale.y != 0.0 && m.scale.z != 0.0)) throw ValueError(p + ".scale must not be zero");
    }
    if (s.ground) checkMaterial(s.ground->material, "ground.material");
    if (s.motionBlur) {
        const MotionBlurDesc& b = *s.motionBlur;
        if (!(b.close >= b.open) || !(b.close - b.open <= 100.0)) throw ValueError("motion_blur.shutter: close must not be before open (and at most 100 frames later)");
        if (!(b.fps > 0.0)) throw ValueError("motion_blur.fps must be positive");
    }
    if (s.slicePlane) {
        if (!(glm::length(s.slicePlane->normal) > 0.0)) throw ValueError("slice_plane.normal must be a non-zero vector");
        if (!(s.slicePlane->opacity > 0.0 && s.slicePlane->opacity <= 1.0)) throw ValueError("slice_plane.opacity must be in (0, 1]");
    }
    const glm::dvec4& b = s.film.background;
    if (!(b.x >= 0 && b.y >= 0 && b.z >= 0 && b.w >= 0 && b.w <= 1)) throw ValueError("film.background: colour must not be negative and alpha must be in [0, 1]");
}

bool knownAov(const std::string& n)
{
    for (const char* k : {"beauty", "alpha", "depth", "transmittance", "emission", "direct", "indirect", "albedo", "normal", "position", "samples"})
        if (n == k) return true;
    return false;
}

CameraDesc CameraDesc::atFrame(double frame) const
{
    if (keys.empty()) return *this;
    CameraDesc c = *this;
    const CameraKey k = poseAt(frame);
    c.eye = k.eye;
    c.lookAt = k.lookAt;
    c.up = *k.up;
    c.fovDeg = *k.fovDeg;
    return c;
}

CameraKey CameraDesc::poseAt(double frame) const
{
    CameraKey c;
    c.frame = frame;
    size_t hi = 0;
    while (hi < keys.size() && keys[hi].frame < frame) ++hi;
    const CameraKey& b = keys[std::min(hi, keys.size() - 1)];
    const CameraKey& a = keys[hi == 0 ? 0 : hi - 1];
    const double w = hi == 0 || hi == keys.size() ? (hi == 0 ? 0.0 : 1.0) : (frame - a.frame) / (b.frame - a.frame);
    const CameraKey& k0 = hi == keys.size() ? b : a;
    const CameraKey& k1 = b;
    c.eye = k0.eye + (k1.eye - k0.eye) * w;
    c.lookAt = k0.lookAt + (k1.lookAt - k0.lookAt) * w;
    const glm::dvec3 given = up.value_or(glm::dvec3(0, 1, 0));
    const glm::dvec3 u0 = k0.up.value_or(given), u1 = k1.up.value_or(given);
    const glm::dvec3 u = u0 + (u1 - u0) * w;
    c.up = glm::length(u) > 0.0 ? glm::normalize(u) : given;
    const double f0 = k0.fovDeg.value_or(fovDeg), f1 = k1.fovDeg.value_or(fovDeg);
    c.fovDeg = f0 + (f1 - f0) * w;
    return c;
}

} // namespace brume
