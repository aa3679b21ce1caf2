#include "vdb_layout.h"
#include "brume/core/error.h"
#include "brume/core/sniff.h"

#include <openvdb/version.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <vector>

namespace brume {
namespace {

// A bounded reader over one region of the file; every read is checked against the region's end.
class Reader {
public:
    Reader(std::ifstream& in, std::string path, uint64_t fileSize) : mIn(in), mPath(std::move(path)), mSize(fileSize) {}

    void seek(uint64_t at, uint64_t end, const std::string& what)
    {
        if (at > mSize || end > mSize || at > end) fail(what + " lies outside the file");
        mAt = at;
        mEnd = end;
        mIn.clear();
        mIn.seekg(std::streamoff(at));
    }
    uint64_t at() const { return mAt; }
    uint64_t left() const { return mEnd - mAt; }

    template <class T> T read(const std::string& what)
    {
        need(sizeof(T), what);
        T v{};
        mIn.read(reinterpret_cast<char*>(&v), sizeof v);
        if (!mIn) fail("cannot read " + what);
        mAt += sizeof v;
        return v;
    }
    std::string string(const std::string& what, uint64_t limit = UINT64_MAX)
    {
        uint32_t n = read<uint32_t>(what + "'s length");
        need(n, what + " (" + std::to_string(n) + " bytes)");
        if (n > limit) fail(what + " is " + std::to_string(n) + " bytes long");
        std::string s(n, '\0');
        mIn.read(s.data(), std::streamsize(n));
        if (!mIn) fail("cannot read " + what);
        mAt += n;
        return s;
    }
    void skip(uint64_t n, const std::string& what)
    {
        need(n, what);
        mAt += n;
        mIn.seekg(std::streamoff(mAt));
    }
    [[noreturn]] void fail(const std::string& what) const
    {
        throw IoError(mPath + ": corrupt or truncated .vdb file: " + what);
    }

private:
    void need(uint64_t n, const std::string& what) const
    {
        if (n > mEnd - mAt)
            fail(what + " runs past " + (mEnd == mSize ? "the end of the file (" + std::to_string(mSize) + " bytes)"
                                                      : "its grid's data (byte " + std::to_string(mEnd) + ")"));
    }

    std::ifstream& mIn;
    std::string mPath;
    uint64_t mSize, mAt = 0, mEnd = 0;
};

// A MetaMap: a count, then (name, type name, byte size, value) records.
void skipMetaMap(Reader& r, const std::string& where)
{
    uint32_t count = r.read<uint32_t>(where + " metadata count");
    for (uint32_t i = 0; i < count; ++i) {
        std::string name = r.string(where + " metadata name", 4096);
        if (name.empty()) r.fail(where + " metadata record " + std::to_string(i) + " has no name");
        r.string(where + " metadata '" + name + "' type", 4096);
        uint32_t size = r.read<uint32_t>(where + " metadata '" + name + "' size");
        r.skip(size, where + " metadata '" + name + "' (" + std::to_string(size) + " bytes)");
    }
}

constexpr int64_t kMagic = 0x56444220;      // " BDV"
constexpr uint32_t kFirstCheckedVersion = 222;  // text UUID, per-grid compression flags

// Bytes each map OpenVDB 10 registers writes after its name (math/Maps.h, each map's read()); 0 for one of
// variable size (the frustum, handled by the caller) or unknown (OpenVDB refuses those).
uint64_t mapBytes(const std::string& type)
{
    if (type == "AffineMap" || type == "UnitaryMap") return 16 * 8;  // a Mat4d
    if (type == "ScaleMap" || type == "UniformScaleMap") return 5 * 24;  // five Vec3d
    if (type == "ScaleTranslateMap" || type == "UniformScaleTranslateMap") return 6 * 24;
    if (type == "TranslationMap") return 24;
    return 0;
}

// The size of the value type of a tree type OpenVDB 10 registers ("Tree_float_5_4_3", with "_HalfFloat" when
// its leaves are stored as halves, which leaves the root's values whole); 0 for any other.
uint64_t rootValueBytes(std::string type)
{
    const std::string half = "_HalfFloat";
    if (type.size() > half.size() && type.compare(type.size() - half.size(), half.size(), half) == 0)
        type.resize(type.size() - half.size());
    static const std::pair<const char*, uint64_t> kTypes[] = {
        {"bool", 1}, {"mask", 1}, {"float", 4}, {"double", 8}, {"int32", 4}, {"int64", 8},
        {"vec3i", 12}, {"vec3s", 12}, {"vec3d", 24}, {"ptidx32", 4}, {"ptdataidx32", 4}};
    for (auto [name, bytes] : kTypes)
        if (type == std::string("Tree_") + name + "_5_4_3") return bytes;
    return 0;
}

// A 5_4_3 root's child is a 32^3 internal node: in the file its origin (3 int32), its child and value masks
// (4096 bytes each), then at least the flag byte of its values (InternalNode::readTopology,
// io::readCompressedValues). A tile is its origin, its value and its active flag.
constexpr uint64_t kRootChildMinBytes = 12 + 2 * 4096 + 1;

// The grid's transform and the head of its tree, which the reader at `r` (inside the grid's metadata and
// topology, ending at its data position) has reached after the transform's name. OpenVDB's
// RootNode::readTopology reads as many tiles and child nodes as the root declares, without checking the
// stream: a tile count with bit 30 set loops a billion times (20 to 60 s), a large child count allocates
// nodes until memory runs out. An honest file holds every one of them, so the counts times their smallest
// size must fit in the topology.
void checkRootCounts(Reader& r, const std::string& label, const std::string& gridType, std::string map, const char* room)
{
    uint64_t bytes = mapBytes(map);
    if (map == "NonlinearFrustumMap") {
        r.skip(6 * 8 + 2 * 8, label + "'s frustum");  // its box, taper and depth, then a second map
        map = r.string(label + "'s frustum's second map type", 4096);
        bytes = mapBytes(map);
    }
    const uint64_t valueBytes = rootValueBytes(gridType);
    if (bytes == 0 || valueBytes == 0) return;  // a map or tree type OpenVDB will refuse
    r.skip(bytes, label + "'s transform (" + map + ")");
    r.read<int32_t>(label + "'s buffer count");
    r.skip(valueBytes, label + "'s background");
    const uint64_t tiles = r.read<uint32_t>(label + "'s root tile count");
    const uint64_t children = r.read<uint32_t>(label + "'s root child count");
    const uint64_t need = tiles * (12 + valueBytes + 1) + children * kRootChildMinBytes;
    const uint64_t have = r.left();
    if (need > have)
        r.fail(label + "'s root declares " + std::to_string(tiles) + " tiles and " + std::to_string(children) +
               " children, which take at least " + std::to_string(need) + " bytes, but " + room + " has " +
               std::to_string(have));
}

// A grid's metadata, transform and root, from its position to its data position (`room` names that region).
void checkGrid(Reader& r, const std::string& label, const std::string& type, bool instance, const char* room)
{
    r.read<uint32_t>(label + "'s compression flags");
    skipMetaMap(r, label);
    std::string map = r.string(label + "'s transform type", 4096);
    if (map.empty()) r.fail(label + " has no transform type");
    if (!instance) checkRootCounts(r, label, type, map, room);  // an instance has no tree of its own
}

} // namespace

void checkVdbLayout(const std::string& path)
{
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path + ": cannot open");
    const uint64_t size = uint64_t(in.tellg());
    Reader r(in, path, size);
    r.seek(0, size, "the header");
    if (size < 8 || r.read<int64_t>("the magic number") != kMagic) throw IoError(notVdbMessage(path));
    uint32_t version = r.read<uint32_t>("the format version");
    // OpenVDB reads a file from a newer format with a warning and its own, older, parser, which may
    // misread it without noticing: such files are refused.
    if (version > openvdb::OPENVDB_FILE_VERSION)
        throw IoError(path + ": .vdb file format version " + std::to_string(version) + " is newer than this OpenVDB " +
                      OPENVDB_LIBRARY_VERSION_STRING + " reads (up to " + std::to_string(openvdb::OPENVDB_FILE_VERSION) +
                      "); brume refuses it rather than risk misreading it");
    r.read<uint32_t>("the library version");
    r.read<uint32_t>("the library version");
    if (version < kFirstCheckedVersion) return;  // older layouts: left to OpenVDB
    bool offsets = r.read<char>("the header") != 0;
    r.skip(36, "the file's UUID");
    skipMetaMap(r, "file");
    int32_t grids = r.read<int32_t>("the grid count");
    if (grids < 0) r.fail("negative grid count " + std::to_string(grids));
    for (int32_t g = 0; g < grids; ++g) {
        const std::string which = "grid " + std::to_string(g + 1) + " of " + std::to_string(grids);
        std::string name = r.string(which + "'s name", 1 << 20);
        std::string type = r.string(which + "'s type", 4096);
        bool instance = !r.string(which + "'s instance parent", 1 << 20).empty();
        const std::string label = "grid '" + name.substr(0, name.find('\x1e')) + "'";
        int64_t gridPos = r.read<int64_t>(label + "'s position");
        int64_t blockPos = r.read<int64_t>(label + "'s data position");
        int64_t endPos = r.read<int64_t>(label + "'s end position");
        if (!offsets) {
            // A stream (as io::Stream writes for a pipe): the grid follows its descriptor, and where it ends is
            // known only by reading it, so only the first grid is checked, against the end of the file.
            checkGrid(r, label, type, instance, "the rest of the file");
            return;
        }
        if (gridPos != int64_t(r.at()) || blockPos < gridPos || endPos < blockPos)
            r.fail(label + " has positions " + std::to_string(gridPos) + ", " + std::to_string(blockPos) + ", " +
                   std::to_string(endPos) + " out of order");
        if (uint64_t(endPos) > size)
            r.fail(label + " ends at byte " + std::to_string(endPos) + " but the file has " + std::to_string(size) + " bytes");
        // The grid's metadata, transform and topology lie before its data.
        r.seek(uint64_t(gridPos), uint64_t(blockPos), label);
        checkGrid(r, label, type, instance, "its topology");
        r.seek(uint64_t(endPos), size, "grid " + std::to_string(g + 2));
    }
}

} // namespace brume
