// Emission from other grids against closed forms: an emission grid that reaches past the density, and a
// temperature grid through blackbody colour.
#include "brume/render/blackbody.h"
#include "brume/render/emission.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace brume;

namespace {

Camera orthoAlongZ()
{
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {4.3, 4.6, -20};
    cam.lookAt = {4.3, 4.6, 0};
    cam.orthoWidth = 2;
    cam.width = cam.height = 2;
    cam.prepare();
    return cam;
}

Volume box(int zLast, float v)
{
    GridBuilder b(1.0);
    b.fillBox({0, 0, 0}, {9, 9, zLast}, v);
    return b.build();
}

} // namespace

TEST(GridEmission, EmissionBeyondTheDensityIsAttenuatedExactly)
{
    // Along +z: 10 voxels of density 1 and emission e, then 10 voxels of emission e alone:
    //   L = e / sigma (1 - exp(-10 sigma)) + exp(-10 sigma) e 10.
    Volume density = box(9, 1.0f), emitter = box(19, 2.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.2, 0.1, 0.05);
    m.emissionGrid = "emission";
    m.emissionScale = 0.5;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;  // constant voxels: closed forms apply
    integ.threshold = 0.0;
    RenderPlan plan = makePlan(m, {}, integ, true);
    EXPECT_FALSE(plan.emission);  // emission proportional to density is off
    EmissionGrid eg;
    eg.grid = &emitter;
    eg.scale = m.emissionScale;
    eg.color = {1.0, 2.0, 3.0};
    plan.emissionGrids.push_back(eg);
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), &density, m, plan, integ, FilmDesc{}, {1, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double e = 2.0 * 0.5 * eg.color[c], s = m.sigmaA[c];
        double expected = e / s * -std::expm1(-10 * s) + std::exp(-10 * s) * e * 10;
        // 2-point Gauss-Legendre per voxel on exp(-sigma t): relative error ~ sigma^4 / 4320 < 1e-6.
        EXPECT_NEAR(img.pixel(0, 0)[c], expected, 1e-5 * expected) << c;
    }
    EXPECT_GT(stats.emissionLookups, 0u);
    EXPECT_EQ(stats.shadowRays, 0u);
}

TEST(GridEmission, TemperatureGridGlowsWithBlackbodyColour)
{
    Volume density = box(0, 1e-6f), temperature = box(19, 1500.0f);  // 20 voxels at 1500 * 2 = 3000 K
    MediumDesc m;
    m.sigmaA = glm::dvec3(1.0);
    m.temperatureGrid = "temperature";
    m.temperatureScale = 2.0;
    m.emissionScale = 0.25;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    RenderPlan plan = makePlan(m, {}, integ, true);
    EmissionGrid eg;
    eg.grid = &temperature;
    eg.temperature = true;
    eg.scale = 2.0;
    eg.color = glm::dvec3(0.25);
    plan.emissionGrids.push_back(eg);
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), &density, m, plan, integ, FilmDesc{}, {1, false}, stats);
    glm::dvec3 bb = blackbodyRgb(3000.0);
    for (int c = 0; c < 3; ++c) {
        double expected = bb[c] * 0.25 * 20.0 * std::exp(-1e-6);  // the 1e-6 density layer barely absorbs
        // 1e-4: the density layer's emission-side transmittance is within 1e-6 of 1 and 3000 K is a table node.
        EXPECT_NEAR(img.pixel(1, 1)[c], expected, 1e-4 * expected) << c;
    }
    EXPECT_GT(img.pixel(1, 1)[0], img.pixel(1, 1)[2]);  // 3000 K is orange
}

TEST(GridEmission, ProfileGivesTheExactDensityIntegral)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 6; ++x)
        for (int y = 0; y < 6; ++y)
            for (int z = 0; z < 6; ++z) b.setVoxel({x, y, z}, float(1 + x + 2 * y + 3 * z));
    Volume vol = b.build();
    RayContext ctx;
    ctx.vol = &vol;
    ctx.threshold = 0.0;
    glm::dvec3 o(-2, 1.3, 2.2), d = glm::normalize(glm::dvec3(1, 0.2, 0.1));
    CellRay r = toCellRay(vol, Filter::Trilinear, o, d);
    OpticalDepthProfile profile;
    WalkCounters c;
    recordProfile(ctx, r, profile, c);
    for (double t : {0.0, 1.5, 3.7, 5.2, 9.0, 100.0})
        EXPECT_NEAR(profile.to(t, r), densityIntegral(vol, Filter::Trilinear, o, d, 0.0, t), 1e-9) << t;
}
