// Grids that are not float grids, read as density: OpenVDB point data grids rasterised by OpenVDB's own
// point tools, and double and integer grids converted. Files are written here with known content.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/volume/volume.h"
#include "../convert/test_files.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>

#include <cstdlib>
#include <random>
#include <string>
#include <unistd.h>

using namespace brume;
using brume::testfiles::TempDir;

namespace {

void write(const std::string& path, openvdb::GridBase::Ptr g)
{
    openvdb::io::File f(path);
    f.write({g});
    f.close();
}

// `n` points spread in [lo, hi]^3, reproducibly.
std::vector<openvdb::Vec3f> somePoints(int n, float lo, float hi)
{
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(lo, hi);
    std::vector<openvdb::Vec3f> p;
    for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), u(rng));
    return p;
}

openvdb::points::PointDataGrid::Ptr pointGrid(const std::vector<openvdb::Vec3f>& p, double voxel)
{
    auto xf = openvdb::math::Transform::createLinearTransform(voxel);
    auto grid = openvdb::points::createPointDataGrid<openvdb::points::NullCodec, openvdb::points::PointDataGrid>(p, *xf);
    grid->setName("points");
    return grid;
}

// Sum of the density times the voxel volume, and its first moment, from the tree (voxels only).
void massAndCentre(const Volume& v, double& mass, openvdb::Vec3d& centre)
{
    mass = 0;
    centre = openvdb::Vec3d(0.0);
    const double cell = v.voxelSize.x * v.voxelSize.y * v.voxelSize.z;
    for (const LeafNode& leaf : v.tree.leaves)
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z) {
                    double d = leaf.at(x, y, z) * cell;
                    glm::dvec4 w = v.worldFromIndex * glm::dvec4(leaf.origin.x + x, leaf.origin.y + y, leaf.origin.z + z, 1.0);
                    mass += d;
                    centre += openvdb::Vec3d(w.x, w.y, w.z) * d;
                }
    centre /= mass;
}

} // namespace

// Points without attributes, each deposited in the voxel that holds it, scaled by the voxel volume: the
// total density is the point count times --point-density, and its centre is the points' mean moved by the
// rounding to voxel centres; `info` lists the count.
TEST(GridTypes, PointGridRasterisedKeepsMassAndCentre)
{
    openvdb::initialize();
    TempDir d;
    auto p = somePoints(3000, -2.f, 3.f);
    write(d / "pts.vdb", pointGrid(p, 0.5));
    InputOptions o;
    o.voxelSize = 0.25;
    o.pointDensity = 2.0;
    Volume v = loadVolume(d / "pts.vdb", "", o);
    ASSERT_FALSE(v.notes.empty());
    EXPECT_NE(v.notes[0].find("3000 points"), std::string::npos) << v.notes[0];
    double mass;
    openvdb::Vec3d centre;
    massAndCentre(v, mass, centre);
    // float accumulation of 3000 x 8 weights: 1e-5 relative.
    EXPECT_NEAR(mass, 3000 * 2.0, 1e-5 * 6000);
    openvdb::Vec3d mean(0.0);
    for (auto& q : p) mean += openvdb::Vec3d(q);
    mean /= double(p.size());
    // Rounding moves each point by up to h/2 along an axis, uniformly for points spread over many voxels:
    // the centre moves by about h / sqrt(12 N) = 0.0013 (h = 0.25, N = 3000); 0.01 is 7.5 of those.
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(centre[k], mean[k], 0.01) << k;
    std::vector<GridInfo> info = inspectFile(d / "pts.vdb");
    ASSERT_EQ(info.size(), 1u);
    EXPECT_TRUE(info[0].isPoints);
    EXPECT_EQ(info[0].pointCount, 3000u);
    ASSERT_FALSE(info[0].pointAttributes.empty());
    EXPECT_EQ(info[0].pointAttributes[0], "P (vec3s)");
}

// Points with 'pscale' and 'density' attributes: each becomes a sphere of its own radius holding its own
// density at its centre (OpenVDB's stamp falls off as 1 - r / radius), and nothing beyond its radius.
TEST(GridTypes, PointAttributesGiveRadiusAndDensity)
{
    openvdb::initialize();
    TempDir d;
    std::vector<openvdb::Vec3f> p = {{0.f, 0.f, 0.f}, {5.f, 0.f, 0.f}};
    auto grid = pointGrid(p, 1.0);
    using namespace openvdb::points;
    appendAttribute<float>(grid->tree(), "pscale");
    appendAttribute<float>(grid->tree(), "density");
    // Points are stored leaf by leaf; each leaf here holds one of the two points.
    for (auto leaf = grid->tree().beginLeaf(); leaf; ++leaf) {
        AttributeWriteHandle<openvdb::Vec3f> unused(leaf->attributeArray("P"));
        AttributeHandle<openvdb::Vec3f> pos(leaf->constAttributeArray("P"));
        AttributeWriteHandle<float> radius(leaf->attributeArray("pscale")), dens(leaf->attributeArray("density"));
        for (auto it = leaf->beginIndexOn(); it; ++it) {
            openvdb::Vec3d world = grid->transform().indexToWorld(pos.get(*it) + it.getCoord().asVec3d());
            bool first = world.x() < 2.5;
            radius.set(*it, first ? 1.5f : 2.5f);
            dens.set(*it, first ? 3.f : 7.f);
        }
    }
    write(d / "attr.vdb", grid);
    InputOptions o;
    o.voxelSize = 0.25;
    o.pointDensity = 100;  // ignored: each point has its own density
    Volume v = loadVolume(d / "attr.vdb", "", o);
    auto at = [&](double x, double y, double z) {
        glm::dvec4 i = v.indexFromWorld * glm::dvec4(x, y, z, 1.0);
        return v.tree.valueAt({int(std::lround(i.x)), int(std::lround(i.y)), int(std::lround(i.z))});
    };
    EXPECT_NEAR(at(0, 0, 0), 3.f, 1e-5);
    EXPECT_NEAR(at(5, 0, 0), 7.f, 1e-5);
    EXPECT_NEAR(at(0.75, 0, 0), 3.f * (1 - 0.75 / 1.5), 1e-5);  // half way out
    EXPECT_EQ(at(1.75, 0, 0), 0.f);                               // beyond the first radius
    EXPECT_NEAR(at(5, 2.0, 0), 7.f * (1 - 2.0 / 2.5), 1e-5);
    EXPECT_NE(v.notes[0].find("'density' attribute"), std::string::npos) << v.notes[0];
    EXPECT_NE(v.notes[0].find("'pscale'"), std::string::npos) << v.notes[0];
}

// Double and integer grids hold the same density as the float grid of the same values, said once.
TEST(GridTypes, DoubleAndIntegerGridsReadAsFloat)
{
    openvdb::initialize();
    TempDir d;
    auto dg = openvdb::DoubleGrid::create(0.0);
    dg->setName("density");
    dg->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
    auto ig = openvdb::Int32Grid::create(0);
    ig->setName("labels");
    for (int i = 0; i < 20; ++i)
        for (int j = 0; j < 9; ++j) {
            dg->tree().setValue({i, j, i - j}, 0.125 * (i + j) + 1e-12);
            ig->tree().setValue({i, j, 3}, i * j);
        }
    write(d / "double.vdb", dg);
    write(d / "int.vdb", ig);
    Volume v = loadVolume(d / "double.vdb", "");
    ASSERT_EQ(v.notes.size(), 1u);
    EXPECT_NE(v.notes[0].find("double values read as float"), std::string::npos) << v.notes[0];
    EXPECT_EQ(v.tree.valueAt({7, 4, 3}), float(0.125 * 11 + 1e-12));
    EXPECT_DOUBLE_EQ(v.voxelSize.x, 0.1);
    Volume w = loadVolume(d / "int.vdb", "");
    EXPECT_EQ(w.tree.valueAt({6, 5, 3}), 30.f);
    EXPECT_EQ(w.gridName, "labels");
}

// A grid whose background is not 0 would fill all space outside its tree: refused with one line that says
// how to make it 0; converted with --set-background 0, it renders with the same voxels.
TEST(GridTypes, NonZeroBackgroundIsRefusedAndCanBeMadeZero)
{
    openvdb::initialize();
    TempDir d;
    auto g = openvdb::FloatGrid::create(0.25f);
    g->setName("density");
    for (int i = 0; i < 10; ++i) g->tree().setValue({i, 2 * i, 3}, 1.f + float(i));
    write(d / "bg.vdb", g);
    try {
        loadVolume(d / "bg.vdb", "");
        FAIL() << "a grid with background 0.25 was read as if its outside were empty";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("--set-background 0"), std::string::npos) << e.what();
    }
    ConvertOptions o;
    o.quiet = true;
    o.ops.push_back({ConvertOp::Kind::SetBackground, {0.0}});
    convertFile(d / "bg.vdb", d / "zero.vdb", o);
    Volume v = loadVolume(d / "zero.vdb", "");
    EXPECT_EQ(v.tree.valueAt({4, 8, 3}), 5.f);
    EXPECT_EQ(v.tree.valueAt({4, 9, 3}), 0.f);  // an inactive voxel that held the old background
}
