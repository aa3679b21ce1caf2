// Emission from other grids against closed forms: an emission grid that reaches past the density, and a
// temperature grid through blackbody colour.
#include "brume/render/blackbody.h"
#include "brume/render/profile.h"
#include "brume/render/renderer.h"
#include "brume/volume/builder.h"
#include "scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace brume;
using namespace brume::test;


TEST(GridEmission, EmissionBeyondTheDensityIsAttenuatedExactly)
{
    // Along +z: 10 voxels of density 1 and emission e, then 10 voxels of emission e alone:
    //   L = e / sigma (1 - exp(-10 sigma)) + exp(-10 sigma) e 10.
    Volume density = zBox(0, 9, 1.0f), emitter = zBox(0, 19, 2.0f);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.2, 0.1, 0.05);
    m.emissionGrid = "emission";
    m.emissionScale = 0.5;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;  // constant voxels: closed forms apply
    integ.threshold = 0.0;
    m.emission = {1.0, 2.0, 3.0};  // the emission grid's colour
    LoadedScene scene = LoadedScene::single(&density, m, {}, integ);
    scene.volumes[0].grids["emission"] = &emitter;
    RenderPlan plan = makePlan(scene);
    ASSERT_EQ(plan.layers.size(), 2u);
    EXPECT_EQ(plan.kernel, RayKernel::Layered);
    MediumCoeffs densityCoeffs;
    ASSERT_TRUE(plan.layers[0].medium->proportional(densityCoeffs));
    EXPECT_EQ(densityCoeffs.emission, glm::dvec3(0.0));  // emission proportional to density is off
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), plan, FilmDesc{}, {1, false}, stats);
    for (int c = 0; c < 3; ++c) {
        double e = 2.0 * 0.5 * m.emission[c], s = m.sigmaA[c];
        double expected = e / s * -std::expm1(-10 * s) + std::exp(-10 * s) * e * 10;
        // 2-point Gauss-Legendre per voxel on exp(-sigma t): relative error ~ sigma^4 / 4320 < 1e-6.
        EXPECT_NEAR(img.pixel(0, 0)[c], expected, 1e-5 * expected) << c;
    }
    EXPECT_GT(stats.emissionLookups, 0u);
    EXPECT_EQ(stats.shadowRays, 0u);
}

TEST(GridEmission, TemperatureGridGlowsWithBlackbodyColour)
{
    Volume density = zBox(0, 0, 1e-6f), temperature = zBox(0, 19, 1500.0f);  // 20 voxels at 1500 * 2 = 3000 K
    MediumDesc m;
    m.sigmaA = glm::dvec3(1.0);
    m.temperatureGrid = "temperature";
    m.temperatureScale = 2.0;
    m.emissionScale = 0.25;
    IntegratorDesc integ;
    integ.filter = Filter::Nearest;
    integ.threshold = 0.0;
    LoadedScene scene = LoadedScene::single(&density, m, {}, integ);
    scene.volumes[0].grids["temperature"] = &temperature;
    RenderStats stats;
    Image img = renderFrame(orthoAlongZ(), scene, FilmDesc{}, {1, false}, stats);
    // Published values, not the code under test: the pixel's chromaticity is the CIE 1931 Planckian
    // locus at 3000 K (x 0.4369, y 0.4041; Wyszecki and Stiles), and its luminance is 0.25 * 20 voxels
    // times Y(3000 K) / Y(6500 K), Planck's law integrated against the CIE 1931 y-bar table at 10 nm.
    static const double ybar[41] = {0.000039, 0.000120, 0.000396, 0.001210, 0.004000, 0.011600, 0.023000, 0.038000, 0.060000,
                                    0.090980, 0.139020, 0.208020, 0.323000, 0.503000, 0.710000, 0.862000, 0.954000, 0.994950,
                                    0.995000, 0.952000, 0.870000, 0.757000, 0.631000, 0.503000, 0.381000, 0.265000, 0.175000,
                                    0.107000, 0.061000, 0.032000, 0.017000, 0.008210, 0.004102, 0.002091, 0.001047, 0.000520,
                                    0.000249, 0.000120, 0.000060, 0.000030, 0.000015};
    auto Y = [&](double kelvin) {
        const double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23;
        double sum = 0;
        for (int i = 0; i < 41; ++i) {
            double l = (380.0 + 10.0 * i) * 1e-9;
            sum += ybar[i] * 2.0 * h * c * c / std::pow(l, 5) / std::expm1(h * c / (l * k * kelvin));
        }
        return sum;
    };
    const float* p = img.pixel(1, 1);
    // linear sRGB (D65) to XYZ
    double X = 0.4124564 * p[0] + 0.3575761 * p[1] + 0.1804375 * p[2], Yp = 0.2126729 * p[0] + 0.7151522 * p[1] + 0.0721750 * p[2],
           Z = 0.0193339 * p[0] + 0.1191920 * p[1] + 0.9503041 * p[2];
    // 5e-4: Krystek's approximation of the locus is within 3e-4 of it, and the table has 4 decimals.
    EXPECT_NEAR(X / (X + Yp + Z), 0.4369, 5e-4);
    EXPECT_NEAR(Yp / (X + Yp + Z), 0.4041, 5e-4);
    // 2e-3: brume integrates Planck against Wyman et al.'s fit of y-bar, whose ratio departs from the
    // table's by 1.3e-3 at 3000 K; the 1e-6 density layer and float pixels add nothing at this size.
    const double expectedY = 0.25 * 20.0 * Y(3000.0) / Y(6500.0);
    EXPECT_NEAR(Yp, expectedY, 2e-3 * expectedY);
    // The integral itself, against brume's own colour (just checked): a constant emission over 20 voxels
    // behind a layer of optical depth 1e-6 is exact up to that layer's transmittance and float pixels.
    glm::dvec3 bb = blackbodyRgb(3000.0);
    for (int c = 0; c < 3; ++c) {
        double expected = bb[c] * 0.25 * 20.0 * std::exp(-1e-6);
        EXPECT_NEAR(p[c], expected, 1e-6 * expected) << c;
    }
    EXPECT_GT(p[0], p[2]);  // 3000 K is orange
}

TEST(GridEmission, ProfileGivesTheExactDensityIntegral)
{
    GridBuilder b(1.0);
    for (int x = 0; x < 6; ++x)
        for (int y = 0; y < 6; ++y)
            for (int z = 0; z < 6; ++z) b.setVoxel({x, y, z}, float(1 + x + 2 * y + 3 * z));
    Volume vol = b.build();
    glm::dvec3 o(-2, 1.3, 2.2), d = glm::normalize(glm::dvec3(1, 0.2, 0.1));
    CellRay r = toCellRay(vol, Filter::Trilinear, o, d);
    RayProfile profile;
    WalkCounters c;
    recordProfile(vol, Filter::Trilinear, r, std::numeric_limits<double>::infinity(), 0.0, std::numeric_limits<double>::infinity(),
                  profile, c);
    size_t cursor = 0;  // moved forwards and back: the lookups do not depend on where it was
    for (double t : {0.0, 1.5, 3.7, 5.2, 9.0, 100.0, 3.7, 0.0, 5.2})
        EXPECT_NEAR(profile.to(t, r, cursor), densityIntegral(vol, Filter::Trilinear, o, d, 0.0, t), 1e-9) << t;
}
