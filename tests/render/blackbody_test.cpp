// Blackbody chromaticities against the published CIE 1931 Planckian locus.
#include "brume/render/blackbody.h"

#include <gtest/gtest.h>

using namespace brume;

TEST(Blackbody, ChromaticityMatchesThePlanckianLocus)
{
    // (x, y) of the Planckian locus, CIE 1931 2-degree observer (Wyszecki and Stiles, Color Science).
    struct Point { double kelvin, x, y; };
    for (Point p : {Point{1000, 0.6528, 0.3444}, Point{3000, 0.4369, 0.4041}, Point{6500, 0.3135, 0.3237},
                    Point{10000, 0.2807, 0.2884}}) {
        glm::dvec3 xyz = blackbodyXyz(p.kelvin);
        double s = xyz.x + xyz.y + xyz.z;
        // 5e-4: Krystek's approximation is within 3e-4 of the locus, and the table has 4 decimals.
        EXPECT_NEAR(xyz.x / s, p.x, 5e-4) << p.kelvin;
        EXPECT_NEAR(xyz.y / s, p.y, 5e-4) << p.kelvin;
    }
}

TEST(Blackbody, HotterIsBrighterAndWarmerIsRedder)
{
    EXPECT_NEAR(blackbodyXyz(6500).y, 1.0, 1e-12);
    EXPECT_LT(blackbodyXyz(1000).y, blackbodyXyz(3000).y);
    glm::dvec3 warm = blackbodyRgb(2000), cool = blackbodyRgb(12000);
    EXPECT_GT(warm.r / warm.b, 3.0);
    EXPECT_LT(cool.r / cool.b, 1.0);
    EXPECT_EQ(blackbodyRgb(0.0), glm::dvec3(0.0));
    EXPECT_EQ(blackbodyRgb(-5.0), glm::dvec3(0.0));
}
