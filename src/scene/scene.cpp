#include "brume/scene/scene.h"
#include "brume/core/error.h"
#include "brume/scene/knobs.h"

#include <nlohmann/json.hpp>

#include <algorithm>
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

    long integer(const json& v, const std::string& key, long lo, long hi) const
    {
        if (!v.is_number_integer()) fail(key, "expected an integer");
        long i = v.get<long>();
        if (i < lo || i > hi) fail(key, std::to_string(i) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return i;
    }

    const std::string& file() const { return mFile; }

private:
    std::string mFile;
};

std::string folderOf(const std::string& path)
{
    size_t slash = path.rfind('/');
    return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

// A knob's value from the scene file, checked against its type.
KnobValue jsonValue(const Reader& rd, const Knob& k, const json& v, const std::string& key, const std::string& folder)
{
    KnobValue out;
    out.folder = folder;
    auto numbers = [&](int count, bool integers) {
        const std::string what = integers ? "integers" : "numbers";
        if (!v.is_array() || (count && int(v.size()) != count) || v.empty())
            rd.fail(key, count ? "expected an array of " + std::to_string(count) + " " + what : "expected an array of " + what);
        for (const json& x : v) out.numbers.push_back(integers ? double(rd.integer(x, key, long(k.lo), long(k.hi))) : rd.number(x, key));
    };
    switch (k.type) {
    case KnobType::Number:
        out.numbers = {rd.number(v, key)};
        if (k.positive && !(out.numbers[0] > 0)) rd.fail(key, "must be positive");
        if (k.lo < k.hi && !(out.numbers[0] >= k.lo && out.numbers[0] <= k.hi))
            rd.fail(key, "must be in [" + json(k.lo).dump() + ", " + json(k.hi).dump() + "]");
        break;
    case KnobType::Integer: out.numbers = {double(rd.integer(v, key, long(k.lo), long(k.hi)))}; break;
    case KnobType::Integers: numbers(k.count, true); break;
    case KnobType::Numbers:
        numbers(k.count, false);
        if (k.positive)
            for (double x : out.numbers)
                if (!(x > 0)) rd.fail(key, "must be positive");
        break;
    case KnobType::Color: {
        const glm::dvec3 c = rd.color(v, key);
        out.numbers = {c.x, c.y, c.z};
        break;
    }
    case KnobType::Text: out.text = rd.string(v, key); break;
    case KnobType::Path:
        out.text = rd.string(v, key);
        if (!out.text.empty() && out.text[0] != '/') out.text = folder + out.text;
        break;
    case KnobType::Names:
        if (!v.is_array()) rd.fail(key, "expected an array of strings");
        for (const json& x : v) out.names.push_back(rd.string(x, key));
        break;
    case KnobType::Choice: {
        const std::string t = rd.string(v, key);
        for (size_t i = 0; i < k.choices.size() && out.choice < 0; ++i)
            for (const std::string& name : k.choices[i])
                if (name == t) out.choice = int(i);
        if (out.choice < 0) rd.fail(key, "expected " + choiceList(k, true) + ", got \"" + t + "\"");
        out.text = k.choices[size_t(out.choice)][0];
        break;
    }
    case KnobType::Flag:
        if (!v.is_boolean()) rd.fail(key, "expected true or false");
        out.flag = v.get<bool>();
        break;
    case KnobType::Object:
    case KnobType::Array: break;
    }
    return out;
}

// Reads an object of the scene file into `target` by its knobs (scene/knobs.h), in the table's order.
void readObject(const Reader& rd, const json& obj, const std::string& path, const Knob& section, KnobTarget target, const std::string& folder)
{
    if (!obj.is_object()) rd.fail(path.empty() ? "(top level)" : path, "expected an object");
    // An object with a "type" whose knobs belong to some types only (a light): its type says which keys it has.
    std::string type;
    for (const Knob& k : section.knobs)
        if (k.key && std::string(k.key) == "type" && k.type == KnobType::Choice &&
            std::any_of(section.knobs.begin(), section.knobs.end(), [](const Knob& o) { return o.only != nullptr; })) {
            if (!obj.contains("type")) rd.fail(Reader::join(path, "type"), "missing");
            type = jsonValue(rd, k, obj["type"], Reader::join(path, "type"), folder).text;
        }
    std::set<std::string> allowed;
    for (const Knob& k : section.knobs)
        if (k.key && (!k.only || type == k.only)) allowed.insert(k.key);
    rd.checkKeys(obj, path, allowed);
    for (const Knob& k : section.knobs) {
        if (!k.key || !allowed.count(k.key)) continue;
        const std::string at = Reader::join(path, k.key);
        if (!obj.contains(k.key)) {
            if (k.required) rd.fail(at, "missing");
            continue;
        }
        const json& v = obj[k.key];
        if (k.type == KnobType::Object) {
            readObject(rd, v, at, k, k.at(target), folder);
        } else if (k.type == KnobType::Array) {
            if (!v.is_array() || (k.nonEmpty && v.empty())) rd.fail(at, k.nonEmpty ? "expected a non-empty array" : "expected an array");
            for (size_t i = 0; i < v.size(); ++i) readObject(rd, v[i], at + "[" + std::to_string(i) + "]", k, k.at(target), folder);
        } else {
            KnobValue value = jsonValue(rd, k, v, at, folder);
            value.where = rd.file() + ": " + at;
            try {
                k.apply(value, target);
            } catch (const ValueError& e) {
                throw IoError(e.what());
            }
        }
    }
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
    readObject(rd, root, "", sceneKnobs(), &s, folderOf(file));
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
        const ShadingDesc& sh = m.shading;
        if (!(sh.ambient >= 0 && sh.diffuse >= 0 && sh.specular >= 0 && sh.shininess >= 0 && sh.gradientScale >= 0))
            throw ValueError(p + "shading: factors, shininess and gradient_scale must be 0 or more");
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
    for (size_t i = 1; i < s.camera.keys.size(); ++i)
        if (!(s.camera.keys[i].frame > s.camera.keys[i - 1].frame))
            throw ValueError("camera.keys[" + std::to_string(i) + "].frame: expected frames in increasing order");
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
