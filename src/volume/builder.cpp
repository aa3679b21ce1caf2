#include "brume/volume/builder.h"
#include "brume/core/error.h"
#include "from_grid.h"

#include <openvdb/io/File.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cstdio>

namespace brume {

struct GridBuilder::Impl {
    openvdb::FloatGrid::Ptr grid;
    openvdb::FloatGrid::Accessor acc;
    explicit Impl(openvdb::FloatGrid::Ptr g) : grid(g), acc(g->getAccessor()) {}
};

GridBuilder::GridBuilder(double voxelSize)
{
    initOpenVdb();
    auto grid = openvdb::FloatGrid::create(0.f);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxelSize));
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    mImpl = std::make_unique<Impl>(grid);
}

GridBuilder::~GridBuilder() = default;

void GridBuilder::setTransform(const glm::dmat4& w)
{
    // A uniform scale and a translation go through a scale map: OpenVDB refuses affine maps with tiny
    // determinants (1e-6 voxels) as nearly singular, but not scale maps.
    bool uniform = w[0][0] > 0 && w[0][0] == w[1][1] && w[0][0] == w[2][2] && w[3][3] == 1.0;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 4; ++r) uniform = uniform && (r == c || w[c][r] == 0.0);
    if (uniform) {
        auto xf = openvdb::math::Transform::createLinearTransform(w[0][0]);
        xf->postTranslate(openvdb::Vec3d(w[3][0], w[3][1], w[3][2]));
        mImpl->grid->setTransform(xf);
        return;
    }
    openvdb::Mat4d m;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m(c, r) = w[c][r];
    mImpl->grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
}

void GridBuilder::setVoxel(const Coord& ijk, float value) { mImpl->acc.setValueOn({ijk.x, ijk.y, ijk.z}, value); }

void GridBuilder::fillBox(const Coord& lo, const Coord& hi, float value)
{
    mImpl->grid->tree().fill(openvdb::CoordBBox({lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z}), value, true);
    mImpl->acc.clear();
}

void GridBuilder::setTile(int level, const Coord& ijk, float value)
{
    BRUME_CHECK(level >= 1 && level <= 3, "level=" + std::to_string(level));
    mImpl->grid->tree().addTile(unsigned(level), {ijk.x, ijk.y, ijk.z}, value, true);
    mImpl->acc.clear();
}

void GridBuilder::prune()
{
    mImpl->grid->tree().prune();
    mImpl->acc.clear();
}

void GridBuilder::makeLevelSetSphere(double radius, double voxelSize)
{
    auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(float(radius), openvdb::Vec3f(0.f),
                                                                          float(voxelSize));
    mImpl = std::make_unique<Impl>(grid);
}

Volume GridBuilder::build(const std::string& name) const
{
    openvdb::FloatGrid::Ptr copy = mImpl->grid->deepCopy();
    copy->setName(name);
    return volumeFromGrid(*copy, "<memory>");
}

void GridBuilder::write(const std::string& path, const std::string& name) const { writeGrids(path, {{name, this}}); }

void GridBuilder::writeGrids(const std::string& path, const std::vector<std::pair<std::string, const GridBuilder*>>& grids,
                             const std::vector<std::pair<std::string, Components>>& vectors)
{
    openvdb::GridPtrVec out;
    for (const auto& [name, builder] : grids) {
        builder->mImpl->grid->setName(name);
        out.push_back(builder->mImpl->grid);
    }
    for (const auto& [name, parts] : vectors) {
        auto vec = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.f));
        vec->setTransform(parts[0]->mImpl->grid->transform().copy());
        vec->setName(name);
        auto acc = vec->getAccessor();
        for (int k = 0; k < 3; ++k) {
            const openvdb::FloatGrid& g = *parts[size_t(k)]->mImpl->grid;
            for (auto it = g.cbeginValueOn(); it; ++it) {
                const openvdb::CoordBBox box = it.getBoundingBox();
                for (auto c = box.begin(); c; ++c) {
                    openvdb::Vec3s v = acc.getValue(*c);
                    v[k] = *it;
                    acc.setValue(*c, v);
                }
            }
        }
        out.push_back(vec);
    }
    std::string tmp = path + ".tmp";
    try {
        openvdb::io::File file(tmp);
        file.write(out);
        file.close();
    } catch (const std::exception& e) {
        std::remove(tmp.c_str());
        throw IoError(path + ": cannot write: " + e.what());
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw IoError(path + ": cannot write (rename failed)");
    }
}

} // namespace brume
