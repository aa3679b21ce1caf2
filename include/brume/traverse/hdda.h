// Hierarchical DDA over brume's linear VDB tree.
//
// The ray is in cell space (see volume/tree.h) with parameter t in world units. The walk goes root entries ->
// upper-node slots -> lower-node slots -> leaf cells, stepping by the size of the node the ray is in. Slots
// whose value range is zero are skipped; slots whose range is a single value are handed to the visitor as
// one constant segment; the rest are descended. Tiles whose halo is not constant are descended virtually.
//
// Exactness: every boundary t is computed from the plane it crosses, (plane - o) / d, never accumulated, and
// nothing is nudged. Zero direction components (+0 or -0) never step. Boundaries are half-open [lo, hi), so
// a ray lying exactly on a face belongs to one side only. Each level's DDA is bounded by the slot count, so
// no input, NaN included, can make it loop forever.
//
// Visitor:
//   bool constant(double t0, double t1, float density);                  // density constant on [t0, t1]
//   bool cell(double t0, double t1, const Coord& ijk, const float* c);   // one dual cell (trilinear)
// where c holds the 8 corner values (index dx*4 + dy*2 + dz). With the nearest filter every voxel cell is a
// constant segment. Returning false stops the walk (the ray is opaque).
#pragma once
#include "brume/volume/tree.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

namespace brume {

struct CellRay {
    glm::dvec3 o, d;  // cell-space origin and direction (t is world distance, so d is not unit length)
};

// What the walk itself counts; the integrators' counters (render/integrator.h) extend it.
struct TraversalCounters {
    uint64_t nodes = 0;  // nodes and tiles entered
    uint64_t cells = 0;  // segments handed to the visitor
};

// Clips [ta, tb] to the half-open box [lo, hi) along each axis. Returns false when nothing is left.
inline bool clipToBox(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi, double& ta, double& tb)
{
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (!(o[a] >= lo[a] && o[a] < hi[a])) return false;
            continue;
        }
        double t0 = (lo[a] - o[a]) / d[a];
        double t1 = (hi[a] - o[a]) / d[a];
        if (t0 > t1) std::swap(t0, t1);
        ta = std::max(ta, t0);
        tb = std::min(tb, t1);
    }
    return ta < tb;
}
inline bool clipToBox(const CellRay& r, const glm::dvec3& lo, const glm::dvec3& hi, double& ta, double& tb)
{
    return clipToBox(r.o, r.d, lo, hi, ta, tb);
}

// A uniform DDA over an n^3 grid of cubes of side `size` starting at `origin`, over [ta, tb] where the ray is
// known to be inside the grid's box. Calls f(int idx[3], t0, t1) for each cube crossed with t1 > t0.
template <class F>
inline bool ddaGrid(const CellRay& r, const glm::dvec3& origin, double size, int n, double ta, double tb, F&& f)
{
    int idx[3], step[3];
    double tNext[3];
    for (int a = 0; a < 3; ++a) {
        double rel = (r.o[a] + ta * r.d[a] - origin[a]) / size;
        double i = r.d[a] < 0.0 ? std::ceil(rel) - 1.0 : std::floor(rel);
        if (!(i >= 0.0)) i = 0.0;  // also catches NaN
        if (i > double(n - 1)) i = double(n - 1);
        idx[a] = int(i);
        if (r.d[a] > 0.0) {
            step[a] = 1;
            tNext[a] = (origin[a] + double(idx[a] + 1) * size - r.o[a]) / r.d[a];
        } else if (r.d[a] < 0.0) {
            step[a] = -1;
            tNext[a] = (origin[a] + double(idx[a]) * size - r.o[a]) / r.d[a];
        } else {
            step[a] = 0;
            tNext[a] = std::numeric_limits<double>::infinity();
        }
    }
    double t = ta;
    for (int guard = 0; guard < 3 * n + 3; ++guard) {
        int a = tNext[0] <= tNext[1] ? (tNext[0] <= tNext[2] ? 0 : 2) : (tNext[1] <= tNext[2] ? 1 : 2);
        double t1 = std::min(tNext[a], tb);
        if (t1 > t) {
            if (!f(idx, t, t1)) return false;
            t = t1;
        }
        if (!(tNext[a] < tb)) return true;
        idx[a] += step[a];
        if (idx[a] < 0 || idx[a] >= n) return true;
        tNext[a] = (origin[a] + double(idx[a] + (step[a] > 0 ? 1 : 0)) * size - r.o[a]) / r.d[a];
    }
    return true;
}

// With Coarse = true the walk stops at leaf-sized slots and hands each to the visitor whole with its range's
// maximum, a majorant for delta and ratio tracking:
//   bool majorant(double t0, double t1, float maxDensity);
// (constant regions still come as constant()).
// A visitor may also have `bool skip(const Range& range)`: slots whose value range it says cannot matter
// (a maximum intensity projection's, below the maximum found so far) are passed over whole.
// A visitor may have `bool leafSlot(double t0, double t1, const LeafNode& leaf)`: a leaf's crossing is then
// handed to it whole instead of cell by cell (a march that samples the leaf's values directly: its
// samples need no cell walk; the dual cells of a leaf's slot read only its 9^3 values).
template <class V, class = void>
struct HasLeafSlot : std::false_type {};
template <class V>
struct HasLeafSlot<V, std::void_t<decltype(std::declval<V&>().leafSlot(0.0, 0.0, std::declval<const LeafNode&>()))>>
    : std::true_type {};

template <class V, class = void>
struct HasSkip : std::false_type {};
template <class V>
struct HasSkip<V, std::void_t<decltype(std::declval<V&>().skip(std::declval<const Range&>()))>> : std::true_type {};

template <class Visitor, bool Coarse = false>
class TreeWalker {
public:
    // `trilinear` picks dual cells and halo ranges; otherwise voxel cells and plain ranges.
    TreeWalker(const DensityTree& tree, bool trilinear, Visitor& vis, TraversalCounters& counters)
        : mTree(tree), mTrilinear(trilinear), mVis(vis), mCount(counters)
    {
    }

    // Walks [tmin, tmax] (tmax may be infinite). Returns false when the visitor stopped the walk.
    bool walk(const CellRay& r, double tmin, double tmax)
    {
        struct Hit { double ta, tb; uint32_t entry; };
        constexpr int kMaxSmall = 32;
        Hit small[kMaxSmall];
        std::vector<Hit> big;
        int count = 0;
        const auto& root = mTree.root;
        for (uint32_t i = 0; i < root.size(); ++i) {
            const Range& range = mTrilinear ? root[i].halo : root[i].plain;
            if (range.hi <= 0.f) continue;
            glm::dvec3 lo(root[i].origin.x, root[i].origin.y, root[i].origin.z);
            double ta = tmin, tb = tmax;
            if (!clipToBox(r, lo, lo + 4096.0, ta, tb)) continue;
            Hit h{ta, tb, i};
            if (count < kMaxSmall) small[count] = h;
            else {
                if (big.empty()) big.assign(small, small + kMaxSmall);
                big.push_back(h);
            }
            ++count;
        }
        Hit* hits = count <= kMaxSmall ? small : big.data();
        // Root entries do not overlap, so entry order along the ray is the order of their entry t.
        std::sort(hits, hits + count, [](const Hit& a, const Hit& b) { return a.ta < b.ta; });
        for (int k = 0; k < count; ++k) {
            const RootEntry& e = root[hits[k].entry];
            if (!slot(r, 3, e.child, e.tile, mTrilinear ? e.halo : e.plain, e.origin, hits[k].ta, hits[k].tb))
                return false;
        }
        return true;
    }

private:
    // One slot at `level` (3: upper-sized, 2: lower-sized, 1: leaf-sized) over [t0, t1].
    bool slot(const CellRay& r, int level, uint32_t child, float tile, const Range& range, const Coord& origin,
              double t0, double t1)
    {
        if (range.hi <= 0.f) return true;
        if constexpr (HasSkip<Visitor>::value)
            if (mVis.skip(range)) return true;
        if (range.isConstant()) {
            ++mCount.cells;
            return mVis.constant(t0, t1, range.lo);
        }
        if constexpr (Coarse) {
            if (level == 1) {
                ++mCount.cells;
                return mVis.majorant(t0, t1, range.hi);
            }
        }
        ++mCount.nodes;
        if (child == kNoChild) return virtualTile(r, level, origin, tile, range, t0, t1);
        if (level == 3) return internal(r, mTree.uppers[child], 7, 2, t0, t1);
        if (level == 2) return internal(r, mTree.lowers[child], 3, 1, t0, t1);
        if constexpr (HasLeafSlot<Visitor>::value) {
            ++mCount.cells;
            return mVis.leafSlot(t0, t1, mTree.leaves[child]);
        }
        return leaf(r, mTree.leaves[child], t0, t1);
    }

    template <int Log2>
    bool internal(const CellRay& r, const InternalNode<Log2>& node, int childLog2Span, int childLevel, double ta,
                  double tb)
    {
        const int h = mTrilinear ? 1 : 0;
        glm::dvec3 lo(node.contentLo[h].x, node.contentLo[h].y, node.contentLo[h].z);
        glm::dvec3 hi(node.contentHi[h].x, node.contentHi[h].y, node.contentHi[h].z);
        if (!clipToBox(r, lo, hi, ta, tb)) return true;
        glm::dvec3 o(node.origin.x, node.origin.y, node.origin.z);
        const int span = 1 << childLog2Span;
        return ddaGrid(r, o, double(span), 1 << Log2, ta, tb, [&](const int* i, double t0, double t1) {
            int s = InternalNode<Log2>::slot(i[0], i[1], i[2]);
            Coord so{node.origin.x + i[0] * span, node.origin.y + i[1] * span, node.origin.z + i[2] * span};
            return slot(r, childLevel, node.child[size_t(s)], node.tile[size_t(s)],
                        mTrilinear ? node.halo[size_t(s)] : node.plain[size_t(s)], so, t0, t1);
        });
    }

    bool leaf(const CellRay& r, const LeafNode& leaf, double ta, double tb)
    {
        glm::dvec3 o(leaf.origin.x, leaf.origin.y, leaf.origin.z);
        return ddaGrid(r, o, 1.0, 8, ta, tb, [&](const int* i, double t0, double t1) {
            Coord ijk{leaf.origin.x + i[0], leaf.origin.y + i[1], leaf.origin.z + i[2]};
            if (!mTrilinear) {
                float v = leaf.at(i[0], i[1], i[2]);  // a voxel cell is constant
                if (v <= 0.f) return true;
                ++mCount.cells;
                return mVis.constant(t0, t1, v);
            }
            float c[8];
            for (int k = 0; k < 8; ++k) c[k] = leaf.at(i[0] + (k >> 2), i[1] + ((k >> 1) & 1), i[2] + (k & 1));
            return corners(t0, t1, ijk, c);
        });
    }

    bool corners(double t0, double t1, const Coord& ijk, const float* c)
    {
        float lo = c[0], hi = c[0];
        for (int k = 1; k < 8; ++k) {
            lo = std::min(lo, c[k]);
            hi = std::max(hi, c[k]);
        }
        if (hi <= 0.f) return true;
        ++mCount.cells;
        if (lo == hi) return mVis.constant(t0, t1, lo);
        return mVis.cell(t0, t1, ijk, c);
    }

    // A tile whose halo range is not constant (trilinear only): its interior is the tile value; the slots on
    // its +x, +y, +z faces reach into the neighbours and are descended down to cells.
    bool virtualTile(const CellRay& r, int level, const Coord& origin, float value, const Range& range, double ta,
                     double tb)
    {
        const int subLog2 = kLog2Span[level - 1];
        const int sub = 1 << subLog2;
        const int n = 1 << (kLog2Span[level] - subLog2);
        glm::dvec3 o(origin.x, origin.y, origin.z);
        TileNeighbourhood neighbourhood;
        if (level == 1) neighbourhood = gatherNeighbourhood(origin, value);
        return ddaGrid(r, o, double(sub), n, ta, tb, [&](const int* i, double t0, double t1) {
            bool boundary = i[0] == n - 1 || i[1] == n - 1 || i[2] == n - 1;
            Coord so{origin.x + i[0] * sub, origin.y + i[1] * sub, origin.z + i[2] * sub};
            if (!boundary) {
                if (value <= 0.f) return true;
                ++mCount.cells;
                return mVis.constant(t0, t1, value);
            }
            if (level - 1 > 0) {
                // The sub-slot's own halo: the tile value and whichever +side neighbours lie outside the tile.
                Range h{value, value};
                for (int d = 1; d < 8; ++d) {
                    int dx = (d >> 2) & 1, dy = (d >> 1) & 1, dz = d & 1;
                    if ((!dx || i[0] < n - 1) && (!dy || i[1] < n - 1) && (!dz || i[2] < n - 1)) continue;
                    h.extend(mTree.lowFaceRange(level - 1, {so.x + dx * sub, so.y + dy * sub, so.z + dz * sub}, d));
                }
                if (h.hi <= 0.f) return true;
                if (h.isConstant()) {
                    ++mCount.cells;
                    return mVis.constant(t0, t1, h.lo);
                }
                if constexpr (Coarse) {
                    if (level - 1 == 1) {
                        ++mCount.cells;
                        return mVis.majorant(t0, t1, h.hi);
                    }
                }
                return virtualTile(r, level - 1, so, value, h, t0, t1);
            }
            float c[8];
            for (int k = 0; k < 8; ++k) c[k] = neighbourhood.at(i[0] + (k >> 2), i[1] + ((k >> 1) & 1), i[2] + (k & 1));
            return corners(t0, t1, so, c);
        });
    }

    // The values a leaf-sized tile's dual cells read: the tile value inside, and the first layer of its seven
    // +side neighbours, each either a leaf or a constant. Gathered once per tile crossing.
    struct TileNeighbourhood {
        float value = 0.f;
        const LeafNode* leaf[8] = {};
        float constant[8] = {};
        float at(int x, int y, int z) const
        {
            int d = (x == 8 ? 4 : 0) | (y == 8 ? 2 : 0) | (z == 8 ? 1 : 0);
            if (d == 0) return value;
            if (!leaf[d]) return constant[d];
            return leaf[d]->at(x & 7, y & 7, z & 7);
        }
    };

    TileNeighbourhood gatherNeighbourhood(const Coord& origin, float value) const
    {
        TileNeighbourhood n;
        n.value = value;
        for (int d = 1; d < 8; ++d) {
            Coord c{origin.x + ((d >> 2) & 1) * 8, origin.y + ((d >> 1) & 1) * 8, origin.z + (d & 1) * 8};
            n.leaf[d] = mTree.leafAt(c);
            if (!n.leaf[d]) n.constant[d] = mTree.valueAt(c);
        }
        return n;
    }

    const DensityTree& mTree;
    bool mTrilinear;
    Visitor& mVis;
    TraversalCounters& mCount;
};

} // namespace brume
