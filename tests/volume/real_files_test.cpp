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
