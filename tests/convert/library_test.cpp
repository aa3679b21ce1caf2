// The library's front door (brume/brume.h) called as a viewer or the Python module calls it: a scene
// description in code, loadScene, renderFrame; no command line. Closed forms on a constant box file.
#include "brume/brume.h"
#include "brume/core/error.h"
#include "test_files.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdio>
#include <string>

using namespace brume;
using namespace brume::testfiles;

namespace {

// A box of 20^3 voxels of density 1 (voxel size 0.1, centred on the origin): 2 world units along each
// axis through its centre, with either filter (trilinear's half-voxel ramps at the faces add up to one voxel).
std::string writeBox(const std::string& path)
{
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.f);
    grid->fill(openvdb::CoordBBox({0, 0, 0}, {19, 19, 19}), 1.f, true);
    grid->tree().voxelizeActiveTiles();
    auto xf = openvdb::math::Transform::createLinearTransform(0.1);
    xf->postTranslate({-0.95, -0.95, -0.95});
    grid->setTransform(xf);
    grid->setName("density");
    openvdb::io::File(path).write({grid});
    return path;
}

SceneDesc boxScene(const std::string& file, double sigmaA)
{
    SceneDesc s;
    VolumeDesc v;
    v.file = file;
    v.medium.sigmaA = glm::dvec3(sigmaA);
    v.medium.coefficientsGiven = true;
    s.volumes.push_back(v);
    s.camera.type = CameraType::Orthographic;
    s.camera.width = 64;
    s.camera.height = 48;
    return s;
}

} // namespace

TEST(Library, LoadsAFileFramesItAndRendersTheClosedForm)
{
    TempDir d;
    const Scene scene = loadScene(boxScene(writeBox(d.path + "/box.vdb"), 2.0), {});
    ASSERT_NE(scene.volume(), nullptr);
    ASSERT_TRUE(scene.densityBox);
    // The framed camera looks at the box's centre along -z and sees all of it.
    EXPECT_NEAR(glm::length(scene.camera.lookAt), 0.0, 1e-9);
    EXPECT_TRUE(scene.chosen.empty());  // every coefficient was given
    RenderStats stats;
    const Image img = renderFrame(scene, {}, stats);
    ASSERT_EQ(img.width, 64);
    ASSERT_EQ(img.height, 48);
    // An orthographic ray near the centre crosses the 2 units between the front and back faces and sees
    // transmittance exp(-2 * 2); 1e-6 is the float image's rounding.
    EXPECT_NEAR(img.pixel(32, 24)[3], 1.0 - std::exp(-4.0), 1e-6);
    // The corners of the frame lie outside the box (a 5% margin).
    EXPECT_EQ(img.pixel(0, 0)[3], 0.f);
    EXPECT_EQ(img.pixel(63, 47)[3], 0.f);
    // The header says how the frame was made.
    Image stamped = img;
    stampFrame(stamped, scene.camera, "library test", scene.plan, stats);
    bool command = false;
    for (const auto& [k, v] : stamped.attributes) command = command || (k == "brume/command" && v == "library test");
    EXPECT_TRUE(command);
}

TEST(Library, ChoosesCoefficientsAndTheDefaultLookOnlyWhereAsked)
{
    TempDir d;
    SceneDesc desc = boxScene(writeBox(d.path + "/box.vdb"), 1.0);
    desc.volumes[0].medium.coefficientsGiven = false;
    // No lights and no default look: all of it absorption, an optical depth of kChosenDepth across the
    // box's mean side at its mean density (1): 2.1 units, the trilinear filter's box (half a voxel of reach
    // beyond each face). 1e-9: the box's sides in double.
    const Scene plain = loadScene(desc, {});
    ASSERT_EQ(plain.chosen.size(), 1u);
    EXPECT_TRUE(plain.desc.lights.empty());
    ASSERT_TRUE(plain.chosenCoefficients);
    EXPECT_NEAR(plain.chosenCoefficients->extent, 2.1, 1e-9);
    EXPECT_NEAR(plain.chosenCoefficients->meanDensity, 1.0, 1e-9);
    EXPECT_NEAR(plain.desc.volumes[0].medium.sigmaA.x, kChosenDepth / 2.1, 1e-9);
    EXPECT_EQ(plain.desc.volumes[0].medium.sigmaS, glm::dvec3(0.0));
    // The default look: the key light, the sky fill, the cache at every 4th voxel.
    LoadOptions look;
    look.defaultLook = true;
    const Scene lit = loadScene(desc, look);
    ASSERT_EQ(lit.desc.lights.size(), 1u);
    EXPECT_EQ(lit.chosen.size(), 2u);
    EXPECT_TRUE(lit.desc.integrator.shadowCache);
    EXPECT_EQ(lit.desc.integrator.shadowCacheStride, 4);
    EXPECT_NEAR(lit.desc.volumes[0].medium.sigmaS.x, kChosenAlbedo * kChosenDepth / 2.1, 1e-9);
    EXPECT_TRUE(lit.plan.scattering);
    // The sky fill: the sky's light scattered once, as emission sigma_s * sky.
    EXPECT_EQ(lit.desc.volumes[0].medium.emission, lit.desc.volumes[0].medium.sigmaS * kSkyFill);
    // A light of the scene's own: coefficients chosen for a lit medium, and no sky fill.
    SceneDesc withLight = desc;
    withLight.lights.push_back(LightDesc{});
    const Scene own = loadScene(withLight, look);
    EXPECT_EQ(own.desc.lights.size(), 1u);
    EXPECT_GT(own.desc.volumes[0].medium.sigmaS.x, 0.0);
    EXPECT_EQ(own.desc.volumes[0].medium.emission, glm::dvec3(0.0));
    // A shadow setting given is kept.
    look.shadowsGiven = true;
    EXPECT_FALSE(loadScene(desc, look).desc.integrator.shadowCache);
    // A medium that gives its coefficients takes no look.
    desc.volumes[0].medium.coefficientsGiven = true;
    EXPECT_TRUE(loadScene(desc, look).desc.lights.empty());
}

TEST(Library, AKeyframedCameraStandsAtTheFrameAndAFrameFillsTheFileNames)
{
    TempDir d;
    writeBox(d.path + "/box_0003.vdb");
    SceneDesc desc = boxScene(d.path + "/box_####.vdb", 1.0);
    CameraKey a, b;
    a.frame = 1;
    a.eye = {0, 0, 6};
    b.frame = 5;
    b.eye = {4, 0, 2};
    desc.camera.keys = {a, b};
    LoadOptions at3;
    at3.frame = 3;
    const Scene s = loadScene(desc, at3);
    EXPECT_EQ(s.volume()->file, d.path + "/box_0003.vdb");
    // Halfway between the keys, exactly (linear interpolation of exact binary values).
    EXPECT_EQ(s.camera.eye, glm::dvec3(2, 0, 4));
    // Without a frame the pattern is a file name like any other, and missing.
    EXPECT_THROW(loadScene(desc, {}), IoError);
}

TEST(Library, ABlankFrameIsRefusedAndOnlyWarnedInASequence)
{
    TempDir d;
    SceneDesc desc = boxScene(writeBox(d.path + "/box.vdb"), 1.0);
    IsoSurface iso;
    iso.value = 7.0;  // the box holds 0 and 1 only
    desc.volumes[0].medium.isosurfaces = {iso};
    EXPECT_THROW(loadScene(desc, {}), ValueError);
    LoadOptions frame;
    frame.frame = 3;
    const Scene s = loadScene(desc, frame);
    ASSERT_FALSE(s.warnings.empty());
    EXPECT_EQ(s.warnings.back().rfind("frame 3: ", 0), 0u) << s.warnings.back();
}

TEST(Library, ChooseSettingMeetsItsTarget)
{
    TempDir d;
    Scene scene = loadScene(boxScene(writeBox(d.path + "/box.vdb"), 2.0), {});
    // At 64 x 48 every pixel is in the sample (under 4 x 1024 pixels): the chosen plan's frame is within the
    // target of the exact reference's (no early termination) over the whole frame.
    const std::string line = chooseSetting(scene, 1e-7, {});
    const size_t rmse = line.find("(RMSE ");
    ASSERT_NE(rmse, std::string::npos) << line;
    EXPECT_LE(std::stod(line.substr(rmse + 6)), 1e-7) << line;
    RenderStats st;
    const Image chosen = renderFrame(scene, {}, st);
    SceneDesc exactDesc = boxScene(d.path + "/box.vdb", 2.0);
    exactDesc.integrator.threshold = 0;
    const Image exact = renderFrame(loadScene(exactDesc, {}), {}, st);
    double sum = 0;
    for (size_t i = 0; i < exact.rgba.size(); ++i) sum += double(chosen.rgba[i] - exact.rgba[i]) * double(chosen.rgba[i] - exact.rgba[i]);
    EXPECT_LE(std::sqrt(sum / double(exact.rgba.size())), 1e-7) << line;
    // A loose target takes a cheaper setting, whose sampled RMSE it states and meets.
    Scene loose = loadScene(boxScene(d.path + "/box.vdb", 2.0), {});
    const std::string l = chooseSetting(loose, 0.05, {});
    const size_t at = l.find("(RMSE ");
    ASSERT_NE(at, std::string::npos) << l;
    EXPECT_LE(std::stod(l.substr(at + 6)), 0.05) << l;
    EXPECT_THROW(chooseSetting(loose, 0.0, {}), UsageError);
}
