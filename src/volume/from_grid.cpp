#include "from_grid.h"
#include "brume/core/error.h"

#include <openvdb/tools/LevelSetUtil.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <malloc.h>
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

// The first pass counts the nodes and numbers them in one order (the builder allocates the flat buffer
// once, at its final size); the second fills them, each lower node and its leaves in parallel.
DensityTree copyTree(FloatTree& src, SanitizeReport& rep, const TreeBuilder::Allocate& allocate)
{
    const Root& root = src.root();
    std::vector<RootEntry> entries;
    struct LowerJob {
        const Lower* node;
        size_t upper, slot, index, firstLeaf;
    };
    std::vector<const Upper*> uppers;
    std::vector<LowerJob> lowers;
    size_t nLeaves = 0;
    for (auto it = root.cbeginChildAll(); it; ++it) {
        float v = 0.f;
        const Upper* upper = it.probeChild(v);
        RootEntry e{};
        e.origin = toCoord(it.getCoord());
        e.child = kNoChild;
        if (!upper) {
            e.tile = sanitize(v, rep);
            if (e.tile != 0.f) entries.push_back(e);
            continue;
        }
        e.child = uint32_t(uppers.size());
        entries.push_back(e);
        for (auto jt = upper->cbeginChildOn(); jt; ++jt) {
            lowers.push_back({&*jt, uppers.size(), jt.pos(), lowers.size(), nLeaves});
            nLeaves += jt->getChildMask().countOn();
        }
        uppers.push_back(upper);
    }
    TreeBuilder builder(entries, uppers.size(), lowers.size(), nLeaves, allocate);
    for (size_t u = 0; u < uppers.size(); ++u) {
        UpperNode& up = builder.upper(u);
        up.origin = toCoord(uppers[u]->origin());
        for (auto jt = uppers[u]->cbeginChildAll(); jt; ++jt) {
            float w = 0.f;
            if (!jt.probeChild(w)) up.tile[jt.pos()] = sanitize(w, rep);
        }
    }
    for (const LowerJob& j : lowers) builder.upper(j.upper).child[j.slot] = uint32_t(j.index);
    std::mutex merge;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, lowers.size()), [&](const tbb::blocked_range<size_t>& range) {
        SanitizeReport local;
        for (size_t i = range.begin(); i != range.end(); ++i) {
            const LowerJob& j = lowers[i];
            LowerNode& lo = builder.lower(j.index);
            lo.origin = toCoord(j.node->origin());
            size_t next = j.firstLeaf;
            for (auto kt = j.node->cbeginChildAll(); kt; ++kt) {
                float x = 0.f;
                const Leaf* leaf = kt.probeChild(x);
                const size_t m = kt.pos();
                if (!leaf) { lo.tile[m] = sanitize(x, local); continue; }
                lo.child[m] = uint32_t(next);
                LeafNode& out = builder.leaf(next++);
                out.origin = toCoord(leaf->origin());
                const float* v = leaf->buffer().data();  // x-major: (x << 6) | (y << 3) | z
                for (int a = 0; a < 8; ++a)
                    for (int b = 0; b < 8; ++b)
                        for (int c = 0; c < 8; ++c) out.v[LeafNode::index(a, b, c)] = sanitize(v[(a << 6) | (b << 3) | c], local);
                // The grid is spent: its values are released as they are copied, so that the grid and the
                // flat tree are not both held whole (the topology stays for the walk over it).
                openvdb::tree::LeafBuffer<float, 3> none(openvdb::PartialCreate(), 0.f);
                const_cast<Leaf*>(leaf)->buffer().swap(none);
            }
            // The counting pass and this one must agree, or leaves would land in another node's place.
            BRUME_CHECK_EQ(next - j.firstLeaf, size_t(j.node->getChildMask().countOn()));
            // Give the released values back to the system now and then: glibc keeps freed small blocks.
            if ((i & 255) == 255) malloc_trim(0);
        }
        std::lock_guard<std::mutex> lock(merge);
        rep.nan += local.nan;
        rep.infinite += local.infinite;
        rep.negative += local.negative;
    });
    return builder.finish();
}

} // namespace

Volume volumeFromGrid(openvdb::FloatGrid& grid, const std::string& file, bool keepNegative, const TreeBuilder::Allocate& allocate)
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
        const float bg = grid.background();
        if (!(bg > 0.f) || !std::isfinite(bg))
            throw IoError(file + ": grid '" + vol.gridName + "' is a level set whose background " + std::to_string(bg) +
                          " is not a positive half-width");
        for (auto it = grid.beginValueAll(); it; ++it) it.setValue(bg - *it);
        grid.tree().root().setBackground(0.f, /*updateChildNodes=*/true);
        vol.levelSetZero = bg;
    }
    // A signed scalar field (a CT in Hounsfield units) whose background is its lowest value: that value is
    // its empty space (air, -1024), as brume convert writes dense scans. Read as values it is stored less
    // that value (Volume::valueOffset), so the tree's empty space is 0 and every difference is kept; read as
    // a density, values below 0 are 0 (counted) and so is the outside.
    const float bg = grid.background();
    if (bg < 0.f && std::isfinite(bg) && grid.getGridClass() != openvdb::GRID_LEVEL_SET) {
        if (keepNegative) {
            for (auto it = grid.beginValueAll(); it; ++it) it.setValue(*it - bg);  // below bg: negative, sanitized
            vol.valueOffset = bg;
            vol.notes.push_back("note: " + file + ": grid '" + vol.gridName + "': values below 0, its empty value " +
                                std::to_string(bg) + " outside the data (its background): stored less that value; transfer "
                                "functions, isovalues and slices read the true values");
            grid.tree().root().setBackground(0.f, /*updateChildNodes=*/false);
        } else {
            grid.tree().root().setBackground(0.f, /*updateChildNodes=*/true);  // the outside: empty, as a density
        }
    }
    // Outside its tree a grid holds its background everywhere, out to infinity. brume's medium is empty
    // there; a grid whose background is above 0 would need a medium filling all space, so it is refused
    // rather than rendered as if its outside were empty.
    if (grid.background() != 0.f)
        throw IoError(file + ": grid '" + vol.gridName + "' has background " + std::to_string(grid.background()) +
                      ", which would fill all space outside its tree; brume renders grids whose outside is empty (if " +
                      "the background means empty, make it 0: brume convert IN OUT.vdb --set-background 0)");
    vol.tree = copyTree(grid.tree(), vol.sanitized, allocate);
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
