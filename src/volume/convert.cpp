#include "convert.h"
#include "brume/core/error.h"

#include <openvdb/tools/LevelSetUtil.h>

#include <cmath>
#include <mutex>

namespace brume {
namespace {

using FloatTree = openvdb::FloatTree;
using Root = FloatTree::RootNodeType;
using Upper = Root::ChildNodeType;
using Lower = Upper::ChildNodeType;
using Leaf = Lower::ChildNodeType;
static_assert(Upper::LOG2DIM == 5 && Lower::LOG2DIM == 4 && Leaf::LOG2DIM == 3, "brume expects a 5-4-3 tree");

float sanitize(float v, SanitizeReport& rep)
{
    if (std::isnan(v)) { ++rep.nan; return 0.f; }
    if (std::isinf(v)) { ++rep.infinite; return 0.f; }
    if (v < 0.f) { ++rep.negative; return 0.f; }
    return v;
}

Coord toCoord(const openvdb::Coord& c) { return {c.x(), c.y(), c.z()}; }

void copyLower(const Lower& src, DensityTree& tree, LowerNode& dst, SanitizeReport& rep)
{
    for (auto it = src.cbeginChildAll(); it; ++it) {
        float v = 0.f;
        const Leaf* leaf = it.probeChild(v);
        size_t n = it.pos();
        if (!leaf) { dst.tile[n] = sanitize(v, rep); continue; }
        LeafNode out;
        out.origin = toCoord(leaf->origin());
        for (int i = 0; i < 729; ++i) out.v[i] = 0.f;
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z)
                    out.v[LeafNode::index(x, y, z)] = sanitize(leaf->getValue(openvdb::Index((x << 6) | (y << 3) | z)), rep);
        dst.child[n] = uint32_t(tree.leaves.size());
        tree.leaves.push_back(out);
    }
}

void copyTree(const FloatTree& src, DensityTree& tree, SanitizeReport& rep)
{
    const Root& root = src.root();
    for (auto it = root.cbeginChildAll(); it; ++it) {
        float v = 0.f;
        const Upper* upper = it.probeChild(v);
        RootEntry e;
        e.origin = toCoord(it.getCoord());
        if (!upper) {
            e.tile = sanitize(v, rep);
            if (e.tile == 0.f) continue;
            tree.root.push_back(e);
            continue;
        }
        e.child = uint32_t(tree.uppers.size());
        tree.uppers.emplace_back(toCoord(upper->origin()));
        for (auto jt = upper->cbeginChildAll(); jt; ++jt) {
            float w = 0.f;
            const Lower* lower = jt.probeChild(w);
            size_t n = jt.pos();
            if (!lower) { tree.uppers[e.child].tile[n] = sanitize(w, rep); continue; }
            uint32_t li = uint32_t(tree.lowers.size());
            tree.lowers.emplace_back(toCoord(lower->origin()));
            tree.uppers[e.child].child[n] = li;
            copyLower(*lower, tree, tree.lowers[li], rep);
        }
        tree.root.push_back(e);
    }
    tree.finalize();
}

} // namespace

Volume volumeFromGrid(openvdb::FloatGrid& grid, const std::string& file)
{
    Volume vol;
    vol.file = file;
    vol.gridName = grid.getName();
    const openvdb::math::Transform& xf = grid.transform();
    if (!xf.isLinear())
        throw IoError(file + ": grid '" + vol.gridName + "' has a non-linear (frustum) transform, which brume cannot render");
    openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    // OpenVDB multiplies row vectors (world = index * M); GLM columns: W[col][row] = M(col, row).
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) vol.worldFromIndex[c][r] = m(c, r);
    double det = glm::determinant(glm::dmat3(vol.worldFromIndex));
    bool finite = true;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) finite = finite && std::isfinite(vol.worldFromIndex[c][r]);
    if (!finite || !(std::abs(det) > 0.0) || !std::isfinite(det))
        throw IoError(file + ": grid '" + vol.gridName + "' has a singular or non-finite transform");
    vol.indexFromWorld = glm::inverse(vol.worldFromIndex);
    for (int k = 0; k < 3; ++k) vol.voxelSize[k] = glm::length(glm::dvec3(vol.worldFromIndex[k]));

    if (grid.getGridClass() == openvdb::GRID_LEVEL_SET) {
        openvdb::tools::sdfToFogVolume(grid);
        vol.levelSetConverted = true;
    }
    // Outside its tree a grid holds its background everywhere, out to infinity. brume's medium is empty
    // there; a grid whose background is not 0 would need a medium filling all space, so it is refused
    // rather than rendered as if its outside were empty.
    if (grid.background() != 0.f)
        throw IoError(file + ": grid '" + vol.gridName + "' has background " + std::to_string(grid.background()) +
                      ", which would fill all space outside its tree; brume renders grids whose outside is empty (if " +
                      "the background means empty, make it 0: brume convert IN OUT.vdb --set-background 0)");
    copyTree(grid.tree(), vol.tree, vol.sanitized);
    return vol;
}

void Volume::densityBoundsWorld(bool trilinear, glm::dvec3& lo, glm::dvec3& hi) const
{
    if (!tree.hasDensity()) {
        lo = glm::dvec3(-0.5);
        hi = glm::dvec3(0.5);
        return;
    }
    double reach = trilinear ? 1.0 : 0.5;
    glm::dvec3 a(tree.densityMin.x - reach, tree.densityMin.y - reach, tree.densityMin.z - reach);
    glm::dvec3 b(tree.densityMax.x + reach, tree.densityMax.y + reach, tree.densityMax.z + reach);
    lo = glm::dvec3(1e300);
    hi = glm::dvec3(-1e300);
    for (int c = 0; c < 8; ++c) {
        glm::dvec3 p((c & 4) ? b.x : a.x, (c & 2) ? b.y : a.y, (c & 1) ? b.z : a.z);
        glm::dvec3 w = glm::dvec3(worldFromIndex * glm::dvec4(p, 1.0));
        lo = glm::min(lo, w);
        hi = glm::max(hi, w);
    }
}

} // namespace brume
