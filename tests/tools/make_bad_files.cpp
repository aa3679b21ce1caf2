// make_bad_files OUTDIR [--flips N]: writes the corrupt and wrong .vdb files that tests/bad_input.sh feeds
// to brume, one file per case (OUTDIR/CASE.vdb), and with --flips N also N copies of a zip-compressed, a
// blosc-compressed and an uncompressed file with random bits flipped (flip-KIND-SEED.vdb).
// make_bad_files --seeds OUTDIR: small good files, the seed corpus of the fuzz_vdb fuzzer, and small copies
// of the cases on which OpenVDB's reader loops (seed-spin-*).
//
// Corruptions are placed by reading the file's own layout (header, grid descriptor, metadata, transform,
// topology, leaf buffers), so each case hits the structure its name says. The tool fails loudly when the
// layout is not what it expects, rather than writing a case that tests nothing.
#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/math/Maps.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Bytes = std::vector<unsigned char>;
std::string gDir;

[[noreturn]] void fail(const std::string& msg) { throw std::runtime_error(msg); }

Bytes readBytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& name, const Bytes& b, size_t n = SIZE_MAX)
{
    std::ofstream out(gDir + "/" + name + ".vdb", std::ios::binary);
    out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(std::min(n, b.size())));
    if (!out) fail("cannot write " + name);
}

template <class T> T get(const Bytes& b, size_t at)
{
    if (at + sizeof(T) > b.size()) fail("layout: read past the end at " + std::to_string(at));
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    return v;
}
template <class T> Bytes with(Bytes b, size_t at, T v)
{
    std::memcpy(b.data() + at, &v, sizeof v);
    return b;
}

// Where the structures of a one-grid file lie.
struct Layout {
    size_t uuid = 0, fileMeta = 0, gridCount = 0, nameLen = 0, typeLen = 0, positions = 0;
    int64_t gridPos = 0, blockPos = 0, endPos = 0;
    size_t gridMetaCount = 0, gridMetaEnd = 0, firstMetaName = 0, firstMetaValueSize = 0;
    size_t voxelCountValue = 0, bboxMinValue = 0;
    size_t mapType = 0, mapData = 0;
    std::string mapName, gridType;
    size_t bufferChunk = 0;  // the first compressed leaf chunk's int64 size, 0 if none
    size_t rootTiles = 0, rootChildren = 0;  // the root node's uint32 tile and child counts
};

size_t skipString(const Bytes& b, size_t at) { return at + 4 + get<uint32_t>(b, at); }
std::string readString(const Bytes& b, size_t at)
{
    uint32_t n = get<uint32_t>(b, at);
    if (at + 4 + n > b.size()) fail("layout: string past the end");
    return std::string(reinterpret_cast<const char*>(b.data() + at + 4), n);
}

// A MetaMap: count, then (name, type name, uint32 size, value) entries. Returns its end; records where
// the named int64 and vec3i values sit.
size_t walkMetaMap(const Bytes& b, size_t at, Layout* L)
{
    uint32_t count = get<uint32_t>(b, at);
    at += 4;
    for (uint32_t i = 0; i < count; ++i) {
        if (L && i == 0) L->firstMetaName = at;
        std::string name = readString(b, at);
        at = skipString(b, at);
        at = skipString(b, at);
        if (L && i == 0) L->firstMetaValueSize = at;
        uint32_t size = get<uint32_t>(b, at);
        if (L && name == "file_voxel_count") L->voxelCountValue = at + 4;
        if (L && name == "file_bbox_min") L->bboxMinValue = at + 4;
        at += 4 + size;
    }
    return at;
}

bool zlibChunkAt(const Bytes& b, size_t p, size_t end)
{
    if (p + 10 > end) return false;
    int64_t n = get<int64_t>(b, p);
    return n > 2 && int64_t(p + 8) + n <= int64_t(end) && b[p + 8] == 0x78 && ((b[p + 8] << 8) | b[p + 9]) % 31 == 0;
}
bool bloscChunkAt(const Bytes& b, size_t p, size_t end)
{
    if (p + 24 > end) return false;
    int64_t n = get<int64_t>(b, p);
    uint32_t raw = get<uint32_t>(b, p + 12);
    return n >= 16 && int64_t(p + 8) + n <= int64_t(end) && b[p + 8] == 2 && b[p + 11] == 4 && raw > 0 && raw <= 4 * 32768;
}

// A file written by io::Stream (no grid offsets: the header's flag is 0 and each grid's positions are 0)
// parses with stream = true; its grid runs to the end of the file.
Layout parse(const Bytes& b, int compression, bool stream = false)
{
    Layout L;
    if (get<int64_t>(b, 0) != openvdb::OPENVDB_MAGIC) fail("layout: no magic");
    L.uuid = 8 + 12 + 1;
    L.fileMeta = L.uuid + 36;
    L.gridCount = walkMetaMap(b, L.fileMeta, nullptr);
    if (get<int32_t>(b, L.gridCount) != 1) fail("layout: expected one grid");
    L.nameLen = L.gridCount + 4;
    L.typeLen = skipString(b, L.nameLen);
    L.gridType = readString(b, L.typeLen);
    L.positions = skipString(b, skipString(b, L.typeLen));
    L.gridPos = get<int64_t>(b, L.positions);
    L.blockPos = get<int64_t>(b, L.positions + 8);
    L.endPos = get<int64_t>(b, L.positions + 16);
    if (stream) {
        if (b[8 + 12] != 0 || L.gridPos || L.blockPos || L.endPos) fail("layout: a stream with grid offsets");
        L.gridPos = int64_t(L.positions + 24);
        L.blockPos = L.endPos = int64_t(b.size());
    }
    if (L.gridPos != int64_t(L.positions + 24) || L.blockPos <= L.gridPos || L.endPos != int64_t(b.size()))
        fail("layout: unexpected grid positions");
    L.gridMetaCount = size_t(L.gridPos) + 4;  // after the grid's compression flags
    L.gridMetaEnd = walkMetaMap(b, L.gridMetaCount, &L);
    if (!L.voxelCountValue || !L.bboxMinValue) fail("layout: no file_voxel_count / file_bbox_min");
    L.mapType = L.gridMetaEnd;
    L.mapName = readString(b, L.mapType);
    L.mapData = skipString(b, L.mapType);
    // The topology follows the map: the tree's int32 buffer count (1), the root's background, then its
    // tile and child counts (tree/RootNode.h readTopology). Only float grids with uniform-scale maps here.
    if (L.mapName == "UniformScaleMap" && L.gridType.rfind("Tree_float_", 0) == 0) {
        const size_t tree = L.mapData + 5 * 24;  // five Vec3d
        if (get<int32_t>(b, tree) != 1) fail("layout: buffer count " + std::to_string(get<int32_t>(b, tree)));
        L.rootTiles = tree + 4 + sizeof(float);
        L.rootChildren = L.rootTiles + 4;
        if (get<uint32_t>(b, L.rootTiles) > 64 || get<uint32_t>(b, L.rootChildren) == 0 || get<uint32_t>(b, L.rootChildren) > 64)
            fail("layout: root counts " + std::to_string(get<uint32_t>(b, L.rootTiles)) + ", " +
                 std::to_string(get<uint32_t>(b, L.rootChildren)));
    }
    for (size_t p = size_t(L.blockPos); p < b.size() && !L.bufferChunk; ++p)
        if ((compression & openvdb::io::COMPRESS_ZIP) ? zlibChunkAt(b, p, b.size())
                                                        : (compression & openvdb::io::COMPRESS_BLOSC) && bloscChunkAt(b, p, b.size()))
            L.bufferChunk = p;
    if (compression != openvdb::io::COMPRESS_NONE && !L.bufferChunk && !stream) fail("layout: no compressed leaf chunk found");
    return L;
}

// A smooth density in a 40^3 box (no fog-volume class: OpenVDB never zips those): leaves that compress (so the files have real compressed chunks) and
// vary (so no leaf collapses into a tile).
openvdb::FloatGrid::Ptr makeGrid(openvdb::math::Transform::Ptr xf = nullptr)
{
    auto g = openvdb::FloatGrid::create(0.f);
    g->setName("density");
    g->setTransform(xf ? xf : openvdb::math::Transform::createLinearTransform(0.5));
    auto acc = g->getAccessor();
    for (int x = 0; x < 40; ++x)
        for (int y = 0; y < 40; ++y)
            for (int z = 0; z < 40; ++z) acc.setValue({x, y, z}, 0.2f + 0.01f * float(x + 2 * y + 3 * z) / 6.f);
    return g;
}

// As io::Stream writes it, for a pipe: no grid offsets.
Bytes writeStream(const std::string& name, openvdb::GridPtrVec grids, uint32_t compression)
{
    std::string path = gDir + "/" + name + ".vdb";
    {
        std::ofstream out(path, std::ios::binary);
        openvdb::io::Stream s(out);
        s.setCompression(compression);
        s.write(grids);
    }
    return readBytes(path);
}

// The root's tile count with bit 30 set (2^30 more tiles than the file holds), the corruption fuzzing found
// in real files: OpenVDB's RootNode::readTopology loops over every declared tile, reading from a stream that
// has long failed, for 20 to 60 s (a child count with bit 16 set allocates nodes for 12 s until memory runs
// out).
Bytes withRootTiles(const Bytes& b, const Layout& L)
{
    if (!L.rootTiles) fail("layout: no root counts found");
    return with<uint32_t>(b, L.rootTiles, get<uint32_t>(b, L.rootTiles) | (1u << 30));
}

Bytes writeGrid(const std::string& name, openvdb::GridBase::Ptr g, uint32_t compression)
{
    std::string path = gDir + "/" + name + ".vdb";
    openvdb::io::File f(path);
    f.setCompression(compression);
    openvdb::GridPtrVec grids;
    if (g) grids.push_back(g);
    f.write(grids);
    f.close();
    return readBytes(path);
}

// A stream (no grid offsets, as io::Stream writes for a pipe) whose grid's root declares 2^30 more tiles
// (PREFIXstream-root-tiles); and one of two grids whose second grid's does (PREFIXstream-second-grid), which
// brume's own check cannot reach (a stream's grids have no positions), so only the watch on the child stops
// it. A grid's bytes in a stream are the same wherever it stands: the second grid is the tail of a stream of
// it alone, after the first grid's bytes.
void writeStreamSpins(const std::string& prefix)
{
    const uint32_t zip = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
    Bytes one = writeStream(prefix + "stream-root-tiles", {makeGrid()}, zip);
    writeBytes(prefix + "stream-root-tiles", withRootTiles(one, parse(one, int(zip), /*stream=*/true)));
    auto second = makeGrid();
    second->setName("density2");
    Bytes alone = writeStream(prefix + "stream-second-grid", {second}, zip);
    Bytes two = writeStream(prefix + "stream-second-grid", {makeGrid(), second}, zip);
    Layout S = parse(alone, int(zip), /*stream=*/true);
    const size_t firstEnd = one.size(), tail = alone.size() - S.nameLen;
    if (two.size() != firstEnd + tail || !std::equal(alone.begin() + long(S.nameLen), alone.end(), two.begin() + long(firstEnd)))
        fail("layout: the second grid of a stream is not the grid as a stream alone");
    S.rootTiles += firstEnd - S.nameLen;
    writeBytes(prefix + "stream-second-grid", withRootTiles(two, S));
}

void makeCases()
{
    const uint32_t none = openvdb::io::COMPRESS_NONE, zip = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK,
                   blosc = openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
    struct Kind { const char* name; uint32_t compression; };
    for (Kind k : {Kind{"none", none}, Kind{"zip", zip}, Kind{"blosc", blosc}}) {
        const std::string K = k.name;
        Bytes b = writeGrid("good-" + K, makeGrid(), k.compression);
        Layout L = parse(b, int(k.compression));
        // Truncations at every structural boundary.
        writeBytes("cut-magic-" + K, b, 4);
        writeBytes("cut-version-" + K, b, 14);
        writeBytes("cut-uuid-" + K, b, L.uuid + 10);
        writeBytes("cut-file-metadata-" + K, b, L.fileMeta + 2);
        writeBytes("cut-descriptor-" + K, b, L.nameLen + 6);
        writeBytes("cut-grid-positions-" + K, b, L.positions + 12);
        writeBytes("cut-grid-metadata-" + K, b, (L.gridMetaCount + L.gridMetaEnd) / 2);
        writeBytes("cut-transform-" + K, b, L.mapData + 8);
        writeBytes("cut-topology-" + K, b, (L.mapData + size_t(L.blockPos)) / 2);
        writeBytes("cut-leaf-buffers-" + K, b, size_t(L.blockPos) + (b.size() - size_t(L.blockPos)) / 2);
        writeBytes("cut-last-byte-" + K, b, b.size() - 1);
        // Absurd sizes and offsets.
        const int64_t big31 = int64_t(1) << 31, big47 = int64_t(1) << 47;
        writeBytes("size-name-2e31-" + K, with<uint32_t>(b, L.nameLen, uint32_t(big31 - 1)));
        writeBytes("size-name-negative-" + K, with<int32_t>(b, L.nameLen, -2));
        writeBytes("size-type-2e31-" + K, with<uint32_t>(b, L.typeLen, uint32_t(big31)));
        writeBytes("size-grid-count-2e31-" + K, with<int32_t>(b, L.gridCount, int32_t(big31 - 1)));
        writeBytes("size-grid-count-negative-" + K, with<int32_t>(b, L.gridCount, -5));
        writeBytes("size-metadata-count-2e31-" + K, with<uint32_t>(b, L.gridMetaCount, uint32_t(big31 - 1)));
        writeBytes("size-metadata-name-2e31-" + K, with<uint32_t>(b, L.firstMetaName, uint32_t(big31 - 16)));
        writeBytes("size-metadata-value-2e31-" + K, with<uint32_t>(b, L.firstMetaValueSize, uint32_t(big31)));
        writeBytes("size-map-name-2e31-" + K, with<uint32_t>(b, L.mapType, uint32_t(big31 - 1)));
        writeBytes("offset-grid-past-end-" + K, with<int64_t>(b, L.positions, int64_t(b.size()) + 1000));
        writeBytes("offset-grid-2e47-" + K, with<int64_t>(b, L.positions, big47));
        writeBytes("offset-grid-negative-" + K, with<int64_t>(b, L.positions, -big47));
        writeBytes("offset-block-past-end-" + K, with<int64_t>(b, L.positions + 8, int64_t(b.size()) + 1000));
        writeBytes("offset-end-past-end-" + K, with<int64_t>(b, L.positions + 16, big47));
        // Counts that make OpenVDB's reader loop (see withRootTiles).
        writeBytes("spin-root-tiles-" + K, withRootTiles(b, L));
        if (k.compression == none)  // compressed, the second child's read fails at once
            writeBytes("spin-root-children-" + K, with<uint32_t>(b, L.rootChildren, get<uint32_t>(b, L.rootChildren) | (1u << 16)));
        if (L.bufferChunk) {
            for (auto [tag, v] : {std::pair<const char*, int64_t>{"2e31", big31 - 1}, {"2e47", big47}, {"negative-2e31", -big31},
                                  {"negative-2e47", -big47}, {"negative-1", -1}})
                writeBytes(std::string("size-leaf-chunk-") + tag + "-" + K, with<int64_t>(b, L.bufferChunk, v));
        }
        // Unknown and mismatched types.
        if (L.gridType != "Tree_float_5_4_3") fail("layout: grid type " + L.gridType);
        Bytes t = b;
        std::memcpy(t.data() + L.typeLen + 4, "Tree_flaot_5_4_3", 16);
        writeBytes("type-unknown-" + K, t);
        std::memcpy(t.data() + L.typeLen + 4, "Tree_int32_5_4_3", 16);
        writeBytes("type-mismatched-" + K, t);
        Bytes m = b;
        if (L.mapName.size() < 4) fail("layout: map name " + L.mapName);
        m[L.mapType + 4 + 1] ^= 0x20;  // flip the case of one letter
        writeBytes("type-unknown-map-" + K, m);
        // Loads, but disagrees with its own metadata.
        writeBytes("metadata-voxel-count-" + K, with<int64_t>(b, L.voxelCountValue, get<int64_t>(b, L.voxelCountValue) + 1));
        writeBytes("metadata-bbox-" + K, with<int32_t>(b, L.bboxMinValue, get<int32_t>(b, L.bboxMinValue) - 3));
        // Voxel sizes that are no transform: the map's first values are its scale (and voxel size).
        if (L.mapName != "UniformScaleMap") fail("layout: map " + L.mapName);
        for (auto [tag, v] : {std::pair<const char*, double>{"zero", 0.0}, {"nan", std::nan("")},
                              {"infinite", std::numeric_limits<double>::infinity()}}) {
            Bytes s = b;
            for (int i = 0; i < 6; ++i) s = with<double>(s, L.mapData + 8 * size_t(i), v);
            writeBytes(std::string("voxel-size-") + tag + "-" + K, s);
        }
    }

    writeStreamSpins("spin-");
    // Files that OpenVDB writes happily but that are no density to render.
    writeGrid("zero-grids", nullptr, openvdb::io::COMPRESS_NONE);
    openvdb::math::Mat4d aff(1., 0.2, 0., 0., 0., 1., 0., 0., 0., 0., 0.5, 0., 3., 4., 5., 1.);
    Bytes a = writeGrid("singular-transform", makeGrid(openvdb::math::Transform::createLinearTransform(aff)), openvdb::io::COMPRESS_NONE);
    {
        Layout L = parse(a, openvdb::io::COMPRESS_NONE);
        if (L.mapName != "AffineMap") fail("layout: map " + L.mapName);
        // AffineMap stores its 4x4 matrix first: make the third row equal the first (determinant 0).
        for (int c = 0; c < 4; ++c) a = with<double>(a, L.mapData + 8 * size_t(8 + c), get<double>(a, L.mapData + 8 * size_t(c)));
        writeBytes("singular-transform", a);
    }
    auto frustum = openvdb::math::Transform::createFrustumTransform(openvdb::BBoxd({0, 0, 0}, {40, 40, 40}), 0.5, 2.0, 0.1);
    writeGrid("non-affine-transform", makeGrid(frustum), openvdb::io::COMPRESS_ZIP);
    auto nanbg = makeGrid();
    nanbg->tree().root().setBackground(std::numeric_limits<float>::quiet_NaN(), /*updateChildNodes=*/true);
    writeGrid("nan-background", nanbg, openvdb::io::COMPRESS_ZIP);
    auto fogbg = makeGrid();  // a background that would fill all space with density 0.5
    fogbg->tree().root().setBackground(0.5f, /*updateChildNodes=*/true);
    writeGrid("nonzero-background", fogbg, openvdb::io::COMPRESS_ZIP);
    auto vectors = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.f));  // no scalar to read as density
    vectors->setName("velocity");
    vectors->tree().setValue({1, 2, 3}, openvdb::Vec3s(7.f, 0.f, 1.f));
    writeGrid("wrong-grid-type", vectors, openvdb::io::COMPRESS_ZIP);
    // A file from a format newer than this OpenVDB reads (OpenVDB would warn and read it anyway).
    {
        Bytes f = writeGrid("version-future", makeGrid(), openvdb::io::COMPRESS_ZIP);
        writeBytes("version-future", with<uint32_t>(f, 8, 65535u));
    }
    // Not .vdb files at all.
    writeBytes("empty", Bytes());
    writeBytes("zero-filled", Bytes(4096, 0));
    std::mt19937 rng(11);
    Bytes noise(4096);
    for (auto& c : noise) c = static_cast<unsigned char>(rng());
    writeBytes("random-bytes", noise);
    const char text[] = "#!/bin/sh\necho this is not a volume\n";
    writeBytes("not-vdb", Bytes(text, text + sizeof text - 1));
}

// Random bit flips anywhere past the magic number: 1 to 16 bits per file.
void makeFlips(int n)
{
    const uint32_t kinds[] = {openvdb::io::COMPRESS_NONE, openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK,
                              openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK};
    const char* names[] = {"none", "zip", "blosc"};
    for (int k = 0; k < 3; ++k) {
        Bytes b = writeGrid(std::string("flip-source-") + names[k], makeGrid(), kinds[k]);
        for (int seed = 1; seed <= n; ++seed) {
            std::mt19937_64 rng(uint64_t(seed) * 7919 + uint64_t(k));
            Bytes f = b;
            int bits = 1 + int(rng() % 16);
            for (int i = 0; i < bits; ++i) {
                size_t at = 8 + size_t(rng() % (f.size() - 8));
                f[at] ^= static_cast<unsigned char>(1u << (rng() % 8));
            }
            writeBytes(std::string("flip-") + names[k] + "-" + std::to_string(seed), f);
        }
    }
}

// Small good files for a fuzzer's seed corpus: each compression, several leaves and a tile, two grids,
// a vec3 grid and a level set, so that mutations start from every kind of structure.
void makeSeeds()
{
    const uint32_t kinds[] = {openvdb::io::COMPRESS_NONE, openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK,
                              openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK};
    const char* names[] = {"none", "zip", "blosc"};
    auto small = [] {
        auto g = openvdb::FloatGrid::create(0.f);
        g->setName("density");
        auto acc = g->getAccessor();
        for (int x = 0; x < 12; ++x)
            for (int y = 0; y < 10; ++y)
                for (int z = 0; z < 9; ++z) acc.setValue({x, y, z}, 0.25f * float((x + y + z) % 5));
        g->tree().addTile(1, {64, 0, 0}, 0.5f, true);
        return g;
    };
    for (int k = 0; k < 3; ++k) {
        Bytes b = writeGrid(std::string("seed-") + names[k], small(), kinds[k]);
        // The loop fuzzing found (see withRootTiles), so that mutations start from it too.
        Layout L = parse(b, int(kinds[k]));
        writeBytes(std::string("seed-spin-root-tiles-") + names[k], withRootTiles(b, L));
        if (k == 0) writeBytes("seed-spin-root-children-none", with<uint32_t>(b, L.rootChildren, get<uint32_t>(b, L.rootChildren) | (1u << 16)));
    }
    writeStreamSpins("seed-spin-");
    std::string path = gDir + "/seed-two-grids.vdb";
    auto vec = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.f));
    vec->setName("color");
    vec->tree().setValue({1, 1, 1}, openvdb::Vec3s(1.f, 0.5f, 0.25f));
    openvdb::io::File f(path);
    f.write({small(), vec});
    f.close();
    auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(3.f, openvdb::Vec3f(0.f), 0.5f, 2.f);
    writeGrid("seed-level-set", ls, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
}

} // namespace

int main(int argc, char** argv)
{
    bool seeds = argc == 3 && std::string(argv[1]) == "--seeds";
    if (!seeds && argc != 2 && !(argc == 4 && std::string(argv[2]) == "--flips")) {
        std::fprintf(stderr, "usage: make_bad_files OUTDIR [--flips N] | make_bad_files --seeds OUTDIR\n");
        return 2;
    }
    gDir = argv[seeds ? 2 : 1];
    try {
        openvdb::initialize();
        if (seeds) {
            makeSeeds();
            return 0;
        }
        makeCases();
        if (argc == 4) makeFlips(std::stoi(argv[3]));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "make_bad_files: %s\n", e.what());
        return 1;
    }
    return 0;
}
