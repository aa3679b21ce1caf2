// Several volumes: splitting one volume in two, or into two overlapping halves of its coefficients, changes
// nothing, by linearity of the density and of the optical depth.
#include "brume/core/error.h"
#include "brume/render/multi.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

using namespace brume;

namespace {

Volume boxZ(int z0, int z1)
{
    GridBuilder b(0.5);
    for (int x = -6; x < 6; ++x)
        for (int y = -6; y < 6; ++y)
            for (int z = z0; z <= z1; ++z) b.setVoxel({x, y, z}, float(0.6 + 0.3 * std::sin(0.5 * x + 0.3 * y + 0.2 * z)));
    return b.build();
}

Camera view()
{
    Camera cam;
    cam.eye = {1.3, 2.1, 20};
    cam.lookAt = {0, 0, 4};
    cam.fovDeg = 30;
    cam.width = 24;
    cam.height = 16;
    cam.prepare();
    return cam;
}

void expectSameImage(const Image& a, const Image& b, double tol)
{
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    double maxErr = 0, alpha = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i) maxErr = std::max(maxErr, double(std::abs(a.rgba[i] - b.rgba[i])));
    for (size_t i = 3; i < a.rgba.size(); i += 4) alpha += a.rgba[i];
    EXPECT_LT(maxErr, tol);
    EXPECT_GT(alpha, 10.0) << "the volumes must be in view";
}

} // namespace

TEST(SeveralVolumes, SplittingAVolumeInTwoChangesNothing)
{
    Volume whole = boxZ(0, 19), front = boxZ(10, 19), back = boxZ(0, 9);
    MediumDesc m;
    m.sigmaA = glm::dvec3(0.3, 0.5, 0.8);
    m.emission = glm::dvec3(0.4, 0.3, 0.2);
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        IntegratorDesc integ;
        integ.filter = f;
        RenderStats s1, s2;
        Image one = renderFrame(view(), &whole, m, integ, FilmDesc{}, {2, false}, s1);
        std::vector<VolumeLayer> layers{{&front, m}, {&back, m}};
        RenderPlan plan = makeMultiPlan(layers, {}, integ);
        Image two = renderFrameMulti(view(), layers, plan, integ, FilmDesc{}, {2, false}, s2);
        // Floats: the two sum the same exact integrals in a different order.
        expectSameImage(one, two, 1e-6);
    }
}

TEST(SeveralVolumes, OverlappingHalvesEqualTheWhole)
{
    Volume a = boxZ(0, 19), b = boxZ(0, 19);
    MediumDesc whole, half;
    whole.sigmaA = glm::dvec3(0.4);
    whole.sigmaS = glm::dvec3(0.2);
    whole.emission = glm::dvec3(0.3);
    half.sigmaA = whole.sigmaA * 0.5;
    half.sigmaS = whole.sigmaS * 0.5;
    half.emission = whole.emission * 0.5;
    LightDesc sun;
    sun.direction = glm::normalize(glm::dvec3(0.3, -1.0, -0.5));
    IntegratorDesc integ;
    RenderStats s1, s2;
    RenderPlan p1 = makePlan(whole, {sun}, integ, true);
    Image one = renderFrame(view(), &a, whole, p1, integ, FilmDesc{}, {2, false}, s1);
    std::vector<VolumeLayer> layers{{&a, half}, {&b, half}};
    RenderPlan p2 = makeMultiPlan(layers, {sun}, integ);
    ASSERT_TRUE(p2.scattering);
    Image two = renderFrameMulti(view(), layers, p2, integ, FilmDesc{}, {2, false}, s2);
    // Same Gauss-Legendre nodes on the same cells; shadows through both halves multiply to the whole's.
    expectSameImage(one, two, 1e-6);
    EXPECT_GT(s2.shadowRays, 0u);
}

TEST(SeveralVolumes, WhatTheyDoNotSupportIsRefused)
{
    Volume a = boxZ(0, 3), b = boxZ(5, 8);
    MediumDesc m;
    m.sigmaS = glm::dvec3(1.0);
    LightDesc sun;
    IntegratorDesc integ;
    integ.bounces = 2;
    EXPECT_THROW(makeMultiPlan({{&a, m}, {&b, m}}, {sun}, integ), UsageError);
    integ.bounces = 0;
    MediumDesc g = m;
    g.temperatureGrid = "temperature";
    EXPECT_THROW(makeMultiPlan({{&a, g}, {&b, m}}, {sun}, integ), UsageError);
    integ.type = IntegratorType::March;
    EXPECT_THROW(makeMultiPlan({{&a, MediumDesc{}}, {&b, MediumDesc{}}}, {}, integ), UsageError);
}
