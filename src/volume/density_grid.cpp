// Which grid of a .vdb file is the density, and that grid as floats: float grids as they are, the other
// scalar types converted, OpenVDB point data grids rasterised with OpenVDB's own point rasteriser.
#include "read_grids.h"
#include "brume/core/error.h"

#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/points/PointRasterizeFrustum.h>

#include <cstdio>

namespace brume {
namespace {

bool isScalar(const openvdb::GridBase& g)
{
    return g.isType<openvdb::FloatGrid>() || g.isType<openvdb::DoubleGrid>() || g.isType<openvdb::Int32Grid>() ||
           g.isType<openvdb::Int64Grid>() || g.isType<openvdb::BoolGrid>();
}

std::string label(const openvdb::GridBase& g) { return "'" + g.getName() + "' (" + g.valueType() + ")"; }

// A copy of g's tree with its values converted to float, with g's name, transform, class and metadata.
template <class GridT>
openvdb::FloatGrid::Ptr converted(const openvdb::GridBase::Ptr& base)
{
    auto g = openvdb::gridPtrCast<GridT>(base);
    if (!g) return nullptr;
    auto tree = std::make_shared<openvdb::FloatTree>(g->tree());  // OpenVDB's value-converting copy
    auto out = openvdb::FloatGrid::create(tree);
    static_cast<openvdb::MetaMap&>(*out) = static_cast<const openvdb::MetaMap&>(*g);
    out->setTransform(g->transform().copy());
    out->setName(g->getName());
    out->setGridClass(g->getGridClass());
    return out;
}

openvdb::FloatGrid::Ptr rasterisePoints(const openvdb::points::PointDataGrid::Ptr& points, const std::string& path,
                                        const InputOptions& o, std::vector<std::string>& notes)
{
    using namespace openvdb::points;
    const auto& tree = points->constTree();
    auto leaf = tree.cbeginLeaf();
    const openvdb::Index64 count = pointCount(tree);
    bool pscale = false, density = false;
    if (leaf) {
        const AttributeSet::Descriptor& desc = leaf->attributeSet().descriptor();
        size_t p = desc.find("pscale"), d = desc.find("density");
        pscale = p != AttributeSet::INVALID_POS && desc.valueType(p) == "float";
        density = d != AttributeSet::INVALID_POS && desc.valueType(d) == "float";
    }
    openvdb::math::Transform::Ptr xf =
        o.voxelSize > 0 ? openvdb::math::Transform::createLinearTransform(o.voxelSize) : points->transform().copy();
    if (!xf->isLinear()) throw IoError(path + ": point grid '" + points->getName() + "' has a non-linear transform");
    FrustumRasterizerSettings settings(*xf);
    // Each point a sphere of radius pscale (or --point-radius) whose density falls off linearly to its edge;
    // spheres under sqrt(3) voxels, and points without a radius, go whole into the voxel that holds them,
    // as density per unit volume (OpenVDB's rules).
    settings.useRadius = pscale || o.pointRadius > 0;
    settings.radiusAttribute = "pscale";
    settings.radiusScale = float(pscale ? 1.0 : o.pointRadius);
    settings.scaleByVoxelVolume = !settings.useRadius;
    FrustumRasterizer<PointDataGrid> raster(settings);
    PointDataGrid::ConstPtr cp = points;
    raster.addPoints(cp);
    openvdb::FloatGrid::Ptr out = density ? raster.rasterizeDensity("density", RasterMode::ACCUMULATE)
                                          : raster.rasterizeUniformDensity(RasterMode::ACCUMULATE, false, float(o.pointDensity));
    out->setName(points->getName());
    out->setGridClass(openvdb::GRID_FOG_VOLUME);
    char b[512];
    std::snprintf(b, sizeof b,
                  "point grid '%s': %llu points rasterised as density at voxel size %g: %s, %s", points->getName().c_str(),
                  (unsigned long long)count, xf->voxelSize()[0],
                  density ? "density from their 'density' attribute" : ("density " + std::to_string(o.pointDensity) + " each").c_str(),
                  pscale ? "radius from 'pscale'"
                         : o.pointRadius > 0 ? ("radius " + std::to_string(o.pointRadius)).c_str() : "each in the voxel that holds it");
    notes.push_back(b);
    return out;
}

} // namespace

bool gridIndex(const std::string& name, size_t& index)
{
    if (name.size() < 2 || name[0] != '#' || name.size() > 10) return false;
    index = 0;
    for (size_t i = 1; i < name.size(); ++i) {
        if (name[i] < '0' || name[i] > '9') return false;
        index = index * 10 + size_t(name[i] - '0');
    }
    return true;
}

namespace {

// Where several grids share the chosen one's name (real files hold three grids all named 'density'), the
// others can only be reached by index: said once.
void noteSameName(const openvdb::GridPtrVec& grids, size_t chosen, std::vector<std::string>* notes)
{
    std::string others;
    size_t count = 0;
    for (size_t i = 0; i < grids.size(); ++i)
        if (grids[i]->getName() == grids[chosen]->getName()) {
            ++count;
            others += (others.empty() ? "#" : ", #") + std::to_string(i);
        }
    if (count > 1 && notes)
        notes->push_back(std::to_string(count) + " grids are named '" + grids[chosen]->getName() + "' (" + others + "): #" +
                         std::to_string(chosen) + " is read (--grid #I reads the I-th grid, as brume info numbers them)");
}

} // namespace

openvdb::GridBase::Ptr findGrid(const openvdb::GridPtrVec& grids, const std::string& name, const std::string& path,
                                std::vector<std::string>* notes)
{
    std::string names;
    for (size_t i = 0; i < grids.size(); ++i) names += (names.empty() ? "#" : ", #") + std::to_string(i) + " " + label(*grids[i]);
    size_t index = 0;
    if (gridIndex(name, index)) {
        if (index >= grids.size())
            throw IoError(path + ": no grid " + name + " (grids are numbered from #0); the file holds " + names);
        return grids[index];
    }
    for (size_t i = 0; i < grids.size(); ++i)
        if (grids[i]->getName() == name) {
            noteSameName(grids, i, notes);
            return grids[i];
        }
    throw IoError(path + ": no grid named '" + name + "'; the file holds " + names);
}

openvdb::GridBase::Ptr chooseDensityGrid(const openvdb::GridPtrVec& grids, const std::string& name, const std::string& path,
                                         std::vector<std::string>* notes)
{
    if (grids.empty()) throw IoError(path + ": holds no grids (empty or truncated file)");
    if (!name.empty()) return findGrid(grids, name, path, notes);
    // The first float grid; else the first other scalar grid; else the first point grid.
    for (auto kind : {0, 1, 2})
        for (size_t i = 0; i < grids.size(); ++i) {
            const openvdb::GridBase& g = *grids[i];
            if (kind == 0 ? g.isType<openvdb::FloatGrid>() : kind == 1 ? isScalar(g) : g.isType<openvdb::points::PointDataGrid>()) {
                noteSameName(grids, i, notes);
                return grids[i];
            }
        }
    std::string names;
    for (const auto& g : grids) names += (names.empty() ? "" : ", ") + label(*g);
    throw IoError(path + ": no scalar or point grid to read as density; the file holds " + names);
}

openvdb::FloatGrid::Ptr asDensityGrid(const openvdb::GridBase::Ptr& g, const std::string& path, const InputOptions& o,
                                      std::vector<std::string>& notes)
{
    if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(g)) return f;
    if (auto p = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(g)) return rasterisePoints(p, path, o, notes);
    openvdb::FloatGrid::Ptr f = converted<openvdb::DoubleGrid>(g);
    if (!f) f = converted<openvdb::Int32Grid>(g);
    if (!f) f = converted<openvdb::Int64Grid>(g);
    if (!f) f = converted<openvdb::BoolGrid>(g);
    if (!f)
        throw IoError(path + ": grid " + label(*g) +
                      " holds no scalar values; brume reads float, double, int32, int64 and bool grids and point grids as density");
    notes.push_back("grid " + label(*g) + ": its " + g->valueType() + " values read as float density");
    return f;
}

PointGridInfo describePoints(const openvdb::GridBase::Ptr& g)
{
    PointGridInfo info;
    auto p = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(g);
    if (!p) return info;
    info.isPoints = true;
    info.count = openvdb::points::pointCount(p->constTree());
    if (auto leaf = p->constTree().cbeginLeaf()) {
        const auto& desc = leaf->attributeSet().descriptor();
        for (const auto& [attr, index] : desc.map()) info.attributes.push_back(attr + " (" + desc.valueType(index) + ")");
    }
    return info;
}

} // namespace brume
