// Whole frames: determinism across thread counts and runs, the background of an empty grid, and the
// default sample against a stored reference image.
#include "brume/io/image.h"
#include "brume/render/renderer.h"
#include "brume/scene/scene.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>

using namespace brume;

namespace {

Volume noisyVolume()
{
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    GridBuilder b(0.1);
    for (int x = -20; x < 20; ++x)
        for (int y = -20; y < 20; ++y)
            for (int z = -20; z < 20; ++z)
                if (x * x + y * y + z * z < 400) b.setVoxel({x, y, z}, u(rng));
    return b.build();
}

uint64_t hashImage(const Image& img)
{
    uint64_t h = 1469598103934665603ull;
    const unsigned char* p = reinterpret_cast<const unsigned char*>(img.rgba.data());
    for (size_t i = 0; i < img.rgba.size() * sizeof(float); ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

Image renderWith(const Volume& vol, int threads, IntegratorType type)
{
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, CameraType::Perspective, 40.0, 96, 64);
    cam.prepare();
    MediumDesc m;
    m.sigmaA = glm::dvec3(2.0, 3.0, 4.0);
    m.emission = glm::dvec3(1.0);
    IntegratorDesc integ;
    integ.type = type;
    integ.seed = 9;
    FilmDesc film;
    RenderStats stats;
    return renderFrame(cam, LoadedScene::single(&vol, m, {}, integ), film, {threads, false}, stats);
}

} // namespace

TEST(Renderer, ImageIsBitIdenticalForAnyThreadCountAndRun)
{
    Volume vol = noisyVolume();
    for (IntegratorType type : {IntegratorType::Exact, IntegratorType::March}) {
        uint64_t one = hashImage(renderWith(vol, 1, type));
        EXPECT_EQ(one, hashImage(renderWith(vol, 2, type)));
        EXPECT_EQ(one, hashImage(renderWith(vol, 2, type)));
        EXPECT_EQ(one, hashImage(renderWith(vol, 7, type)));
    }
}

TEST(Renderer, FrameIsNotBlank)
{
    Image img = renderWith(noisyVolume(), 2, IntegratorType::Exact);
    double alphaSum = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4) alphaSum += img.rgba[i];
    EXPECT_GT(alphaSum / (img.width * img.height), 0.1);
}

TEST(Renderer, EmptyGridRendersExactlyTheBackground)
{
    GridBuilder b(1.0);
    Volume vol = b.build();
    Camera cam;
    cam.width = 32;
    cam.height = 16;
    cam.prepare();
    FilmDesc film;
    film.background = {0.25, 0.5, 0.75, 0.5};
    RenderStats stats;
    for (IntegratorType type : {IntegratorType::Exact, IntegratorType::March}) {
        IntegratorDesc integ;
        integ.type = type;
        Image img = renderFrame(cam, LoadedScene::single(&vol, MediumDesc{}, {}, integ), film, {2, false}, stats);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const float* p = img.pixel(x, y);
                EXPECT_EQ(p[0], 0.125f);  // premultiplied by the background's alpha
                EXPECT_EQ(p[1], 0.25f);
                EXPECT_EQ(p[2], 0.375f);
                EXPECT_EQ(p[3], 0.5f);
            }
    }
    EXPECT_EQ(stats.cells, 0u);
}

TEST(Renderer, DefaultSampleMatchesStoredReference)
{
    // The default cloud, made by the sample program, rendered small with the default scene's medium and
    // camera, against tests/data/cloud_ref.exr (a regression lock: see below).
    std::string dir = ::testing::TempDir() + "brume_ref";
    std::string cmd = "mkdir -p " + dir + " && " BRUME_SAMPLES_EXE " " + dir + " >/dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    SceneDesc scene = parseSceneFile(BRUME_SAMPLE_SCENE);
    Volume vol = loadVolume(dir + "/cloud.vdb", "");
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, scene.camera.type, scene.camera.fovDeg, 160, 90);
    if (scene.camera.eye) cam.eye = *scene.camera.eye;
    if (scene.camera.lookAt) cam.lookAt = *scene.camera.lookAt;
    cam.prepare();
    RenderStats stats;
    Image img = renderFrame(cam, LoadedScene::single(&vol, scene.volumes.at(0).medium, {}, scene.integrator), scene.film, {2, false}, stats);
    // A regression lock, not an independent reference: cloud_ref.exr is brume's own output, stored so that
    // any change to the image is seen. BRUME_UPDATE_REFERENCE=1 rewrites it and fails this run, so that a
    // run which rewrote the file can never pass by comparing the image with itself.
    if (std::getenv("BRUME_UPDATE_REFERENCE")) {
        writeExr(std::string(BRUME_TEST_DATA) + "/cloud_ref.exr", img);
        FAIL() << "rewrote tests/data/cloud_ref.exr; look at it, then run the tests again without BRUME_UPDATE_REFERENCE";
    }
    Image ref = readExr(std::string(BRUME_TEST_DATA) + "/cloud_ref.exr");
    ASSERT_EQ(ref.width, img.width);
    ASSERT_EQ(ref.height, img.height);
    double maxErr = 0, alphaSum = 0;
    for (size_t i = 0; i < img.rgba.size(); ++i) maxErr = std::max(maxErr, double(std::abs(img.rgba[i] - ref.rgba[i])));
    for (size_t i = 3; i < img.rgba.size(); i += 4) alphaSum += img.rgba[i];
    // 1e-5: the sample generator and the integrator are deterministic double arithmetic; what can differ
    // between machines is libm's last bits (sin, exp), far below this, and the float pixel (6e-8 relative).
    EXPECT_LT(maxErr, 1e-5);
    EXPECT_GT(alphaSum / (img.width * img.height), 0.2) << "the reference must not be a blank frame";
}
