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
    if (!offsets) return;  // a stream: grids follow one another without positions
    int32_t grids = r.read<int32_t>("the grid count");
    if (grids < 0) r.fail("negative grid count " + std::to_string(grids));
    for (int32_t g = 0; g < grids; ++g) {
        const std::string which = "grid " + std::to_string(g + 1) + " of " + std::to_string(grids);
        std::string name = r.string(which + "'s name", 1 << 20);
        std::string type = r.string(which + "'s type", 4096);
        r.string(which + "'s instance parent", 1 << 20);
        const std::string label = "grid '" + name.substr(0, name.find('\x1e')) + "'";
        int64_t gridPos = r.read<int64_t>(label + "'s position");
        int64_t blockPos = r.read<int64_t>(label + "'s data position");
        int64_t endPos = r.read<int64_t>(label + "'s end position");
        if (gridPos != int64_t(r.at()) || blockPos < gridPos || endPos < blockPos)
            r.fail(label + " has positions " + std::to_string(gridPos) + ", " + std::to_string(blockPos) + ", " +
                   std::to_string(endPos) + " out of order");
        if (uint64_t(endPos) > size)
            r.fail(label + " ends at byte " + std::to_string(endPos) + " but the file has " + std::to_string(size) + " bytes");
        // The grid's metadata and transform name lie before its data.
        r.seek(uint64_t(gridPos), uint64_t(blockPos), label);
        r.read<uint32_t>(label + "'s compression flags");
        skipMetaMap(r, label);
        if (r.string(label + "'s transform type", 4096).empty()) r.fail(label + " has no transform type");
        r.seek(uint64_t(endPos), size, "grid " + std::to_string(g + 2));
    }
}

} // namespace brume
