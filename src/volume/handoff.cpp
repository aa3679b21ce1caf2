#include "handoff.h"
#include "brume/core/error.h"
#include "isolate.h"
#include "vdb_log.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace brume {
namespace {

// The memfd: a directory page at offset 0, then for each volume its description and its tree, each
// starting on a page.
constexpr uint32_t kMagic = 0x564d5242u;  // "BRMV"
constexpr size_t kMaxVolumes = 6;  // a vec3 grid's signed parts
struct DirEntry {
    uint64_t metaOffset, metaBytes, treeOffset, treeBytes;
};
struct Directory {
    uint32_t magic, count;
    DirEntry entry[kMaxVolumes];
};

size_t pageSize() { return size_t(sysconf(_SC_PAGE_SIZE)); }
size_t roundUp(size_t n) { return (n + pageSize() - 1) / pageSize() * pageSize(); }

// A volume's fields other than its tree, as bytes.
class Writer {
public:
    template <class T>
    void put(const T& v)
    {
        const auto* p = reinterpret_cast<const unsigned char*>(&v);
        bytes.insert(bytes.end(), p, p + sizeof v);
    }
    void put(const std::string& s)
    {
        put(uint64_t(s.size()));
        bytes.insert(bytes.end(), s.begin(), s.end());
    }
    std::vector<unsigned char> bytes;
};

class Reader {
public:
    Reader(const std::vector<unsigned char>& b, const std::string& what) : mBytes(b), mWhat(what) {}
    template <class T>
    void get(T& v)
    {
        need(sizeof v);
        std::memcpy(&v, mBytes.data() + mAt, sizeof v);
        mAt += sizeof v;
    }
    void get(std::string& s)
    {
        uint64_t n = 0;
        get(n);
        need(n);
        s.assign(reinterpret_cast<const char*>(mBytes.data() + mAt), size_t(n));
        mAt += size_t(n);
    }

private:
    void need(uint64_t n)
    {
        if (n > mBytes.size() - mAt) throw IoError(mWhat + ": the reading process handed over a cut description");
    }
    const std::vector<unsigned char>& mBytes;
    const std::string& mWhat;
    size_t mAt = 0;
};

std::vector<unsigned char> describe(const Volume& v)
{
    Writer w;
    w.put(v.file);
    w.put(v.gridName);
    w.put(v.worldFromIndex);
    w.put(v.indexFromWorld);
    w.put(v.voxelSize);
    w.put(v.levelSetZero);
    w.put(v.valueOffset);
    w.put(uint64_t(v.sanitized.nan));
    w.put(uint64_t(v.sanitized.infinite));
    w.put(uint64_t(v.sanitized.negative));
    w.put(v.loadTimes.read);
    w.put(v.loadTimes.build);
    w.put(uint64_t(v.notes.size()));
    for (const std::string& n : v.notes) w.put(n);
    return w.bytes;
}

void undescribe(const std::vector<unsigned char>& bytes, Volume& v, const std::string& what)
{
    Reader r(bytes, what);
    r.get(v.file);
    r.get(v.gridName);
    r.get(v.worldFromIndex);
    r.get(v.indexFromWorld);
    r.get(v.voxelSize);
    r.get(v.levelSetZero);
    r.get(v.valueOffset);
    uint64_t nan = 0, inf = 0, neg = 0, notes = 0;
    r.get(nan);
    r.get(inf);
    r.get(neg);
    v.sanitized.nan = size_t(nan);
    v.sanitized.infinite = size_t(inf);
    v.sanitized.negative = size_t(neg);
    r.get(v.loadTimes.read);
    r.get(v.loadTimes.build);
    v.loadTimes.isolated = true;
    r.get(notes);
    if (notes > 1000) throw IoError(what + ": the reading process handed over a bad description");
    v.notes.resize(size_t(notes));
    for (std::string& n : v.notes) r.get(n);
}

// The child's end of the memfd: grows it page by page and maps each tree where the builder writes it.
class MemfdWriter {
public:
    MemfdWriter(int fd, const std::string& path) : mFd(fd), mPath(path), mEnd(pageSize()) { grow(mEnd); }

    TreeBuilder::Allocate allocator()
    {
        return [this](size_t bytes) {
            mAllocs.push_back({mEnd, bytes});
            const size_t at = mEnd;
            mEnd = roundUp(mEnd + bytes);
            grow(mEnd);
            void* p = mmap(nullptr, std::max<size_t>(bytes, 1), PROT_READ | PROT_WRITE, MAP_SHARED, mFd, off_t(at));
            if (p == MAP_FAILED) throw IoError(mPath + ": cannot map shared memory: " + std::strerror(errno));
            TreeBuffer b;
            const size_t len = std::max<size_t>(bytes, 1);
            b.bytes = std::shared_ptr<unsigned char>(static_cast<unsigned char*>(p), [len](unsigned char* q) { munmap(q, len); });
            b.size = bytes;
            return b;  // the memfd's new pages are zero
        };
    }

    void add(const Volume& v)
    {
        if (mDir.count >= kMaxVolumes) throw IoError(mPath + ": too many volumes to hand over");
        std::vector<unsigned char> meta = describe(v);
        if (mDir.count >= mAllocs.size()) throw IoError(mPath + ": a volume to hand over has no tree");
        DirEntry& e = mDir.entry[mDir.count];
        e.treeOffset = mAllocs[mDir.count].first;
        e.treeBytes = mAllocs[mDir.count].second;
        ++mDir.count;
        e.metaOffset = mEnd;
        e.metaBytes = meta.size();
        mEnd = roundUp(mEnd + meta.size());
        grow(mEnd);
        writeAll(meta.data(), meta.size(), e.metaOffset);
    }

    void close()
    {
        mDir.magic = kMagic;
        writeAll(&mDir, sizeof mDir, 0);
    }

private:
    void grow(size_t size)
    {
        if (ftruncate(mFd, off_t(size)) != 0)
            throw IoError(mPath + ": cannot hand over the loaded tree in shared memory: " + std::strerror(errno) +
                          (errno == EFBIG ? " (a file size limit is set: ulimit -f)" : ""));
    }
    void writeAll(const void* p, size_t n, size_t at)
    {
        const auto* c = static_cast<const unsigned char*>(p);
        while (n > 0) {
            ssize_t k = pwrite(mFd, c, n, off_t(at));
            if (k <= 0) throw IoError(mPath + ": cannot write shared memory: " + std::strerror(errno));
            c += k;
            n -= size_t(k);
            at += size_t(k);
        }
    }
    int mFd;
    std::string mPath;
    size_t mEnd;
    std::vector<std::pair<size_t, size_t>> mAllocs;  // each tree's offset and size, in the order built
    Directory mDir{};
};

std::string num(double v)
{
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

} // namespace

int loadFileMain(const std::vector<std::string>& a)
{
    try {
        if (a.size() != 9) throw UsageError("__load-vdb takes 9 arguments");
        const int fd = std::stoi(a[0]);
        const std::string& path = a[2];
        setLibraryWarnings(a[7] == "warn");
        InputOptions o;
        o.voxelSize = std::stod(a[4]);
        o.pointRadius = std::stod(a[5]);
        o.pointDensity = std::stod(a[6]);
        o.keepNegative = a[8] == "signed";
        MemfdWriter out(fd, path);
        if (a[1] == "density") {
            out.add(loadVolumeHere(path, a[3], o, out.allocator()));
        } else {
            for (const Volume& v : loadComponentsHere(path, a[3], out.allocator(), a[1] == "signed-components")) out.add(v);
        }
        out.close();
    } catch (const Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", a.size() > 2 ? a[2].c_str() : "?", e.what());
        return 1;
    }
    return 0;
}

std::vector<Volume> loadInChildProcess(const std::string& exe, HandoffKind kind, const std::string& path,
                                       const std::string& gridName, const InputOptions& o)
{
    int fd = memfd_create("brume-volume", 0);  // no close-on-exec: the child writes into it
    if (fd < 0) throw IoError(path + ": cannot make shared memory: " + std::strerror(errno));
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    runIsolated(exe,
                {"__load-vdb", std::to_string(fd), kind == HandoffKind::Density ? "density" : kind == HandoffKind::Components ? "components" : "signed-components", path, gridName,
                 num(o.voxelSize), num(o.pointRadius), num(o.pointDensity), libraryWarnings() ? "warn" : "quiet",
                 o.keepNegative ? "signed" : "density"},
                path);
    struct stat st{};
    if (fstat(fd, &st) != 0) throw IoError(path + ": cannot read shared memory: " + std::strerror(errno));
    const size_t size = size_t(st.st_size);
    Directory dir{};
    if (size < sizeof dir || pread(fd, &dir, sizeof dir, 0) != ssize_t(sizeof dir) || dir.magic != kMagic ||
        dir.count == 0 || dir.count > kMaxVolumes)
        throw IoError(path + ": the reading process handed over nothing");
    std::vector<Volume> out;
    for (uint32_t i = 0; i < dir.count; ++i) {
        const DirEntry& e = dir.entry[i];
        auto inside = [&](uint64_t off, uint64_t n) { return off <= size && n <= size - off; };
        if (!inside(e.metaOffset, e.metaBytes) || !inside(e.treeOffset, e.treeBytes) || e.treeOffset % pageSize() != 0 ||
            e.metaBytes > (1u << 20))
            throw IoError(path + ": the reading process handed over a bad directory");
        std::vector<unsigned char> meta(size_t(e.metaBytes));
        if (pread(fd, meta.data(), meta.size(), off_t(e.metaOffset)) != ssize_t(meta.size()))
            throw IoError(path + ": cannot read shared memory");
        Volume v;
        undescribe(meta, v, path);
        const size_t len = std::max<size_t>(size_t(e.treeBytes), 1);
        void* p = mmap(nullptr, len, PROT_READ, MAP_SHARED | MAP_POPULATE, fd, off_t(e.treeOffset));
        if (p == MAP_FAILED) throw IoError(path + ": cannot map shared memory: " + std::strerror(errno));
        TreeBuffer b;
        b.bytes = std::shared_ptr<unsigned char>(static_cast<unsigned char*>(p), [len](unsigned char* q) { munmap(q, len); });
        b.size = size_t(e.treeBytes);
        v.tree = DensityTree::fromBuffer(std::move(b), path);
        out.push_back(std::move(v));
    }
    return out;
}

} // namespace brume
