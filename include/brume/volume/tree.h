// A read-only linear copy of a float VDB tree (root -> 32^3 upper -> 16^3 lower -> 8^3 leaves), built once at
// load. It holds what the traversal needs and OpenVDB does not: per-slot value ranges with and without the
// trilinear filter's halo, and leaves carrying a one-voxel apron so that dual-cell corners need no lookup.
//
// Cell space: the traversal works on unit cells [i, i+1). With the nearest filter cell i is voxel i (index
// space shifted by +0.5); with the trilinear filter cell i is the dual cell whose corners are voxels i..i+1
// (no shift). In both, a node with origin o covers cells [o, o + span).
#pragma once
#include "brume/core/types.h"

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace brume {

constexpr uint32_t kNoChild = 0xffffffffu;
// log2 of the span in cells of a slot at each level: 0 voxel, 1 leaf, 2 lower node, 3 upper node.
constexpr int kLog2Span[4] = {0, 3, 7, 12};

struct LeafNode {
    Coord origin;
    // 9^3 values: the leaf's 8^3 voxels and the first voxel layer of its +x, +y, +z neighbours.
    float v[729];
    static constexpr int index(int x, int y, int z) { return (x * 9 + y) * 9 + z; }
    float at(int x, int y, int z) const { return v[index(x, y, z)]; }
};

template <int Log2>
struct InternalNode {
    static constexpr int kLog2 = Log2;
    static constexpr int kDim = 1 << Log2;
    static constexpr int kSlots = 1 << (3 * Log2);
    static constexpr int slot(int x, int y, int z) { return (x << (2 * Log2)) | (y << Log2) | z; }
    Coord origin;
    std::vector<uint32_t> child;  // index of the child node, or kNoChild where the slot is a tile
    std::vector<float> tile;      // the tile value where there is no child
    std::vector<Range> plain;     // range of the values inside the slot
    std::vector<Range> halo;      // range including the +1 voxel halo the trilinear filter reads
    // Cell-space box [lo, hi) around the slots with density, without (0) and with (1) the halo, so that a
    // ray crossing the node's empty part never steps through it.
    Coord contentLo[2], contentHi[2];
    explicit InternalNode(Coord o = {})
        : origin(o), child(kSlots, kNoChild), tile(kSlots, 0.f), plain(kSlots), halo(kSlots)
    {
    }
};
using LowerNode = InternalNode<4>;  // slots are leaves (8 cells)
using UpperNode = InternalNode<5>;  // slots are lower nodes (128 cells)

struct RootEntry {
    Coord origin;  // multiple of 4096
    uint32_t child = kNoChild;
    float tile = 0.f;
    Range plain, halo;
};

class DensityTree {
public:
    std::vector<RootEntry> root;
    std::vector<UpperNode> uppers;
    std::vector<LowerNode> lowers;
    std::vector<LeafNode> leaves;

    // Must be called once after the values are filled in: indexes the root, fills leaf aprons and computes
    // every slot's plain and halo ranges bottom up.
    void finalize();

    // Value of voxel ijk (0 outside every node).
    float valueAt(const Coord& ijk) const;
    // The leaf holding voxel ijk, or nullptr where ijk lies in a tile or outside the tree.
    const LeafNode* leafAt(const Coord& ijk) const;
    // Index of the root entry holding ijk, or -1.
    int rootIndex(const Coord& ijk) const;

    Range valueRange() const;            // over every stored value
    bool hasDensity() const;             // any value > 0
    double meanDensity() const;          // over the voxels with a value > 0 (tiles count all their voxels)
    // Inclusive index bounds of the voxels with value > 0 (valid when hasDensity()).
    Coord densityMin, densityMax;
    size_t memoryBytes() const;

    // Plain range of the slot at `level` (1 leaf-sized, 2 lower-sized, 3 upper-sized) holding ijk, or the
    // value of the tile that covers it, or 0 outside the tree.
    Range plainRange(int level, const Coord& ijk) const { return plainAt(level, ijk); }
    // Like plainRange, but only over the slot's first layer of children (or voxels, for leaf-sized slots)
    // on its low side along each axis in `axes` (4: x, 2: y, 1: z): what a -side neighbour's halo reads.
    Range lowFaceRange(int level, const Coord& ijk, int axes) const;

private:
    Range plainAt(int level, const Coord& ijk) const;
    std::unordered_map<uint64_t, uint32_t> mRootIndex;  // used when there are many root entries
    std::vector<Coord> mRootOrigins;                     // scanned when there are few
};

// Index of the slot holding ijk inside an internal node (ijk inside the node).
template <int Log2, int ChildLog2Span>
inline int slotOf(const Coord& ijk)
{
    constexpr int mask = (1 << Log2) - 1;
    return InternalNode<Log2>::slot((ijk.x >> ChildLog2Span) & mask, (ijk.y >> ChildLog2Span) & mask,
                                    (ijk.z >> ChildLog2Span) & mask);
}

} // namespace brume
