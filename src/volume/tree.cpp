#include "brume/volume/tree.h"

#include <tbb/parallel_for.h>

#include <climits>

namespace brume {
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

template <int Log2>
Range unionOf(const std::vector<Range>& ranges)
{
    Range r = Range::empty();
    for (const Range& s : ranges) r.extend(s);
    return r;
}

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

void DensityTree::finalize()
{
    mRootIndex.clear();
    for (size_t i = 0; i < root.size(); ++i) mRootIndex[rootKey(root[i].origin)] = uint32_t(i);
    // The trilinear filter reads one voxel into the +side neighbour, so the dual cells just below an entry
    // carry density although no node holds them. Empty entries on the -x, -y, -z sides give those cells a
    // home; their halo range makes the walk descend into their boundary only.
    const size_t filled = root.size();
    for (size_t i = 0; i < filled; ++i) {
        for (int d = 1; d < 8; ++d) {
            Coord o = root[i].origin;
            Coord n{o.x - ((d >> 2) & 1) * 4096, o.y - ((d >> 1) & 1) * 4096, o.z - (d & 1) * 4096};
            if (mRootIndex.count(rootKey(n))) continue;
            RootEntry e;
            e.origin = n;
            mRootIndex[rootKey(n)] = uint32_t(root.size());
            root.push_back(e);
        }
    }

    mRootOrigins.clear();
    for (const RootEntry& e : root) mRootOrigins.push_back(e.origin);

    // Aprons: the +1 layer read from the neighbours (already-filled interior values only).
    tbb::parallel_for(size_t(0), leaves.size(), [&](size_t i) {
        LeafNode& leaf = leaves[i];
        for (int x = 0; x < 9; ++x)
            for (int y = 0; y < 9; ++y)
                for (int z = 0; z < 9; ++z)
                    if (x == 8 || y == 8 || z == 8)
                        leaf.v[LeafNode::index(x, y, z)] =
                            valueAt({leaf.origin.x + x, leaf.origin.y + y, leaf.origin.z + z});
    });

    // Plain ranges, bottom up.
    tbb::parallel_for(size_t(0), lowers.size(), [&](size_t i) {
        LowerNode& n = lowers[i];
        for (int s = 0; s < LowerNode::kSlots; ++s) {
            if (n.child[size_t(s)] == kNoChild) {
                n.plain[size_t(s)] = {n.tile[size_t(s)], n.tile[size_t(s)]};
                continue;
            }
            const LeafNode& leaf = leaves[n.child[size_t(s)]];
            Range r = Range::empty();
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y)
                    for (int z = 0; z < 8; ++z) r.extend(leaf.at(x, y, z));
            n.plain[size_t(s)] = r;
        }
    });
    tbb::parallel_for(size_t(0), uppers.size(), [&](size_t i) {
        UpperNode& n = uppers[i];
        for (int s = 0; s < UpperNode::kSlots; ++s)
            n.plain[size_t(s)] = n.child[size_t(s)] == kNoChild
                                     ? Range{n.tile[size_t(s)], n.tile[size_t(s)]}
                                     : unionOf<4>(lowers[n.child[size_t(s)]].plain);
    });
    for (RootEntry& e : root)
        e.plain = e.child == kNoChild ? Range{e.tile, e.tile} : unionOf<5>(uppers[e.child].plain);

    // Halo ranges, bottom up. Leaves are exact (their apron is the halo); tiles take the ranges of their
    // +side neighbours' facing layer of children, which is conservative (exact for leaf-sized tiles).
    tbb::parallel_for(size_t(0), lowers.size(), [&](size_t i) {
        LowerNode& n = lowers[i];
        for (int s = 0; s < LowerNode::kSlots; ++s) {
            Range r = Range::empty();
            if (n.child[size_t(s)] != kNoChild) {
                for (float v : leaves[n.child[size_t(s)]].v) r.extend(v);
            } else {
                r.extend(n.tile[size_t(s)]);
                Coord o = slotOrigin(n, s, 3);
                extendByPlusNeighbours(r, o, 8, [&](const Coord& c, int d) { return lowFaceRange(1, c, d); });
            }
            n.halo[size_t(s)] = r;
        }
    });
    tbb::parallel_for(size_t(0), uppers.size(), [&](size_t i) {
        UpperNode& n = uppers[i];
        for (int s = 0; s < UpperNode::kSlots; ++s) {
            Range r = Range::empty();
            if (n.child[size_t(s)] != kNoChild) {
                r = unionOf<4>(lowers[n.child[size_t(s)]].halo);
            } else {
                r.extend(n.tile[size_t(s)]);
                extendByPlusNeighbours(r, slotOrigin(n, s, 7), 128, [&](const Coord& c, int d) { return lowFaceRange(2, c, d); });
            }
            n.halo[size_t(s)] = r;
        }
    });
    for (RootEntry& e : root) {
        if (e.child != kNoChild) {
            e.halo = unionOf<5>(uppers[e.child].halo);
        } else {
            e.halo = {e.tile, e.tile};
            extendByPlusNeighbours(e.halo, e.origin, 4096, [&](const Coord& c, int d) { return lowFaceRange(3, c, d); });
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
    tbb::parallel_for(size_t(0), lowers.size(), [&](size_t i) { contentBoxes(lowers[i], 3); });
    tbb::parallel_for(size_t(0), uppers.size(), [&](size_t i) { contentBoxes(uppers[i], 7); });

    // Bounds of the voxels that carry density.
    Coord lo{INT_MAX, INT_MAX, INT_MAX}, hi{INT_MIN, INT_MIN, INT_MIN};
    auto extendBox = [&](const Coord& a, int span) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], a[k]);
            hi[k] = std::max(hi[k], a[k] + span - 1);
        }
    };
    for (const RootEntry& e : root) {
        if (e.plain.hi <= 0.f) continue;
        if (e.child == kNoChild) { extendBox(e.origin, 4096); continue; }
        const UpperNode& up = uppers[e.child];
        for (int s2 = 0; s2 < UpperNode::kSlots; ++s2) {
            if (up.plain[size_t(s2)].hi <= 0.f) continue;
            if (up.child[size_t(s2)] == kNoChild) { extendBox(slotOrigin(up, s2, 7), 128); continue; }
            const LowerNode& lw = lowers[up.child[size_t(s2)]];
            for (int s1 = 0; s1 < LowerNode::kSlots; ++s1) {
                if (lw.plain[size_t(s1)].hi <= 0.f) continue;
                Coord o = slotOrigin(lw, s1, 3);
                if (lw.child[size_t(s1)] == kNoChild) { extendBox(o, 8); continue; }
                const LeafNode& leaf = leaves[lw.child[size_t(s1)]];
                for (int x = 0; x < 8; ++x)
                    for (int y = 0; y < 8; ++y)
                        for (int z = 0; z < 8; ++z)
                            if (leaf.at(x, y, z) > 0.f) extendBox({o.x + x, o.y + y, o.z + z}, 1);
            }
        }
    }
    densityMin = lo;
    densityMax = hi;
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

size_t DensityTree::memoryBytes() const
{
    size_t slotBytes = sizeof(uint32_t) + sizeof(float) + 2 * sizeof(Range);
    return root.size() * sizeof(RootEntry) + uppers.size() * UpperNode::kSlots * slotBytes +
           lowers.size() * LowerNode::kSlots * slotBytes + leaves.size() * sizeof(LeafNode);
}

} // namespace brume
