#include <cstddef>
#include "brume/volume/tree.h"

#include <tbb/parallel_for.h>

#include "brume/core/error.h"

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <iterator>
#include <new>

namespace brume {

// The words the GPU raycaster reads the layout by (flat_layout.h's accessors) are the structs' own fields.
static_assert(offsetof(FlatHeader, rootCount) == 4 * BRUME_HEADER_ROOT_COUNT && offsetof(FlatHeader, rootOffset) == 4 * BRUME_HEADER_ROOT_OFFSET &&
                  offsetof(FlatHeader, upperOffset) == 4 * BRUME_HEADER_UPPER_OFFSET &&
                  offsetof(FlatHeader, lowerOffset) == 4 * BRUME_HEADER_LOWER_OFFSET &&
                  offsetof(FlatHeader, hasDensity) == 4 * BRUME_HEADER_HAS_DENSITY && sectionWord(1) * 4 == BRUME_SECTION_BYTES,
              "header words");
static_assert(sizeof(RootEntry) == 4 * rootEntryWord(0, 1) && offsetof(RootEntry, origin) == 4 * rootOriginWord(0) &&
                  offsetof(RootEntry, child) == 4 * rootChildWord(0) && offsetof(RootEntry, tile) == 4 * rootTileWord(0) &&
                  offsetof(RootEntry, plain) == 4 * rootRangeWord(0, false) && offsetof(RootEntry, halo) == 4 * rootRangeWord(0, true),
              "root entry words");
template <typename Node, uint S>
constexpr bool nodeWordsAreTheFields()
{
    return sizeof(Node) == 4 * nodeWord(0, S, 1) && offsetof(Node, contentLo[0]) == 4 * nodeContentWord(0, false, false) &&
           offsetof(Node, contentLo[1]) == 4 * nodeContentWord(0, false, true) &&
           offsetof(Node, contentHi[0]) == 4 * nodeContentWord(0, true, false) &&
           offsetof(Node, contentHi[1]) == 4 * nodeContentWord(0, true, true) && offsetof(Node, child[0]) == 4 * nodeChildWord(0, S, 0) &&
           offsetof(Node, child[7]) == 4 * nodeChildWord(0, S, 7) && offsetof(Node, tile[0]) == 4 * nodeTileWord(0, S, 0) &&
           offsetof(Node, tile[7]) == 4 * nodeTileWord(0, S, 7) && offsetof(Node, plain[0]) == 4 * nodeRangeWord(0, S, 0, false) &&
           offsetof(Node, plain[7]) == 4 * nodeRangeWord(0, S, 7, false) && offsetof(Node, halo[0]) == 4 * nodeRangeWord(0, S, 0, true) &&
           offsetof(Node, halo[7]) == 4 * nodeRangeWord(0, S, 7, true);
}
static_assert(nodeWordsAreTheFields<FlatUpper, BRUME_UPPER_SLOTS>(), "upper node words");
static_assert(nodeWordsAreTheFields<FlatLower, BRUME_LOWER_SLOTS>(), "lower node words");

namespace {

uint64_t rootKey(const Coord& ijk)
{
    // Arithmetic shift keeps negative coordinates ordered; 21 bits per axis cover the int32 range / 4096.
    auto part = [](int32_t v) { return uint64_t(uint32_t((v >> 12) + (1 << 20)) & 0x1fffffu); };
    return (part(ijk.x) << 42) | (part(ijk.y) << 21) | part(ijk.z);
}

template <int Log2>
Coord slotOrigin(const InternalNode<Log2>& node, int n, int childLog2Span)
{
    int x = n >> (2 * Log2), y = (n >> Log2) & ((1 << Log2) - 1), z = n & ((1 << Log2) - 1);
    return {node.origin.x + (x << childLog2Span), node.origin.y + (y << childLog2Span),
            node.origin.z + (z << childLog2Span)};
}

template <size_t N>
Range unionOf(const Range (&ranges)[N])
{
    Range r = Range::empty();
    for (const Range& s : ranges) r.extend(s);
    return r;
}

size_t units(size_t bytes) { return (bytes + BRUME_SECTION_BYTES - 1) / BRUME_SECTION_BYTES; }

// Extends r by what the trilinear filter reads from the seven slots on the +x, +y, +z sides of the slot at
// `origin`: faceAt(neighbour, d) returns the neighbour's range on its face(s) towards the slot.
template <class FaceAt>
void extendByPlusNeighbours(Range& r, const Coord& origin, int span, FaceAt&& faceAt)
{
    for (int d = 1; d < 8; ++d) {
        Coord n{origin.x + ((d >> 2) & 1) * span, origin.y + ((d >> 1) & 1) * span, origin.z + (d & 1) * span};
        r.extend(faceAt(n, d));
    }
}

} // namespace

int DensityTree::rootIndex(const Coord& ijk) const
{
    if (mRootOrigins.size() <= 64) {
        Coord o{ijk.x & ~4095, ijk.y & ~4095, ijk.z & ~4095};
        for (size_t i = 0; i < mRootOrigins.size(); ++i)
            if (mRootOrigins[i] == o) return int(i);
        return -1;
    }
    auto it = mRootIndex.find(rootKey(ijk));
    return it == mRootIndex.end() ? -1 : int(it->second);
}

float DensityTree::valueAt(const Coord& ijk) const
{
    int r = rootIndex(ijk);
    if (r < 0) return 0.f;
    const RootEntry& e = root[size_t(r)];
    if (e.child == kNoChild) return e.tile;
    const UpperNode& up = uppers[e.child];
    int s2 = slotOf<5, 7>(ijk);
    if (up.child[size_t(s2)] == kNoChild) return up.tile[size_t(s2)];
    const LowerNode& lo = lowers[up.child[size_t(s2)]];
    int s1 = slotOf<4, 3>(ijk);
    if (lo.child[size_t(s1)] == kNoChild) return lo.tile[size_t(s1)];
    const LeafNode& leaf = leaves[lo.child[size_t(s1)]];
    return leaf.at(ijk.x & 7, ijk.y & 7, ijk.z & 7);
}

const LeafNode* DensityTree::leafAt(const Coord& ijk) const
{
    int r = rootIndex(ijk);
    if (r < 0) return nullptr;
    const RootEntry& e = root[size_t(r)];
    if (e.child == kNoChild) return nullptr;
    const UpperNode& up = uppers[e.child];
    uint32_t c2 = up.child[size_t(slotOf<5, 7>(ijk))];
    if (c2 == kNoChild) return nullptr;
    uint32_t c1 = lowers[c2].child[size_t(slotOf<4, 3>(ijk))];
    return c1 == kNoChild ? nullptr : &leaves[c1];
}

Range DensityTree::plainAt(int level, const Coord& ijk) const
{
    int r = rootIndex(ijk);
    if (r < 0) return {0.f, 0.f};
    const RootEntry& e = root[size_t(r)];
    if (level == 3) return e.plain;
    if (e.child == kNoChild) return {e.tile, e.tile};
    const UpperNode& up = uppers[e.child];
    int s2 = slotOf<5, 7>(ijk);
    if (level == 2) return up.plain[size_t(s2)];
    if (up.child[size_t(s2)] == kNoChild) return {up.tile[size_t(s2)], up.tile[size_t(s2)]};
    return lowers[up.child[size_t(s2)]].plain[size_t(slotOf<4, 3>(ijk))];
}

namespace {
template <int Log2>
Range faceOfNode(const InternalNode<Log2>& node, int axes)
{
    constexpr int n = 1 << Log2;
    Range r = Range::empty();
    for (int x = 0; x < ((axes & 4) ? 1 : n); ++x)
        for (int y = 0; y < ((axes & 2) ? 1 : n); ++y)
            for (int z = 0; z < ((axes & 1) ? 1 : n); ++z) r.extend(node.plain[size_t(InternalNode<Log2>::slot(x, y, z))]);
    return r;
}
} // namespace

Range DensityTree::lowFaceRange(int level, const Coord& ijk, int axes) const
{
    int r = rootIndex(ijk);
    if (r < 0) return {0.f, 0.f};
    const RootEntry& e = root[size_t(r)];
    if (e.child == kNoChild) return {e.tile, e.tile};
    const UpperNode& up = uppers[e.child];
    if (level == 3) return faceOfNode(up, axes);
    int s2 = slotOf<5, 7>(ijk);
    if (up.child[size_t(s2)] == kNoChild) return {up.tile[size_t(s2)], up.tile[size_t(s2)]};
    const LowerNode& lo = lowers[up.child[size_t(s2)]];
    if (level == 2) return faceOfNode(lo, axes);
    int s1 = slotOf<4, 3>(ijk);
    if (lo.child[size_t(s1)] == kNoChild) return {lo.tile[size_t(s1)], lo.tile[size_t(s1)]};
    const LeafNode& leaf = leaves[lo.child[size_t(s1)]];
    Range out = Range::empty();
    for (int x = 0; x < ((axes & 4) ? 1 : 8); ++x)
        for (int y = 0; y < ((axes & 2) ? 1 : 8); ++y)
            for (int z = 0; z < ((axes & 1) ? 1 : 8); ++z) out.extend(leaf.at(x, y, z));
    return out;
}

TreeBuffer TreeBuffer::onHeap(size_t size)
{
    TreeBuffer b;
    // Zeroed, and aligned for every struct of the layout.
    b.bytes = std::shared_ptr<unsigned char>(static_cast<unsigned char*>(std::calloc(std::max<size_t>(size, 1), 1)), std::free);
    if (!b.bytes) throw std::bad_alloc();
    b.size = size;
    return b;
}

DensityTree::DensityTree()
{
    densityMin = densityMax = Coord{0, 0, 0};
}

void DensityTree::attach(TreeBuffer buffer)
{
    mBuffer = std::move(buffer);
    const auto* base = mBuffer.bytes.get();
    const FlatHeader& h = *reinterpret_cast<const FlatHeader*>(base);
    root = {reinterpret_cast<const RootEntry*>(base + size_t(h.rootOffset) * BRUME_SECTION_BYTES), h.rootCount};
    uppers = {reinterpret_cast<const UpperNode*>(base + size_t(h.upperOffset) * BRUME_SECTION_BYTES), h.upperCount};
    lowers = {reinterpret_cast<const LowerNode*>(base + size_t(h.lowerOffset) * BRUME_SECTION_BYTES), h.lowerCount};
    leaves = {reinterpret_cast<const LeafNode*>(base + size_t(h.leafOffset) * BRUME_SECTION_BYTES), h.leafCount};
    densityMin = h.densityMin;
    densityMax = h.densityMax;
    mRootIndex.clear();
    mRootOrigins.clear();
    for (size_t i = 0; i < root.size(); ++i) {
        mRootIndex[rootKey(root[i].origin)] = uint32_t(i);
        mRootOrigins.push_back(root[i].origin);
    }
}

DensityTree DensityTree::fromBuffer(TreeBuffer buffer, const std::string& what)
{
    auto bad = [&](const std::string& why) { return IoError(what + ": the loaded tree is not valid (" + why + ")"); };
    if (!buffer.bytes || buffer.size < sizeof(FlatHeader)) throw bad("too short");
    const FlatHeader& h = *reinterpret_cast<const FlatHeader*>(buffer.bytes.get());
    if (h.magic != BRUME_FLAT_MAGIC || h.version != BRUME_FLAT_VERSION) throw bad("wrong magic or version");
    if (size_t(h.totalUnits) * BRUME_SECTION_BYTES != buffer.size) throw bad("size disagrees with its header");
    auto fits = [&](uint32_t offset, size_t count, size_t each) {
        return offset >= 1 && (size_t(offset) * BRUME_SECTION_BYTES + count * each) <= buffer.size;
    };
    if (!fits(h.rootOffset, h.rootCount, sizeof(RootEntry)) || !fits(h.upperOffset, h.upperCount, sizeof(UpperNode)) ||
        !fits(h.lowerOffset, h.lowerCount, sizeof(LowerNode)) || !fits(h.leafOffset, h.leafCount, sizeof(LeafNode)))
        throw bad("a section runs past the end");
    DensityTree t;
    t.attach(std::move(buffer));
    // Every child index in range, so that no walk can leave the buffer.
    for (const RootEntry& e : t.root)
        if (e.child != kNoChild && e.child >= h.upperCount) throw bad("a root entry's child is out of range");
    for (const UpperNode& n : t.uppers)
        for (uint32_t c : n.child)
            if (c != kNoChild && c >= h.lowerCount) throw bad("an upper node's child is out of range");
    for (const LowerNode& n : t.lowers)
        for (uint32_t c : n.child)
            if (c != kNoChild && c >= h.leafCount) throw bad("a lower node's child is out of range");
    return t;
}

TreeBuilder::TreeBuilder(const std::vector<RootEntry>& filled, size_t nUppers, size_t nLowers, size_t nLeaves,
                         const Allocate& allocate)
{
    // The trilinear filter reads one voxel into the +side neighbour, so the dual cells just below an entry
    // carry density although no node holds them. Empty entries on the -x, -y, -z sides give those cells a
    // home; their halo range makes the walk descend into their boundary only.
    std::vector<RootEntry> roots = filled;
    std::unordered_map<uint64_t, uint32_t> index;
    for (size_t i = 0; i < roots.size(); ++i) index[rootKey(roots[i].origin)] = uint32_t(i);
    for (size_t i = 0; i < filled.size(); ++i) {
        for (int d = 1; d < 8; ++d) {
            Coord o = filled[i].origin;
            Coord n{o.x - ((d >> 2) & 1) * 4096, o.y - ((d >> 1) & 1) * 4096, o.z - (d & 1) * 4096};
            if (index.count(rootKey(n))) continue;
            RootEntry e{};
            e.origin = n;
            e.child = kNoChild;
            index[rootKey(n)] = uint32_t(roots.size());
            roots.push_back(e);
        }
    }
    if (nUppers >= kNoChild || nLowers >= kNoChild || nLeaves >= kNoChild || roots.size() >= kNoChild)
        throw IoError("the grid has more nodes than 32-bit indices address");
    const size_t rootAt = 1, upperAt = rootAt + units(roots.size() * sizeof(RootEntry));
    const size_t lowerAt = upperAt + units(nUppers * sizeof(UpperNode));
    const size_t leafAt = lowerAt + units(nLowers * sizeof(LowerNode));
    const size_t total = leafAt + units(nLeaves * sizeof(LeafNode));
    if (total >= size_t(1) << 32) throw IoError("the grid's tree is larger than 1 TiB");
    TreeBuffer buffer = allocate(total * BRUME_SECTION_BYTES);
    unsigned char* base = buffer.bytes.get();
    FlatHeader& h = *reinterpret_cast<FlatHeader*>(base);
    h.magic = BRUME_FLAT_MAGIC;
    h.version = BRUME_FLAT_VERSION;
    h.rootCount = uint32_t(roots.size());
    h.upperCount = uint32_t(nUppers);
    h.lowerCount = uint32_t(nLowers);
    h.leafCount = uint32_t(nLeaves);
    h.rootOffset = uint32_t(rootAt);
    h.upperOffset = uint32_t(upperAt);
    h.lowerOffset = uint32_t(lowerAt);
    h.leafOffset = uint32_t(leafAt);
    h.totalUnits = uint32_t(total);
    mRoots = reinterpret_cast<RootEntry*>(base + rootAt * BRUME_SECTION_BYTES);
    mUppers = reinterpret_cast<UpperNode*>(base + upperAt * BRUME_SECTION_BYTES);
    mLowers = reinterpret_cast<LowerNode*>(base + lowerAt * BRUME_SECTION_BYTES);
    mLeaves = reinterpret_cast<LeafNode*>(base + leafAt * BRUME_SECTION_BYTES);
    for (size_t i = 0; i < roots.size(); ++i) mRoots[i] = roots[i];
    // Internal nodes start with no children (the buffer is zeroed: tiles 0, origins set by the caller).
    tbb::parallel_for(size_t(0), nUppers, [&](size_t i) { std::fill(std::begin(mUppers[i].child), std::end(mUppers[i].child), kNoChild); });
    tbb::parallel_for(size_t(0), nLowers, [&](size_t i) { std::fill(std::begin(mLowers[i].child), std::end(mLowers[i].child), kNoChild); });
    mTree.attach(buffer);
}

DensityTree TreeBuilder::finish()
{
    const size_t nRoots = mTree.root.size();
    // Aprons: the +1 layer read from the seven +side neighbours (their interior values, already filled):
    // a neighbour leaf's voxels, or the one value of the tile or empty space that covers its place.
    tbb::parallel_for(size_t(0), mTree.leaves.size(), [&](size_t i) {
        LeafNode& leaf = mLeaves[i];
        const LeafNode* next[8] = {};
        float fill[8] = {};
        for (int d = 1; d < 8; ++d) {
            Coord o{leaf.origin.x + ((d >> 2) & 1) * 8, leaf.origin.y + ((d >> 1) & 1) * 8, leaf.origin.z + (d & 1) * 8};
            next[d] = mTree.leafAt(o);
            if (!next[d]) fill[d] = mTree.valueAt(o);
        }
        for (int x = 0; x < 9; ++x)
            for (int y = 0; y < 9; ++y)
                for (int z = 0; z < 9; ++z) {
                    const int d = (x == 8 ? 4 : 0) | (y == 8 ? 2 : 0) | (z == 8 ? 1 : 0);
                    if (d == 0) continue;
                    leaf.v[LeafNode::index(x, y, z)] = next[d] ? next[d]->at(x & 7, y & 7, z & 7) : fill[d];
                }
    });

    // Plain ranges, bottom up.
    tbb::parallel_for(size_t(0), mTree.lowers.size(), [&](size_t i) {
        LowerNode& n = mLowers[i];
        for (int s = 0; s < LowerNode::kSlots; ++s) {
            if (n.child[size_t(s)] == kNoChild) {
                n.plain[size_t(s)] = {n.tile[size_t(s)], n.tile[size_t(s)]};
                continue;
            }
            const LeafNode& leaf = mLeaves[n.child[size_t(s)]];
            Range r = Range::empty();
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y)
                    for (int z = 0; z < 8; ++z) r.extend(leaf.at(x, y, z));
            n.plain[size_t(s)] = r;
        }
    });
    tbb::parallel_for(size_t(0), mTree.uppers.size(), [&](size_t i) {
        UpperNode& n = mUppers[i];
        for (int s = 0; s < UpperNode::kSlots; ++s)
            n.plain[size_t(s)] = n.child[size_t(s)] == kNoChild
                                     ? Range{n.tile[size_t(s)], n.tile[size_t(s)]}
                                     : unionOf(mLowers[n.child[size_t(s)]].plain);
    });
    for (size_t i = 0; i < nRoots; ++i) {
        RootEntry& e = mRoots[i];
        e.plain = e.child == kNoChild ? Range{e.tile, e.tile} : unionOf(mUppers[e.child].plain);
    }

    // Halo ranges, bottom up. Leaves are exact (their apron is the halo); tiles take the ranges of their
    // +side neighbours' facing layer of children, which is conservative (exact for leaf-sized tiles).
    tbb::parallel_for(size_t(0), mTree.lowers.size(), [&](size_t i) {
        LowerNode& n = mLowers[i];
        for (int s = 0; s < LowerNode::kSlots; ++s) {
            Range r = Range::empty();
            if (n.child[size_t(s)] != kNoChild) {
                for (float v : mLeaves[n.child[size_t(s)]].v) r.extend(v);
            } else {
                r.extend(n.tile[size_t(s)]);
                Coord o = slotOrigin(n, s, 3);
                extendByPlusNeighbours(r, o, 8, [&](const Coord& c, int d) { return mTree.lowFaceRange(1, c, d); });
            }
            n.halo[size_t(s)] = r;
        }
    });
    tbb::parallel_for(size_t(0), mTree.uppers.size(), [&](size_t i) {
        UpperNode& n = mUppers[i];
        for (int s = 0; s < UpperNode::kSlots; ++s) {
            Range r = Range::empty();
            if (n.child[size_t(s)] != kNoChild) {
                r = unionOf(mLowers[n.child[size_t(s)]].halo);
            } else {
                r.extend(n.tile[size_t(s)]);
                extendByPlusNeighbours(r, slotOrigin(n, s, 7), 128, [&](const Coord& c, int d) { return mTree.lowFaceRange(2, c, d); });
            }
            n.halo[size_t(s)] = r;
        }
    });
    for (size_t i = 0; i < nRoots; ++i) {
        RootEntry& e = mRoots[i];
        if (e.child != kNoChild) {
            e.halo = unionOf(mUppers[e.child].halo);
        } else {
            e.halo = {e.tile, e.tile};
            extendByPlusNeighbours(e.halo, e.origin, 4096, [&](const Coord& c, int d) { return mTree.lowFaceRange(3, c, d); });
        }
    }

    auto contentBoxes = [](auto& n, int childLog2Span) {
        using Node = std::decay_t<decltype(n)>;
        for (int h = 0; h < 2; ++h) {
            Coord lo{INT_MAX, INT_MAX, INT_MAX}, hi{INT_MIN, INT_MIN, INT_MIN};
            const auto& ranges = h ? n.halo : n.plain;
            for (int s = 0; s < Node::kSlots; ++s) {
                if (ranges[size_t(s)].hi <= 0.f) continue;
                int idx[3] = {s >> (2 * Node::kLog2), (s >> Node::kLog2) & (Node::kDim - 1), s & (Node::kDim - 1)};
                for (int k = 0; k < 3; ++k) {
                    lo[k] = std::min(lo[k], n.origin[k] + (idx[k] << childLog2Span));
                    hi[k] = std::max(hi[k], n.origin[k] + ((idx[k] + 1) << childLog2Span));
                }
            }
            if (lo.x > hi.x) lo = hi = n.origin;  // empty: a zero-size box
            n.contentLo[h] = lo;
            n.contentHi[h] = hi;
        }
    };
    tbb::parallel_for(size_t(0), mTree.lowers.size(), [&](size_t i) { contentBoxes(mLowers[i], 3); });
    tbb::parallel_for(size_t(0), mTree.uppers.size(), [&](size_t i) { contentBoxes(mUppers[i], 7); });

    // Bounds of the voxels that carry density.
    Coord lo{INT_MAX, INT_MAX, INT_MAX}, hi{INT_MIN, INT_MIN, INT_MIN};
    auto extendBox = [&](const Coord& a, int span) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], a[k]);
            hi[k] = std::max(hi[k], a[k] + span - 1);
        }
    };
    for (const RootEntry& e : mTree.root) {
        if (e.plain.hi <= 0.f) continue;
        if (e.child == kNoChild) { extendBox(e.origin, 4096); continue; }
        const UpperNode& up = mUppers[e.child];
        for (int s2 = 0; s2 < UpperNode::kSlots; ++s2) {
            if (up.plain[size_t(s2)].hi <= 0.f) continue;
            if (up.child[size_t(s2)] == kNoChild) { extendBox(slotOrigin(up, s2, 7), 128); continue; }
            const LowerNode& lw = mLowers[up.child[size_t(s2)]];
            for (int s1 = 0; s1 < LowerNode::kSlots; ++s1) {
                if (lw.plain[size_t(s1)].hi <= 0.f) continue;
                Coord o = slotOrigin(lw, s1, 3);
                if (lw.child[size_t(s1)] == kNoChild) { extendBox(o, 8); continue; }
                const LeafNode& leaf = mLeaves[lw.child[size_t(s1)]];
                for (int x = 0; x < 8; ++x)
                    for (int y = 0; y < 8; ++y)
                        for (int z = 0; z < 8; ++z)
                            if (leaf.at(x, y, z) > 0.f) extendBox({o.x + x, o.y + y, o.z + z}, 1);
            }
        }
    }
    FlatHeader& h = *reinterpret_cast<FlatHeader*>(mTree.mBuffer.bytes.get());
    h.hasDensity = lo.x <= hi.x ? 1u : 0u;
    h.densityMin = lo;
    h.densityMax = hi;
    DensityTree done = std::move(mTree);
    done.densityMin = lo;
    done.densityMax = hi;
    mTree = DensityTree();
    mRoots = nullptr;
    mUppers = nullptr;
    mLowers = nullptr;
    mLeaves = nullptr;
    return done;
}

Range DensityTree::valueRange() const
{
    Range r = Range::empty();
    for (const RootEntry& e : root) r.extend(e.plain);
    if (root.empty()) r = {0.f, 0.f};
    return r;
}

bool DensityTree::hasDensity() const { return valueRange().hi > 0.f; }

double DensityTree::meanDensity() const
{
    // Voxels of every leaf (their own 8^3, not the apron) and tiles, each tile counting its voxels.
    double sum = 0.0, count = 0.0;
    auto add = [&](double v, double n) {
        if (v > 0.0) {
            sum += v * n;
            count += n;
        }
    };
    for (const LeafNode& l : leaves)
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z) add(l.at(x, y, z), 1.0);
    for (const LowerNode& n : lowers)
        for (int i = 0; i < LowerNode::kSlots; ++i)
            if (n.child[size_t(i)] == kNoChild) add(n.tile[size_t(i)], 512.0);
    for (const UpperNode& n : uppers)
        for (int i = 0; i < UpperNode::kSlots; ++i)
            if (n.child[size_t(i)] == kNoChild) add(n.tile[size_t(i)], 128.0 * 128.0 * 128.0);
    for (const RootEntry& e : root)
        if (e.child == kNoChild) add(e.tile, 4096.0 * 4096.0 * 4096.0);
    return count > 0.0 ? sum / count : 0.0;
}

DensityTree mapValues(const DensityTree& tree, const std::function<float(float)>& f)
{
    // The entries the builder would add for the filter's reach are added again by it: pass the others.
    std::vector<RootEntry> filled;
    for (const RootEntry& e : tree.root)
        if (e.child != kNoChild || e.tile != 0.f) filled.push_back(e);
    for (RootEntry& e : filled) e.tile = f(e.tile);
    TreeBuilder b(filled, tree.uppers.size(), tree.lowers.size(), tree.leaves.size());
    tbb::parallel_for(size_t(0), tree.uppers.size(), [&](size_t i) {
        UpperNode& n = b.upper(i);
        n.origin = tree.uppers[i].origin;
        for (int s = 0; s < UpperNode::kSlots; ++s) {
            n.child[size_t(s)] = tree.uppers[i].child[size_t(s)];
            n.tile[size_t(s)] = f(tree.uppers[i].tile[size_t(s)]);
        }
    });
    tbb::parallel_for(size_t(0), tree.lowers.size(), [&](size_t i) {
        LowerNode& n = b.lower(i);
        n.origin = tree.lowers[i].origin;
        for (int s = 0; s < LowerNode::kSlots; ++s) {
            n.child[size_t(s)] = tree.lowers[i].child[size_t(s)];
            n.tile[size_t(s)] = f(tree.lowers[i].tile[size_t(s)]);
        }
    });
    tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
        LeafNode& n = b.leaf(i);
        n.origin = tree.leaves[i].origin;
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z) n.v[LeafNode::index(x, y, z)] = f(tree.leaves[i].at(x, y, z));
    });
    return b.finish();
}

} // namespace brume
