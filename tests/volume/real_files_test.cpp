// Real .vdb files made by other people (../shared/data/vdb): each loads, and its first float grid renders
// to a finite, non-blank picture (or exactly the background where the grid is empty).
#include "brume/core/error.h"
#include "brume/render/renderer.h"
#include "brume/volume/volume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <dirent.h>
#include <string>

using namespace brume;

namespace {
// Under CI the shared files must be there (as convert_real.sh and the fuzz guard require).
bool underCi()
{
    const char* ci = std::getenv("CI");
    return ci && std::string(ci) == "true";
}

std::vector<std::string> vdbFiles()
{
    std::vector<std::string> files;
    DIR* d = opendir(BRUME_SHARED_DATA);
    if (!d) return files;
    while (dirent* e = readdir(d)) {
        std::string n = e->d_name;
        if (n.size() > 4 && n.substr(n.size() - 4) == ".vdb") files.push_back(std::string(BRUME_SHARED_DATA) + "/" + n);
    }
    closedir(d);
    std::sort(files.begin(), files.end());
    return files;
}
} // namespace

TEST(RealFiles, Vec3GridLoadsAsColourComponents)
{
    std::string f = std::string(BRUME_SHARED_DATA) + "/voxelviewer_hspots.vdb";
    if (vdbFiles().empty()) {
        if (underCi()) FAIL() << BRUME_SHARED_DATA << " is not here and CI=true";
        GTEST_SKIP() << BRUME_SHARED_DATA << " is not here";
    }
    std::vector<Volume> parts = loadVectorComponents(f, "colorGrid");
    ASSERT_EQ(parts.size(), 3u);
    // The grid's largest magnitude is sqrt(3) (info says 1.73205): components in [0, 1], some at 1.
    float hi = 0;
    for (const Volume& v : parts) {
        EXPECT_LE(v.tree.valueRange().hi, 1.0f);
        hi = std::max(hi, v.tree.valueRange().hi);
    }
    EXPECT_EQ(hi, 1.0f);
    EXPECT_THROW(loadVectorComponents(f, "distanceField"), IoError);
    EXPECT_THROW(loadVectorComponents(f, "nope"), IoError);
}

TEST(RealFiles, EveryFloatGridRendersFinitePixels)
{
    auto files = vdbFiles();
    if (files.empty()) {
        if (underCi()) FAIL() << BRUME_SHARED_DATA << " is not here and CI=true";
        GTEST_SKIP() << BRUME_SHARED_DATA << " is not here";
    }
    int rendered = 0;
    for (const std::string& f : files) {
        bool hasFloat = false;
        for (const GridInfo& g : inspectFile(f)) hasFloat = hasFloat || g.type == "float";
        if (!hasFloat) {
            EXPECT_THROW(loadVolume(f, ""), IoError) << f;
            continue;
        }
        Volume vol = loadVolume(f, "");
        for (Filter filter : {Filter::Nearest, Filter::Trilinear}) {
            glm::dvec3 lo, hi;
            vol.densityBoundsWorld(filter == Filter::Trilinear, lo, hi);
            Camera cam = frameBox(lo, hi, CameraType::Perspective, 40, 48, 27);
            cam.prepare();
            MediumDesc m;
            m.emission = glm::dvec3(0.5);
            IntegratorDesc integ;
            integ.filter = filter;
            RenderStats stats;
            Image img = renderFrame(cam, LoadedScene::single(&vol, m, {}, integ), FilmDesc{}, {2, false}, stats);
            double alpha = 0;
            for (size_t i = 0; i < img.rgba.size(); ++i) ASSERT_TRUE(std::isfinite(img.rgba[i])) << f;
            for (size_t i = 3; i < img.rgba.size(); i += 4) alpha += img.rgba[i];
            if (vol.tree.hasDensity()) EXPECT_GT(alpha, 1.0) << f << ": blank picture of a non-empty grid";
            else EXPECT_EQ(alpha, 0.0) << f;
        }
        // Lit: single scattering through the transmittance cache, and random walks; every pixel finite.
        glm::dvec3 lo, hi;
        vol.densityBoundsWorld(true, lo, hi);
        Camera cam = frameBox(lo, hi, CameraType::Perspective, 40, 24, 14);
        cam.prepare();
        MediumDesc m;
        m.sigmaS = glm::dvec3(2.0);
        LightDesc sun, sky;
        sun.direction = {0.2, -1.0, -0.6};
        sky.type = LightDesc::Type::Environment;
        sky.color = glm::dvec3(0.3);
        for (int bounces : {0, 2}) {
            IntegratorDesc integ;
            integ.shadowCache = true;
            integ.bounces = bounces;
            RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {sun, sky}, integ));
            RenderStats stats;
            Image img = renderFrame(cam, plan, FilmDesc{}, {2, false}, stats);
            for (float v : img.rgba) ASSERT_TRUE(std::isfinite(v)) << f << " bounces " << bounces;
        }
        ++rendered;
    }
    EXPECT_GE(rendered, 5);
}

// The lecture's two compositing orders on associated colours give the same image on real data: front to
// back (with early termination at 1e-6) and back to front from the far end, through a transfer function
// and through a scattering medium lit by a sun. They sum the same pieces in another order; what early
// termination leaves out is below 1e-6 of the transmittance: 2e-6 per pixel (float pixels add 6e-8).
TEST(RealFiles, BackToFrontEqualsFrontToBack)
{
    const std::string f = std::string(BRUME_SHARED_DATA) + "/taichi_cloud.vdb";
    if (vdbFiles().empty()) {
        if (underCi()) FAIL() << BRUME_SHARED_DATA << " is not here and CI=true";
        GTEST_SKIP() << BRUME_SHARED_DATA << " is not here";
    }
    Volume vol = loadVolume(f, "");
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, CameraType::Perspective, 40, 40, 24);
    cam.prepare();
    MediumDesc tf;
    tf.transfer = parseTransferFunction("0:0,0,0,0;0.2:0.2,0.4,1,0.5;0.6:1,0.8,0.3,3;1:1,1,1,6", "test");
    MediumDesc lit;
    lit.sigmaA = glm::dvec3(0.1);
    lit.sigmaS = glm::dvec3(0.6, 0.5, 0.4);
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(0.3, -1, -0.4));
    for (const auto& [m, lights] : {std::make_pair(tf, std::vector<LightDesc>{}), std::make_pair(lit, std::vector<LightDesc>{sun})}) {
        IntegratorDesc integ;
        RenderStats a, b;
        Image front = renderFrame(cam, LoadedScene::single(&vol, m, lights, integ), FilmDesc{}, {2, false}, a);
        integ.backToFront = true;
        RenderPlan plan = makePlan(LoadedScene::single(&vol, m, lights, integ));
        EXPECT_EQ(plan.kernel, RayKernel::Layered);
        Image back = renderFrame(cam, plan, FilmDesc{}, {2, false}, b);
        double worst = 0, alpha = 0;
        for (size_t i = 0; i < front.rgba.size(); ++i) worst = std::max(worst, double(std::abs(front.rgba[i] - back.rgba[i])));
        for (size_t i = 3; i < front.rgba.size(); i += 4) alpha += front.rgba[i];
        EXPECT_LT(worst, 2e-6);
        EXPECT_GT(alpha, 10.0) << "the cloud is in view";
        // Back to front walks the whole ray. Front to back stops the density's walk where the ray turns
        // opaque, and records a transfer function's in windows of 48 cells, each only while the ray is not
        // opaque: on this thin cloud few rays turn opaque, so there the counts agree but for the cells
        // that window edges split in two (5%).
        if (lights.empty()) EXPECT_NEAR(double(a.cells), double(b.cells), 0.05 * double(b.cells));
        else EXPECT_GT(b.cells, a.cells) << "back to front walks past where front to back stops";
    }
}
