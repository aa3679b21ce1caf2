// Scene files: every key read, and unknown keys, wrong types and bad values rejected naming the key.
#include "brume/core/error.h"
#include "brume/scene/knobs.h"
#include "brume/scene/scene.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>

using namespace brume;

namespace {
std::string errorOf(const std::string& text)
{
    try {
        parseSceneText(text, "s.json");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}
} // namespace

TEST(Scene, ReadsEveryKey)
{
    SceneDesc s = parseSceneText(R"({
      "camera": {"type": "ortho", "eye": [1,2,3], "look_at": [0,0,0], "up": [0,0,1], "fov_deg": 30, "ortho_width": 4},
      "film": {"width": 64, "height": 32, "output": "o.exr", "background": [0.1, 0.2, 0.3, 1]},
      "volumes": [{"file": "a.vdb", "grid": "density", "medium": {"sigma_a": [1,2,3], "emission": 0.5, "density_scale": 2}}],
      "integrator": {"type": "march", "filter": "nearest", "step": 0.5, "seed": 7, "threshold": 1e-4}
    })", "dir/s.json");
    EXPECT_EQ(s.camera.type, CameraType::Orthographic);
    EXPECT_EQ(*s.camera.eye, glm::dvec3(1, 2, 3));
    EXPECT_EQ(s.camera.up.value_or(glm::dvec3(0.0)), glm::dvec3(0, 0, 1));
    EXPECT_EQ(s.camera.fovDeg, 30);
    EXPECT_EQ(*s.camera.orthoWidth, 4);
    EXPECT_EQ(s.camera.width, 64);
    EXPECT_EQ(s.film.output, "o.exr");
    EXPECT_EQ(s.film.background.w, 1.0);
    ASSERT_EQ(s.volumes.size(), 1u);
    EXPECT_EQ(s.volumes[0].file, "dir/a.vdb");  // relative to the scene file
    EXPECT_EQ(s.volumes[0].medium.sigmaA, glm::dvec3(1, 2, 3));
    EXPECT_EQ(s.volumes[0].medium.emission, glm::dvec3(0.5));
    EXPECT_EQ(s.volumes[0].medium.densityScale, 2);
    EXPECT_EQ(s.integrator.type, IntegratorType::March);
    EXPECT_EQ(s.integrator.filter, Filter::Nearest);
    EXPECT_EQ(s.integrator.step, 0.5);
    EXPECT_EQ(s.integrator.seed, 7u);
    EXPECT_EQ(s.integrator.threshold, 1e-4);
}

TEST(Scene, RejectsBadInputNamingFileAndKey)
{
    EXPECT_NE(errorOf("{").find("s.json: not valid JSON"), std::string::npos);
    EXPECT_NE(errorOf(R"({"camra": {}})").find("s.json: camra: unknown key"), std::string::npos);
    EXPECT_NE(errorOf(R"({"camera": {"fov": 3}})").find("camera.fov: unknown key"), std::string::npos);
    EXPECT_NE(errorOf(R"({"camera": {"fov_deg": "wide"}})").find("camera.fov_deg: expected a number"), std::string::npos);
    EXPECT_NE(errorOf(R"({"film": {"width": 0}})").find("film.width: 0 is out of range"), std::string::npos);
    EXPECT_NE(errorOf(R"({"film": {"width": 1.5}})").find("film.width: expected an integer"), std::string::npos);
    EXPECT_NE(errorOf(R"({"volumes": [{"grid": "d"}]})").find("volumes[0].file: missing"), std::string::npos);
    EXPECT_NE(errorOf(R"({"volumes": [{"file": "a", "medium": {"sigma_a": -1}}]})").find("sigma_a must not be negative"), std::string::npos);
    EXPECT_NE(errorOf(R"({"volumes": [{"file": "a", "medium": {"sigma_x": 1}}]})").find("volumes[0].medium.sigma_x: unknown key"), std::string::npos);
    EXPECT_NE(errorOf(R"({"integrator": {"type": "path"}})").find("integrator.type: expected"), std::string::npos);
    EXPECT_NE(errorOf(R"({"integrator": {"step": 0}})").find("step must be positive"), std::string::npos);
    EXPECT_NE(errorOf(R"({"camera": {"eye": [1, 2]}})").find("camera.eye: expected an array of 3 numbers"), std::string::npos);
    EXPECT_NE(errorOf("[1, 2]").find("expected an object"), std::string::npos);
    EXPECT_NE(errorOf(R"({"film": {"width": 100000, "height": 100000}})").find("out of range"), std::string::npos);
}

TEST(Scene, MissingFileIsAnIoError)
{
    EXPECT_THROW(parseSceneFile("/nonexistent/scene.json"), IoError);
}

// A keyframed camera: linear between its keys (exact to rounding here: 1e-12), held outside them, up
// renormalised; keys out of order or missing a position are refused naming the key.
TEST(Scene, KeyframedCameraInterpolatesBetweenItsKeys)
{
    const SceneDesc s = parseSceneText(R"({"camera": {"fov_deg": 30, "keys": [
        {"frame": 1, "eye": [0, 0, 10], "look_at": [0, 0, 0]},
        {"frame": 5, "eye": [8, 0, 2], "look_at": [0, 4, 0], "up": [1, 0, 0], "fov_deg": 50}]}})",
                                       "s.json");
    ASSERT_EQ(s.camera.keys.size(), 2u);
    const CameraDesc mid = s.camera.atFrame(2.0);  // a quarter of the way
    EXPECT_NEAR(mid.eye->x, 2.0, 1e-12);
    EXPECT_NEAR(mid.eye->z, 8.0, 1e-12);
    EXPECT_NEAR(mid.lookAt->y, 1.0, 1e-12);
    EXPECT_NEAR(mid.fovDeg, 35.0, 1e-12);
    const glm::dvec3 u = glm::normalize(glm::dvec3(0.25, 0.75, 0.0));
    EXPECT_NEAR(mid.up->x, u.x, 1e-12);
    EXPECT_NEAR(mid.up->y, u.y, 1e-12);
    const CameraDesc before = s.camera.atFrame(-3.0), after = s.camera.atFrame(99.0);
    EXPECT_EQ(*before.eye, glm::dvec3(0, 0, 10));
    EXPECT_EQ(before.fovDeg, 30.0);
    EXPECT_EQ(*after.eye, glm::dvec3(8, 0, 2));
    EXPECT_EQ(after.fovDeg, 50.0);
    EXPECT_EQ(*s.camera.atFrame(5.0).lookAt, glm::dvec3(0, 4, 0));
    EXPECT_NE(errorOf(R"({"camera": {"keys": [{"frame": 2, "eye": [0,0,1], "look_at": [0,0,0]},
                                                {"frame": 2, "eye": [0,0,2], "look_at": [0,0,0]}]}})")
                  .find("camera.keys[1].frame"),
              std::string::npos);
    EXPECT_NE(errorOf(R"({"camera": {"keys": [{"frame": 2, "eye": [0,0,1]}]}})").find("camera.keys[0]"), std::string::npos);
    EXPECT_NE(errorOf(R"({"camera": {"keys": []}})").find("camera.keys"), std::string::npos);
}

namespace {

// Every key path of the scene file the knob table reads ("volumes.medium.sigma_a"), objects included.
void keyPaths(const Knob& k, const std::string& path, std::vector<std::pair<std::string, const Knob*>>& out)
{
    for (const Knob& c : k.knobs) {
        if (!c.key) continue;
        const std::string p = path.empty() ? c.key : path + "." + c.key;
        out.push_back({p, &c});
        keyPaths(c, p, out);
    }
}

std::vector<std::string> backticked(const std::string& text)
{
    std::vector<std::string> out;
    for (size_t a = text.find('`'); a != std::string::npos; a = text.find('`', a + 1)) {
        const size_t b = text.find('`', a + 1);
        if (b == std::string::npos) break;
        out.push_back(text.substr(a + 1, b - a - 1));
        a = b;
    }
    return out;
}

} // namespace

// docs/scene-format.md against the knob table: each section's table rows name keys (first column, several
// separated by commas); a key is documented by its own row or, in an object's row (`read`, `shading`), by
// its name in backticks. Every key the reader takes is documented and every row names a key it takes.
TEST(SceneFormat, DocsListEveryKey)
{
    std::ifstream in(BRUME_DOCS_DIR "/scene-format.md");
    ASSERT_TRUE(in) << BRUME_DOCS_DIR "/scene-format.md";
    std::vector<std::pair<std::string, const Knob*>> paths;
    keyPaths(sceneKnobs(), "", paths);
    std::map<std::string, std::string> rows;  // a documented key path -> its row
    std::string section;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("## ", 0) == 0) {
            const auto names = backticked(line);
            section = names.size() == 1 && line == "## `" + names[0] + "`" ? names[0] : "";
            if (!section.empty()) rows[section] = line;
            continue;
        }
        if (section.empty() || line.rfind("| `", 0) != 0) continue;
        const std::string first = line.substr(1, line.find('|', 1) - 1);
        for (const std::string& name : backticked(first)) rows[section + "." + name] = line;
    }
    ASSERT_GT(rows.size(), 40u) << "the tables of docs/scene-format.md were not found";
    std::set<std::string> known;
    for (const auto& [p, k] : paths) known.insert(p);
    for (const auto& [p, row] : rows) EXPECT_TRUE(known.count(p)) << p << ": documented, but the scene file has no such key";
    for (const auto& [p, k] : paths) {
        if (k->type == KnobType::Object && !rows.count(p)) continue;  // its keys are documented one by one
        bool documented = rows.count(p) > 0;
        for (std::string up = p; !documented && up.find('.') != std::string::npos;) {
            up = up.substr(0, up.rfind('.'));
            auto row = rows.find(up);
            const std::string leaf = p.substr(p.rfind('.') + 1);
            if (row != rows.end()) {
                const auto names = backticked(row->second);
                documented = std::find(names.begin(), names.end(), leaf) != names.end();
            }
        }
        EXPECT_TRUE(documented) << p << ": a key of the scene file that docs/scene-format.md does not list";
    }
}

namespace {

SceneDesc withOption(const std::string& scene, const char* option, const std::vector<std::string>& texts)
{
    SceneDesc s = parseSceneText(scene, "dir/s.json");
    const Knob* k = findKnob(option);
    if (!k) throw std::runtime_error(std::string("no option ") + option);
    applyOption(*k, texts, s);
    return s;
}

const char* kOneVolume = R"({"volumes": [{"file": "a.vdb"}]})";

} // namespace

// A knob with a key and an option is one definition: the scene file's value and the option's set the same
// field the same way (each compared on the field itself).
TEST(Knobs, SceneFileAndOptionSetTheSameField)
{
    auto json = [](const std::string& integrator, const std::string& medium, const std::string& rest = "") {
        return parseSceneText(R"({"volumes": [{"file": "a.vdb", "medium": {)" + medium + R"(}}], "integrator": {)" + integrator + "}" + rest + "}",
                              "dir/s.json");
    };
    EXPECT_TRUE(json(R"("majorant": "global")", "").integrator.globalMajorant);
    EXPECT_TRUE(withOption(kOneVolume, "--majorant", {"global"}).integrator.globalMajorant);
    EXPECT_EQ(json("", R"("shading": {"gradient_scale": 2.5})").volumes[0].medium.shading.gradientScale, 2.5);
    EXPECT_EQ(withOption(kOneVolume, "--shade-gradient", {"2.5"}).volumes[0].medium.shading.gradientScale, 2.5);
    EXPECT_TRUE(withOption(kOneVolume, "--shade-gradient", {"2.5"}).volumes[0].medium.shading.on) << "a shading option turns shading on";
    EXPECT_TRUE(json("", R"("shading": {})").volumes[0].medium.shading.on) << "as the shading object does";
    const SceneDesc a = json("", "", R"(, "motion_blur": {"shutter": [-0.5, 0.125]})");
    const SceneDesc b = withOption(kOneVolume, "--motion-blur", {"-0.5,0.125"});
    ASSERT_TRUE(a.motionBlur && b.motionBlur);
    EXPECT_EQ(a.motionBlur->open, b.motionBlur->open);
    EXPECT_EQ(a.motionBlur->close, b.motionBlur->close);
    EXPECT_EQ(b.motionBlur->close, 0.125);
    EXPECT_EQ(json(R"("shadow_cache_stride": 4)", "").integrator.shadowCache, true) << "a stride asks for the cache in a file too";
    EXPECT_EQ(json(R"("shadow_cache_stride": 4, "shadow_cache": false)", "").integrator.shadowCache, false) << "unless it says no";
    EXPECT_EQ(withOption(kOneVolume, "--aov", {"depth,normal"}).film.aovs, (std::vector<std::string>{"depth", "normal"}));
    EXPECT_EQ(json("", "", R"(, "film": {"aovs": ["depth", "normal"]})").film.aovs, (std::vector<std::string>{"depth", "normal"}));
    // A volume's option sets every volume of the scene.
    const SceneDesc two = withOption(R"({"volumes": [{"file": "a.vdb"}, {"file": "b.vdb", "medium": {"sigma_a": 3}}]})", "--sigma-a", {"0.5"});
    EXPECT_EQ(two.volumes[0].medium.sigmaA, glm::dvec3(0.5));
    EXPECT_EQ(two.volumes[1].medium.sigmaA, glm::dvec3(0.5));
    // How a file is read: the scene's "read" and the input options.
    const SceneDesc r = parseSceneText(R"({"volumes": [{"file": "a.raw", "read": {"dims": [4, 5, 6], "volume_check": false, "from": "raw"}}]})", "s.json");
    EXPECT_EQ(r.volumes[0].read.dims[2], 6);
    EXPECT_FALSE(r.volumes[0].read.checkVolume);
    EXPECT_EQ(r.volumes[0].read.from, "raw");
    InputOptions o;
    applyOption(*findKnob("--dims"), {"4,5,6"}, o);
    applyOption(*findKnob("--no-volume-check"), {}, o);
    EXPECT_EQ(o.dims[2], 6);
    EXPECT_FALSE(o.checkVolume);
    // The command line's input options apply over the scene's own, option by option.
    const SceneDesc over = withOption(R"({"volumes": [{"file": "a.raw", "read": {"dims": [4, 5, 6], "type": "u8"}}]})", "--type", {"f32"});
    EXPECT_EQ(over.volumes[0].read.type, "f32");
    EXPECT_EQ(over.volumes[0].read.dims[0], 4);
}

TEST(Knobs, BadValuesNameTheKeyOrTheOption)
{
    EXPECT_NE(errorOf(R"({"volumes": [{"file": "a", "medium": {"shading": {"gradient_scale": 0}}}]})").find("gradient_scale: must be positive"), std::string::npos);
    EXPECT_NE(errorOf(R"({"lights": [{"type": "point", "position": [0, 0, 1], "direction": [0, 0, 1]}]})").find("lights[0].direction: unknown key"),
              std::string::npos) << "a point light has no direction";
    EXPECT_NE(errorOf(R"({"lights": [{"type": "point"}]})").find("lights[0].position: missing"), std::string::npos);
    EXPECT_NE(errorOf(R"({"lights": [{"direction": [0, 0, 1]}]})").find("lights[0].type: missing"), std::string::npos);
    EXPECT_NE(errorOf(R"({"volumes": [{"file": "a", "read": {"from": "xyz"}}]})").find(R"(read.from: expected "vdb", "nvdb")"), std::string::npos);
    EXPECT_NE(errorOf(R"({"integrator": {"majorant": "local"}})").find(R"(integrator.majorant: expected "tree" or "global", got "local")"), std::string::npos);
    EXPECT_NE(errorOf(R"({"volumes": [{"file": "a", "medium": {"isosurfaces": [{"color": 1}]}}]})").find("isosurfaces[0].value: missing"), std::string::npos);
    EXPECT_NE(errorOf(R"({"volumes": [{"file": "a", "medium": {"shading": {"ambient": -1}}}]})").find("shading: factors"), std::string::npos);
    auto optionError = [](const char* option, const std::string& text) -> std::string {
        try {
            withOption(kOneVolume, option, {text});
        } catch (const UsageError& e) {
            return e.what();
        }
        return "";
    };
    EXPECT_EQ(optionError("--majorant", "local"), "--majorant: expected tree or global, got 'local'");
    EXPECT_EQ(optionError("--from", "xyz").rfind("--from: expected vdb, nvdb, ", 0), 0u) << optionError("--from", "xyz");
    EXPECT_EQ(optionError("--dims", "4,5"), "--dims: expected X,Y,Z, got '4,5'");
    EXPECT_EQ(optionError("--voxel-size", "0"), "--voxel-size: expected a positive number, got '0'");
    EXPECT_EQ(optionError("--shadow-cache-stride", "3"), "--shadow-cache-stride: expected 1, 2, 4 or 8, got 3");
    EXPECT_EQ(optionError("--slice-opacity", "0.5"), "--slice-opacity: give --slice-plane first");
    EXPECT_THROW(withOption(R"({"volumes": []})", "--g", {"0.5"}), UsageError) << "a volume's option with no volume";
}
