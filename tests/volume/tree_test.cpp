// The flat tree: values as OpenVDB stores them, sanitised densities, and value ranges that bound what the
// traversal will read (plain ranges for nearest, +1 halo ranges for trilinear).
#include "brume/volume/builder.h"
#include "brume/volume/volume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <tuple>
#include <limits>
#include <random>

using namespace brume;

TEST(Tree, ValuesMatchWhatWasWritten)
{
    std::mt19937 rng(1);
    std::uniform_int_distribution<int> pos(-300, 300);
    GridBuilder b;
    std::vector<std::pair<Coord, float>> voxels;
    for (int i = 0; i < 2000; ++i) {
        Coord c{pos(rng), pos(rng), pos(rng)};
        float v = float(rng() % 1000) / 100.f + 0.01f;
        b.setVoxel(c, v);
        voxels.push_back({c, v});
    }
    Volume vol = b.build();
    std::map<std::tuple<int, int, int>, float> last;
    for (auto& [c, v] : voxels) last[{c.x, c.y, c.z}] = v;
    for (auto& [k, v] : last) EXPECT_EQ(vol.tree.valueAt({std::get<0>(k), std::get<1>(k), std::get<2>(k)}), v);
    EXPECT_EQ(vol.tree.valueAt({100000, 0, 0}), 0.f);
}

TEST(Tree, NaNInfiniteAndNegativeVoxelsBecomeZeroAndAreCounted)
{
    GridBuilder b;
    b.setVoxel({0, 0, 0}, std::numeric_limits<float>::quiet_NaN());
    b.setVoxel({1, 0, 0}, std::numeric_limits<float>::infinity());
    b.setVoxel({2, 0, 0}, -3.f);
    b.setVoxel({3, 0, 0}, 0.5f);
    Volume vol = b.build();
    EXPECT_EQ(vol.sanitized.nan, 1u);
    EXPECT_EQ(vol.sanitized.infinite, 1u);
    EXPECT_EQ(vol.sanitized.negative, 1u);
    for (int x = 0; x < 3; ++x) EXPECT_EQ(vol.tree.valueAt({x, 0, 0}), 0.f);
    EXPECT_EQ(vol.tree.valueAt({3, 0, 0}), 0.5f);
    EXPECT_EQ(vol.tree.valueRange().hi, 0.5f);
}

TEST(Tree, HaloRangesBoundEveryValueTheTrilinearFilterReads)
{
    std::mt19937 rng(2);
    std::uniform_int_distribution<int> pos(-40, 40);
    GridBuilder b;
    for (int i = 0; i < 3000; ++i) b.setVoxel({pos(rng), pos(rng), pos(rng)}, float(rng() % 7));
    b.setTile(1, {48, 0, 0}, 3.f);
    Volume vol = b.build();
    const DensityTree& t = vol.tree;
    for (const LowerNode& n : t.lowers) {
        for (int s = 0; s < LowerNode::kSlots; ++s) {
            Coord o{n.origin.x + (s >> 8) * 8, n.origin.y + ((s >> 4) & 15) * 8, n.origin.z + (s & 15) * 8};
            for (int x = 0; x < 9; ++x)
                for (int y = 0; y < 9; ++y)
                    for (int z = 0; z < 9; ++z) {
                        float v = t.valueAt({o.x + x, o.y + y, o.z + z});
                        ASSERT_GE(v, n.halo[size_t(s)].lo);
                        ASSERT_LE(v, n.halo[size_t(s)].hi);
                        if (x < 8 && y < 8 && z < 8) {
                            ASSERT_GE(v, n.plain[size_t(s)].lo);
                            ASSERT_LE(v, n.plain[size_t(s)].hi);
                        }
                    }
        }
    }
}

// A level set is stored as (half-width - distance): twice the half-width deep inside, 0 outside the band,
// the half-width on the surface (OpenVDB's sphere of radius 6 at voxel 1 has a half-width of 3 voxels).
TEST(Tree, LevelSetIsStoredSoThatItsHalfWidthIsTheZeroSurface)
{
    GridBuilder b;
    b.makeLevelSetSphere(6.0, 1.0);
    Volume vol = b.build();
    EXPECT_FLOAT_EQ(vol.levelSetZero, 3.0);
    EXPECT_EQ(vol.tree.valueAt({0, 0, 0}), 6.f);
    EXPECT_EQ(vol.tree.valueAt({9, 9, 9}), 0.f);
    EXPECT_FLOAT_EQ(vol.tree.valueAt({6, 0, 0}), 3.f);  // on the sphere: distance 0
    EXPECT_FLOAT_EQ(vol.tree.valueAt({7, 0, 0}), 2.f);  // one voxel outside
}
