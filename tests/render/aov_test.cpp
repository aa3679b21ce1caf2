// AOV layers (render/aov.h) against closed forms and against the frame's own parts: the depth of a dense
// slab's face, the emission layer against an emission-only render, the parts summing to the beauty, and
// names and header attributes read back from an EXR.
#include "brume/core/error.h"
#include "brume/io/image.h"
#include "brume/render/renderer.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

using namespace brume;
using namespace brume::test;

namespace {
std::map<std::string, const std::vector<float>*> byName(const Image& img)
{
    std::map<std::string, const std::vector<float>*> m;
    for (const ImageChannel& c : img.channels) m[c.name] = &c.values;
    return m;
}
} // namespace

// A box (z from -0.5, nearest filter) of extinction sigma seen along +z from z = -20: its transmittance
// falls to 1/2 at z = -0.5 + ln 2 / sigma, 20 + that along the view. 1e-6 relative: the bisection stops
// at 1e-9 of the range, the layer is float.
TEST(Aov, DepthIsWhereTheTransmittanceIsOneHalf)
{
    const Volume box = zBox(0, 39, 1.0f);
    for (double sigma : {0.05, 0.7}) {
        MediumDesc m;
        m.sigmaA = glm::dvec3(sigma);
        IntegratorDesc integ;
        integ.filter = Filter::Nearest;
        FilmDesc film;
        film.aovs = {"depth", "position", "samples"};
        RenderStats stats;
        const Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {}, integ), film, {1, false}, stats);
        auto ch = byName(img);
        ASSERT_TRUE(ch.count("depth.Z") && ch.count("P.Z") && ch.count("samples.Y"));
        const double z = -0.5 + std::log(2.0) / sigma;
        EXPECT_NEAR((*ch["depth.Z"])[0], 20.0 + z, 1e-6 * (20.0 + z));
        EXPECT_NEAR((*ch["P.Z"])[0], z, 1e-6 * (20.0 + z));
        EXPECT_GE((*ch["samples.Y"])[0], 1.0f);
    }
    // A thin box never reaches 1/2: no depth (infinite, as compositors read an empty depth).
    MediumDesc thin;
    thin.sigmaA = glm::dvec3(0.001);
    FilmDesc film;
    film.aovs = {"depth"};
    RenderStats stats;
    const Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&box, thin, {}, IntegratorDesc{}), film, {1, false}, stats);
    EXPECT_TRUE(std::isinf(img.channels.at(0).values[0]));
}

// Emission, single scattering and a light: the emission layer equals the render without the light (the
// same closed-form kernel without its in-scattering: to float rounding), and emission + direct is the
// beauty (the background is black).
TEST(Aov, EmissionLayerIsTheEmissionOnlyRender)
{
    const Volume box = zBox(0, 19, 1.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.03, 0.05, 0.07);
    m.sigmaS = glm::dvec3(0.1);
    m.emission = {0.2, 0.1, 0.05};
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(-1, -0.5, 0.3));
    sun.intensity = 3.0;
    for (Filter f : {Filter::Trilinear, Filter::Nearest}) {
        IntegratorDesc integ;
        integ.filter = f;
        FilmDesc film;
        film.aovs = {"beauty", "alpha", "emission", "direct", "indirect", "transmittance"};
        RenderStats s0, s1;
        const Image lit = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {sun}, integ), film, {1, false}, s0);
        const Image dark = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {}, integ), FilmDesc{}, {1, false}, s1);
        auto ch = byName(lit);
        ASSERT_EQ(lit.channels.size(), 12u);  // beauty and alpha are the main layer's
        const char* rgb[3] = {"R", "G", "B"};
        for (int p = 0; p < 4; ++p)
            for (int c = 0; c < 3; ++c) {
                const float e = (*ch[std::string("emission.") + rgb[c]])[size_t(p)];
                const float di = (*ch[std::string("direct.") + rgb[c]])[size_t(p)];
                EXPECT_NEAR(e, dark.rgba[size_t(4 * p + c)], 1e-6 * dark.rgba[size_t(4 * p + c)]);
                EXPECT_GT(di, 0.f);
                EXPECT_NEAR(e + di, lit.rgba[size_t(4 * p + c)], 1e-6 * lit.rgba[size_t(4 * p + c)]);
                EXPECT_EQ((*ch[std::string("indirect.") + rgb[c]])[size_t(p)], 0.f);  // no random walks
                EXPECT_NEAR((*ch[std::string("transmittance.") + rgb[c]])[size_t(p)], std::exp(-(m.sigmaA[c] + 0.1) * 20.0), 1e-6);
            }
    }
}

// Random walks: emission + direct + indirect is the beauty, sample by sample (to float rounding), the
// indirect part is not 0 with several bounces and is 0 with one.
TEST(Aov, WalkPartsSumToTheBeauty)
{
    const Volume box = zBox(0, 19, 1.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.02);
    m.sigmaS = glm::dvec3(0.3);
    m.emission = glm::dvec3(0.01);
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(-1, -0.5, 0.3));
    IntegratorDesc integ;
    integ.bounces = 4;
    integ.spp = 16;
    FilmDesc film;
    film.aovs = {"emission", "direct", "indirect"};
    RenderStats stats;
    const Image img = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {sun}, integ), film, {1, false}, stats);
    double indirect = 0;
    for (int p = 0; p < 4; ++p)
        for (int c = 0; c < 3; ++c) {
            const double sum = img.channels[size_t(c)].values[size_t(p)] + img.channels[3 + size_t(c)].values[size_t(p)] +
                               img.channels[6 + size_t(c)].values[size_t(p)];
            EXPECT_NEAR(sum, img.rgba[size_t(4 * p + c)], 1e-6 * img.rgba[size_t(4 * p + c)]);
            indirect += img.channels[6 + size_t(c)].values[size_t(p)];
        }
    EXPECT_GT(indirect, 0.0);
    // One bounce: everything the walks bring scattered once, so it is all direct and none indirect.
    integ.bounces = 1;
    const Image one = renderFrame(orthoAlongZ(), LoadedScene::single(&box, m, {sun}, integ), film, {1, false}, stats);
    double direct1 = 0, indirect1 = 0;
    for (int p = 0; p < 4; ++p)
        for (int c = 0; c < 3; ++c) {
            direct1 += one.channels[3 + size_t(c)].values[size_t(p)];
            indirect1 += one.channels[6 + size_t(c)].values[size_t(p)];
        }
    EXPECT_GT(direct1, 0.0);
    EXPECT_EQ(indirect1, 0.0);
}

TEST(Aov, LayersAndHeaderReadBackFromAnExr)
{
    Image img(3, 2);
    for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = float(i) * 0.25f;
    img.channels.push_back({"depth.Z", {1, 2, 3, 4, 5, std::numeric_limits<float>::infinity()}});
    img.channels.push_back({"N.X", {0, 1, 0, 1, 0, 1}});
    img.attributes = {{"brume/version", "9.9"}, {"brume/command", "brume render a.vdb -o b.exr"}};
    img.worldToCamera = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -1, -2, -3, 1};
    const std::string path = ::testing::TempDir() + "/aov_roundtrip.exr";
    writeImage(path, img);
    const Image back = readExr(path);
    std::remove(path.c_str());
    ASSERT_EQ(back.channels.size(), 2u);
    auto ch = byName(back);
    ASSERT_TRUE(ch.count("depth.Z") && ch.count("N.X"));
    EXPECT_EQ(*ch["depth.Z"], img.channels[0].values);
    EXPECT_EQ(back.rgba, img.rgba);
    std::map<std::string, std::string> attrs(back.attributes.begin(), back.attributes.end());
    EXPECT_EQ(attrs["brume/version"], "9.9");
    EXPECT_EQ(attrs["brume/command"], "brume render a.vdb -o b.exr");
    EXPECT_EQ(back.worldToCamera, img.worldToCamera);
}

TEST(Aov, UnknownLayerIsRefused)
{
    const Volume box = zBox(0, 3, 1.0f);
    FilmDesc film;
    film.aovs = {"depth", "glow"};
    RenderStats stats;
    EXPECT_THROW(renderFrame(orthoAlongZ(), LoadedScene::single(&box, MediumDesc{}, {}, IntegratorDesc{}), film, {1, false}, stats),
                 ValueError);
}
