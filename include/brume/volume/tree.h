// A read-only copy of a float VDB tree (root -> 32^3 upper -> 16^3 lower -> 8^3 leaves) in one flat buffer
// (flat_layout.h), built once at load. It holds what the traversal needs and OpenVDB does not: per-slot
// value ranges with and without the trilinear filter's halo, and leaves carrying a one-voxel apron so that
// dual-cell corners need no lookup.
//
// Cell space: the traversal works on unit cells [i, i+1). With the nearest filter cell i is voxel i (index
// space shifted by +0.5); with the trilinear filter cell i is the dual cell whose corners are voxels i..i+1
// (no shift). In both, a node with origin o covers cells [o, o + span).
#pragma once
#include "brume/core/types.h"
#include "brume/volume/flat_layout.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace brume {

constexpr uint32_t kNoChild = BRUME_NO_CHILD;
// log2 of the span in cells of a slot at each level: 0 voxel, 1 leaf, 2 lower node, 3 upper node.
constexpr int kLog2Span[4] = {0, 3, 7, 12};

// The layout's structs with C++ helpers (no members added: a buffer's bytes are read as these).
struct LeafNode : FlatLeaf {
    static constexpr int index(int x, int y, int z) { return (x * 9 + y) * 9 + z; }
    float at(int x, int y, int z) const { return v[index(x, y, z)]; }
};

template <int Log2>
struct InternalNode;
template <int Log2, class Flat>
struct InternalNodeBase : Flat {
    static constexpr int kLog2 = Log2;
    static constexpr int kDim = 1 << Log2;
    static constexpr int kSlots = 1 << (3 * Log2);
    static constexpr int slot(int x, int y, int z) { return (x << (2 * Log2)) | (y << Log2) | z; }
};
template <>
struct InternalNode<4> : InternalNodeBase<4, FlatLower> {};
template <>
struct InternalNode<5> : InternalNodeBase<5, FlatUpper> {};
using LowerNode = InternalNode<4>;  // slots are leaves (8 cells)
using UpperNode = InternalNode<5>;  // slots are lower nodes (128 cells)
static_assert(LowerNode::kSlots == BRUME_LOWER_SLOTS && UpperNode::kSlots == BRUME_UPPER_SLOTS, "layout");
static_assert(sizeof(LeafNode) == sizeof(FlatLeaf) && sizeof(LowerNode) == sizeof(FlatLower) &&
                  sizeof(UpperNode) == sizeof(FlatUpper),
              "the helpers add no members");

// A read-only span of one section.
template <class T>
struct Section {
    const T* ptr = nullptr;
    size_t count = 0;
    size_t size() const { return count; }
    bool empty() const { return count == 0; }
    const T& operator[](size_t i) const { return ptr[i]; }
    const T* data() const { return ptr; }
    const T* begin() const { return ptr; }
    const T* end() const { return ptr + count; }
};

// The buffer a tree lives in: heap memory, or a mapping shared with the process that built it.
struct TreeBuffer {
    std::shared_ptr<unsigned char> bytes;  // releases the memory or the mapping
    size_t size = 0;
    // Zeroed heap memory.
    static TreeBuffer onHeap(size_t size);
};

// The finished, immutable tree: a view of one flat buffer (flat_layout.h), made by TreeBuilder or checked
// from a buffer another process wrote (fromBuffer). Copies share the buffer.
class DensityTree {
public:
    Section<RootEntry> root;
    Section<UpperNode> uppers;
    Section<LowerNode> lowers;
    Section<LeafNode> leaves;
    // Inclusive index bounds of the voxels with value > 0 (valid when hasDensity()).
    Coord densityMin, densityMax;

    DensityTree();  // empty: no density anywhere
    // Checks the header, the section bounds and every child index; throws IoError naming `what`.
    static DensityTree fromBuffer(TreeBuffer buffer, const std::string& what);
    const TreeBuffer& buffer() const { return mBuffer; }

    // Value of voxel ijk (0 outside every node).
    float valueAt(const Coord& ijk) const;
    // The leaf holding voxel ijk, or nullptr where ijk lies in a tile or outside the tree.
    const LeafNode* leafAt(const Coord& ijk) const;
    // Index of the root entry holding ijk, or -1.
    int rootIndex(const Coord& ijk) const;

    Range valueRange() const;    // over every stored value
    bool hasDensity() const;     // any value > 0
    double meanDensity() const;  // over the voxels with a value > 0 (tiles count all their voxels)
    size_t memoryBytes() const { return mBuffer.size; }

    // Plain range of the slot at `level` (1 leaf-sized, 2 lower-sized, 3 upper-sized) holding ijk, or the
    // value of the tile that covers it, or 0 outside the tree.
    Range plainRange(int level, const Coord& ijk) const { return plainAt(level, ijk); }
    // Like plainRange, but only over the slot's first layer of children (or voxels, for leaf-sized slots)
    // on its low side along each axis in `axes` (4: x, 2: y, 1: z): what a -side neighbour's halo reads.
    Range lowFaceRange(int level, const Coord& ijk, int axes) const;

private:
    friend class TreeBuilder;
    void attach(TreeBuffer buffer);  // sets the sections from the header and indexes the root
    Range plainAt(int level, const Coord& ijk) const;
    TreeBuffer mBuffer;
    std::unordered_map<uint64_t, uint32_t> mRootIndex;  // used when there are many root entries
    std::vector<Coord> mRootOrigins;                     // scanned when there are few
};

// Builds a tree in one buffer: give the root entries with density (child indices numbering the uppers in
// order) and the node counts, fill the nodes' values, tiles and child indices, then finish(), which adds
// the empty root entries the trilinear filter needs, fills the leaves' aprons and computes every range,
// content box and the density bounds. `allocate` returns the zeroed buffer (default: the heap).
class TreeBuilder {
public:
    using Allocate = std::function<TreeBuffer(size_t bytes)>;
    TreeBuilder(const std::vector<RootEntry>& roots, size_t uppers, size_t lowers, size_t leaves,
                const Allocate& allocate = TreeBuffer::onHeap);
    UpperNode& upper(size_t i) { return mUppers[i]; }
    LowerNode& lower(size_t i) { return mLowers[i]; }
    LeafNode& leaf(size_t i) { return mLeaves[i]; }
    DensityTree finish();

private:
    DensityTree mTree;
    RootEntry* mRoots = nullptr;
    UpperNode* mUppers = nullptr;
    LowerNode* mLowers = nullptr;
    LeafNode* mLeaves = nullptr;
};

// The same tree with every stored value v (voxels and tiles) replaced by f(v), its aprons, ranges and
// bounds recomputed. f(0) must be 0: empty space stays empty.
DensityTree mapValues(const DensityTree& tree, const std::function<float(float)>& f);

// Index of the slot holding ijk inside an internal node (ijk inside the node).
template <int Log2, int ChildLog2Span>
inline int slotOf(const Coord& ijk)
{
    constexpr int mask = (1 << Log2) - 1;
    return InternalNode<Log2>::slot((ijk.x >> ChildLog2Span) & mask, (ijk.y >> ChildLog2Span) & mask,
                                    (ijk.z >> ChildLog2Span) & mask);
}

} // namespace brume
