// Scene files: every key read, and unknown keys, wrong types and bad values rejected naming the key.
#include "brume/core/error.h"
#include "brume/scene/scene.h"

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
