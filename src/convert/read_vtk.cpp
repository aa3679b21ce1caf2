// VTK image data, read here: legacy .vtk STRUCTURED_POINTS (ASCII, or binary, which the format makes
// big-endian) and XML .vti ImageData (ascii, base64 binary and appended raw or base64 data, optionally
// zlib-compressed, with Origin, Spacing and Direction). VTK's own readers come with libvtk9-dev, which
// pulls in Java, MySQL, GDAL, HDF5 and ffmpeg development packages; these two layouts are short. Tested
// against files VTK itself writes (tests/convert/vtk_files.py). Placement as VTK's vtkImageData: voxel
// (i, j, k) at Origin + Direction * (Spacing * (i, j, k)), Direction row-major with column a the
// direction of index axis a, (i, j, k) counted in the extent (a legacy EXTENT line, a .vti piece's Extent),
// which need not start at 0; point data sit on the points, cell data at the cells' centres.
#include "brume/core/error.h"
#include "dense.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>

namespace brume {
namespace {

std::vector<unsigned char> readWhole(const std::string& path)
{
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path + ": no such file");
    std::vector<unsigned char> b(size_t(in.tellg()));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(b.data()), std::streamsize(b.size()));
    if (!in) throw IoError(path + ": cannot read");
    return b;
}

bool legacyType(const std::string& t, Scalar& s)
{
    static const std::map<std::string, Scalar> names = {
        {"unsigned_char", Scalar::U8}, {"char", Scalar::I8},   {"unsigned_short", Scalar::U16}, {"short", Scalar::I16},
        {"unsigned_int", Scalar::U32}, {"int", Scalar::I32},   {"unsigned_long", Scalar::U64},  {"long", Scalar::I64},
        {"vtktypeuint64", Scalar::U64}, {"vtktypeint64", Scalar::I64}, {"float", Scalar::F32},   {"double", Scalar::F64}};
    auto it = names.find(t);
    if (it == names.end()) return false;
    s = it->second;
    return true;
}

void checkDims(const std::string& path, const int64_t* n)
{
    for (int k = 0; k < 3; ++k)
        if (n[k] < 1 || n[k] > 65536) throw IoError(path + ": image dimensions out of range");
}

} // namespace

DenseGrid readVtkLegacy(const std::string& path)
{
    std::vector<unsigned char> file = readWhole(path);
    size_t pos = 0;
    auto line = [&]() {
        if (pos >= file.size()) throw IoError(path + ": the legacy VTK header ends early");
        size_t end = pos;
        while (end < file.size() && file[end] != '\n') ++end;
        std::string l(reinterpret_cast<const char*>(file.data() + pos), end - pos);
        pos = std::min(file.size(), end + 1);
        if (!l.empty() && l.back() == '\r') l.pop_back();
        return l;
    };
    // VTK's reader takes keywords as words in any case, so files of version 1.0 (VTK's own example data)
    // may hold blank lines between them: after the title, blank lines are skipped and words compared in
    // upper case.
    auto upper = [](std::string w) {
        for (char& c : w) c = char(std::toupper(static_cast<unsigned char>(c)));
        return w;
    };
    auto nonBlank = [&]() {
        for (;;) {
            std::string l = line();
            if (l.find_first_not_of(" \t") != std::string::npos) return l;
        }
    };
    if (line().rfind("# vtk DataFile", 0) != 0) throw IoError(path + ": not a legacy VTK file (no '# vtk DataFile' line)");
    line();  // title
    std::string encoding;
    std::istringstream(nonBlank()) >> encoding;
    encoding = upper(encoding);
    const bool binary = encoding == "BINARY";
    if (!binary && encoding != "ASCII") throw IoError(path + ": legacy VTK encoding '" + encoding + "', not ASCII or BINARY");
    std::istringstream dataset(nonBlank());
    std::string word, kind;
    dataset >> word >> kind;
    word = upper(word);
    kind = upper(kind);
    if (word != "DATASET" || kind != "STRUCTURED_POINTS")
        throw IoError(path + ": legacy VTK " + kind + " data; brume reads STRUCTURED_POINTS (image data)");
    DenseGrid g;
    double origin[3] = {0, 0, 0}, spacing[3] = {1, 1, 1};
    int64_t points[3] = {0, 0, 0}, start[3] = {0, 0, 0};  // start: the first point's index (EXTENT)
    bool cells = false;
    Scalar type = Scalar::F32;
    for (;;) {
        std::string l = line();
        std::istringstream in(l);
        std::string key;
        if (!(in >> key)) continue;
        key = upper(key);
        if (key == "DIMENSIONS") in >> points[0] >> points[1] >> points[2];
        else if (key == "EXTENT") {  // instead of DIMENSIONS (vtkStructuredPointsWriter's WriteExtent): x0 x1 y0 y1 z0 z1
            int64_t e[6];
            in >> e[0] >> e[1] >> e[2] >> e[3] >> e[4] >> e[5];
            for (int k = 0; k < 3; ++k) {
                start[k] = e[2 * k];
                points[k] = e[2 * k + 1] - e[2 * k] + 1;
            }
        }
        else if (key == "ORIGIN") in >> origin[0] >> origin[1] >> origin[2];
        else if (key == "SPACING" || key == "ASPECT_RATIO") in >> spacing[0] >> spacing[1] >> spacing[2];
        else if (key == "POINT_DATA" || key == "CELL_DATA") cells = key == "CELL_DATA";
        else if (key == "SCALARS") {
            std::string name, t;
            int components = 1;
            in >> name >> t;
            if (!(in >> components)) components = 1;
            if (!legacyType(t, type)) throw IoError(path + ": legacy VTK scalars of type '" + t + "' are not read");
            if (components != 1) throw IoError(path + ": legacy VTK scalars with " + std::to_string(components) + " components; brume reads one");
            const size_t before = pos;
            if (upper(line()).rfind("LOOKUP_TABLE", 0) != 0) pos = before;  // no lookup table line: data follows
            break;
        } else if (key == "VECTORS" || key == "NORMALS" || key == "TENSORS" || key == "FIELD" || key == "COLOR_SCALARS")
            throw IoError(path + ": legacy VTK " + key + " data before any SCALARS; brume reads the first SCALARS array");
        if (in.fail()) throw IoError(path + ": bad legacy VTK line '" + l.substr(0, 60) + "'");
    }
    checkDims(path, points);
    for (int k = 0; k < 3; ++k) {
        g.n[k] = cells ? std::max<int64_t>(1, points[k] - 1) : points[k];
        if (!std::isfinite(origin[k]) || !(spacing[k] > 0) || !std::isfinite(spacing[k]))
            throw IoError(path + ": legacy VTK origin or spacing not finite and positive");
        g.worldFromIndex[k][k] = spacing[k];
        g.worldFromIndex[3][k] = origin[k] + (double(start[k]) + (cells ? 0.5 : 0.0)) * spacing[k];
    }
    const size_t count = size_t(g.n[0] * g.n[1] * g.n[2]);
    const size_t available = file.size() - pos;
    g.values.resize(0);
    if (binary) {
        checkDeclared(path, double(count * scalarBytes(type)), double(available), "binary scalars");
        g.values.resize(count);
        decodeScalars(file.data() + pos, count, type, /*bigEndian=*/true, g.values.data());
    } else {
        checkDeclared(path, 2.0 * double(count), double(available) + 1.0, "ASCII scalars (at least 2 bytes each)");
        g.values.resize(count);
        const char* p = reinterpret_cast<const char*>(file.data() + pos);
        const char* end = reinterpret_cast<const char*>(file.data() + file.size());
        for (size_t i = 0; i < count; ++i) {
            while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
            if (p >= end) throw IoError(path + ": legacy VTK data ends after " + std::to_string(i) + " of " + std::to_string(count) + " values");
            char* next = nullptr;
            std::string token(p, size_t(std::min<ptrdiff_t>(64, end - p)));
            double v = std::strtod(token.c_str(), &next);
            if (next == token.c_str()) throw IoError(path + ": legacy VTK value " + std::to_string(i) + " is not a number");
            g.values[i] = float(v);
            p += next - token.c_str();
        }
    }
    countNonFinite(g);
    return g;
}

// ---------------------------------------------------------------------------------------------------
// XML .vti: a small scan of the elements VTK writes (VTKFile, ImageData, Piece, PointData/CellData,
// DataArray, AppendedData); appended raw data is binary, so no XML parser could read the file whole.

namespace {

struct Tag {
    std::string name;
    std::map<std::string, std::string> attr;
    size_t end = 0;  // just past '>'
    bool selfClosing = false;
};

// The next element start tag at or after `from` named `name` (any name when empty), or false.
bool nextTag(const std::string& path, const std::vector<unsigned char>& f, size_t from, size_t limit, const std::string& name, Tag& tag,
             size_t& at)
{
    const char* s = reinterpret_cast<const char*>(f.data());
    for (size_t i = from; i + 1 < limit; ++i) {
        if (s[i] != '<' || s[i + 1] == '/' || s[i + 1] == '?' || s[i + 1] == '!') continue;
        size_t j = i + 1;
        while (j < limit && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
        std::string n(s + i + 1, j - i - 1);
        if (!name.empty() && n != name) continue;
        tag = Tag{};
        tag.name = n;
        // attributes: key="value" or key='value'
        while (j < limit) {
            while (j < limit && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
            if (j < limit && (s[j] == '>' || s[j] == '/')) break;
            size_t k = j;
            while (k < limit && s[k] != '=' && !std::isspace(static_cast<unsigned char>(s[k])) && s[k] != '>') ++k;
            std::string key(s + j, k - j);
            while (k < limit && s[k] != '=' && s[k] != '>') ++k;
            if (k >= limit || s[k] != '=') throw IoError(path + ": bad XML attribute '" + key + "' in <" + n + ">");
            ++k;
            while (k < limit && std::isspace(static_cast<unsigned char>(s[k]))) ++k;
            if (k >= limit || (s[k] != '"' && s[k] != '\'')) throw IoError(path + ": XML attribute '" + key + "' without quotes");
            char q = s[k];
            size_t e = k + 1;
            while (e < limit && s[e] != q) ++e;
            if (e >= limit) throw IoError(path + ": XML attribute '" + key + "' runs past the header");
            tag.attr[key] = std::string(s + k + 1, e - k - 1);
            j = e + 1;
        }
        if (j >= limit) throw IoError(path + ": the XML element <" + n + "> is not closed");
        tag.selfClosing = s[j] == '/';
        while (j < limit && s[j] != '>') ++j;
        tag.end = j + 1;
        at = i;
        return true;
    }
    return false;
}

std::vector<double> attrNumbers(const std::string& path, const Tag& t, const std::string& key, size_t n, std::vector<double> fallback)
{
    auto it = t.attr.find(key);
    if (it == t.attr.end()) return fallback;
    std::istringstream in(it->second);
    std::vector<double> v;
    double x;
    while (in >> x) v.push_back(x);
    if (v.size() != n) throw IoError(path + ": <" + t.name + "> " + key + " must hold " + std::to_string(n) + " numbers");
    for (double d : v)
        if (!std::isfinite(d)) throw IoError(path + ": <" + t.name + "> " + key + " holds a value that is not finite");
    return v;
}

bool xmlType(const std::string& t, Scalar& s)
{
    static const std::map<std::string, Scalar> names = {
        {"Int8", Scalar::I8},   {"UInt8", Scalar::U8},   {"Int16", Scalar::I16},   {"UInt16", Scalar::U16},
        {"Int32", Scalar::I32}, {"UInt32", Scalar::U32}, {"Int64", Scalar::I64},   {"UInt64", Scalar::U64},
        {"Float32", Scalar::F32}, {"Float64", Scalar::F64}};
    auto it = names.find(t);
    if (it == names.end()) return false;
    s = it->second;
    return true;
}

// An array's bytes: raw, or base64 (RFC 4648, whitespace skipped) decoded as they are read. A base64
// stream ends with its padding; nextStream() drops what is left of one before the next begins.
class ByteSource {
public:
    ByteSource(std::string path, const unsigned char* p, size_t n, bool b64) : mPath(std::move(path)), mP(p), mN(n), mB64(b64) {}

    std::vector<unsigned char> read(size_t n)
    {
        if (!mB64) {
            if (n > mN - mAt) throw IoError(mPath + ": binary data runs past the end of the file");
            std::vector<unsigned char> v(mP + mAt, mP + mAt + n);
            mAt += n;
            return v;
        }
        while (mPending.size() < n) {
            if (!decodeQuad()) throw IoError(mPath + ": base64 data ends early");
        }
        std::vector<unsigned char> v(mPending.begin(), mPending.begin() + std::ptrdiff_t(n));
        mPending.erase(mPending.begin(), mPending.begin() + std::ptrdiff_t(n));
        return v;
    }
    void nextStream()
    {
        if (mB64) mPending.clear();
    }

private:
    static int value(unsigned char c)
    {
        if (c >= 'A' && c <= 'Z') return c - 'A';
        if (c >= 'a' && c <= 'z') return c - 'a' + 26;
        if (c >= '0' && c <= '9') return c - '0' + 52;
        if (c == '+') return 62;
        if (c == '/') return 63;
        return -1;
    }
    bool decodeQuad()
    {
        int q[4], k = 0, pad = 0;
        while (k < 4 && mAt < mN) {
            unsigned char c = mP[mAt++];
            if (std::isspace(c)) continue;
            if (c == '=') {
                q[k++] = 0;
                ++pad;
                continue;
            }
            int v = value(c);
            if (v < 0) throw IoError(mPath + ": bad base64 data");
            q[k++] = v;
        }
        if (k < 4) return false;
        unsigned char b[3] = {static_cast<unsigned char>(q[0] << 2 | q[1] >> 4), static_cast<unsigned char>((q[1] & 15) << 4 | q[2] >> 2),
                              static_cast<unsigned char>((q[2] & 3) << 6 | q[3])};
        for (int i = 0; i < 3 - pad; ++i) mPending.push_back(b[i]);
        return true;
    }

    std::string mPath;
    const unsigned char* mP;
    size_t mN, mAt = 0;
    bool mB64;
    std::vector<unsigned char> mPending;
};

} // namespace

DenseGrid readVtkXml(const std::string& path)
{
    std::vector<unsigned char> f = readWhole(path);
    // The header ends where appended data begins (or at the end).
    const std::string text(reinterpret_cast<const char*>(f.data()), std::min<size_t>(f.size(), 1 << 26));
    size_t appendedAt = text.find("<AppendedData");
    const size_t headerEnd = appendedAt == std::string::npos ? f.size() : appendedAt;
    Tag vtk, image, piece, array;
    size_t at = 0;
    if (!nextTag(path, f, 0, headerEnd, "VTKFile", vtk, at)) throw IoError(path + ": not a VTK XML file (no <VTKFile>)");
    if (vtk.attr["type"] != "ImageData") throw IoError(path + ": a VTK XML " + vtk.attr["type"] + " file; brume reads ImageData (.vti)");
    const bool big = vtk.attr["byte_order"] == "BigEndian";
    const bool header64 = vtk.attr["header_type"] == "UInt64";
    const std::string compressor = vtk.attr.count("compressor") ? vtk.attr["compressor"] : "";
    if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
        throw IoError(path + ": VTK XML data compressed with " + compressor + "; brume reads uncompressed and zlib data");
    if (!nextTag(path, f, vtk.end, headerEnd, "ImageData", image, at)) throw IoError(path + ": no <ImageData> element");
    std::vector<double> whole = attrNumbers(path, image, "WholeExtent", 6, {});
    if (whole.empty()) throw IoError(path + ": <ImageData> without WholeExtent");
    std::vector<double> origin = attrNumbers(path, image, "Origin", 3, {0, 0, 0}), spacing = attrNumbers(path, image, "Spacing", 3, {1, 1, 1});
    std::vector<double> dir = attrNumbers(path, image, "Direction", 9, {1, 0, 0, 0, 1, 0, 0, 0, 1});
    for (double s : spacing)
        if (!(s > 0)) throw IoError(path + ": <ImageData> Spacing must be positive");
    // The first piece's first point or cell array that names a scalar (NumberOfComponents 1).
    if (!nextTag(path, f, image.end, headerEnd, "Piece", piece, at)) throw IoError(path + ": no <Piece> element");
    std::vector<double> extent = attrNumbers(path, piece, "Extent", 6, {});
    size_t search = piece.end;
    Tag data;
    bool cells = false;
    for (;;) {
        if (!nextTag(path, f, search, headerEnd, "", data, at)) throw IoError(path + ": no scalar DataArray in the first <Piece>");
        search = data.end;
        if (data.name == "Piece") {
            throw IoError(path + ": the image is split over several pieces; brume reads single-piece .vti files");
        }
        if (data.name == "PointData" || data.name == "CellData") cells = data.name == "CellData";
        if (data.name != "DataArray") continue;
        int components = data.attr.count("NumberOfComponents") ? std::atoi(data.attr["NumberOfComponents"].c_str()) : 1;
        if (components == 1) break;
    }
    Scalar type;
    if (!xmlType(data.attr["type"], type)) throw IoError(path + ": DataArray of type '" + data.attr["type"] + "' is not a scalar brume reads");
    DenseGrid g;
    int64_t points[3];
    for (int k = 0; k < 3; ++k) points[k] = int64_t(extent[size_t(2 * k + 1)] - extent[size_t(2 * k)]) + 1;
    checkDims(path, points);
    for (int a = 0; a < 3; ++a) {
        g.n[a] = cells ? std::max<int64_t>(1, points[a] - 1) : points[a];
        for (int r = 0; r < 3; ++r) g.worldFromIndex[a][r] = dir[size_t(3 * r + a)] * spacing[size_t(a)];
    }
    // Index (0, 0, 0) of the array is the piece's first point (or cell centre) of the extent.
    glm::dvec3 first(extent[0] + (cells ? 0.5 : 0.0), extent[2] + (cells ? 0.5 : 0.0), extent[4] + (cells ? 0.5 : 0.0));
    glm::dvec3 o = glm::dvec3(origin[0], origin[1], origin[2]) + glm::dmat3(g.worldFromIndex) * first;
    g.worldFromIndex[3] = glm::dvec4(o, 1.0);
    const size_t count = size_t(g.n[0] * g.n[1] * g.n[2]), bytes = count * scalarBytes(type);
    const std::string format = data.attr["format"];
    g.values.resize(count);
    // Binary arrays: [header][data]. Without compression the header is one size; with zlib it is the
    // block count, the block size, the last block's size and each block's compressed size.
    auto headerWord = [&](const unsigned char* p) {
        if (header64) {
            uint64_t v;
            std::memcpy(&v, p, 8);
            if (big) v = __builtin_bswap64(v);
            return v;
        }
        uint32_t v;
        std::memcpy(&v, p, 4);
        if (big) v = __builtin_bswap32(v);
        return uint64_t(v);
    };
    const size_t word = header64 ? 8 : 4;
    // Binary arrays: [header][data]. Without compression the header is the data's size; with zlib it is
    // the block count, the block size, the last block's size and each block's compressed size. In base64,
    // VTK encodes header and data as one stream when uncompressed, and as two streams (header, blocks)
    // when compressed.
    auto decodeBinary = [&](ByteSource& in) {
        std::vector<unsigned char> payload;
        if (compressor.empty()) {
            uint64_t n = headerWord(in.read(word).data());
            if (n != bytes) throw IoError(path + ": DataArray holds " + std::to_string(n) + " bytes, the extent needs " + std::to_string(bytes));
            payload = in.read(bytes);
        } else {
            std::vector<unsigned char> h = in.read(3 * word);
            uint64_t blocks = headerWord(h.data()), blockSize = headerWord(h.data() + word), last = headerWord(h.data() + 2 * word);
            uint64_t total = blocks == 0 ? 0 : (blocks - 1) * blockSize + (last ? last : blockSize);
            if (blocks > (1u << 24) || total != bytes)
                throw IoError(path + ": compressed DataArray of " + std::to_string(total) + " bytes, the extent needs " + std::to_string(bytes));
            std::vector<unsigned char> sizes = in.read(size_t(blocks) * word);
            std::vector<uint64_t> csize(blocks);
            uint64_t sum = 0;
            for (uint64_t b = 0; b < blocks; ++b) sum += csize[b] = headerWord(sizes.data() + b * word);
            checkDeclared(path, double(bytes), 1100.0 * double(sum) + 64.0, "compressed voxel data");
            in.nextStream();
            std::vector<unsigned char> stream = in.read(size_t(sum));
            payload.reserve(bytes);
            uint64_t off = 0;
            for (uint64_t b = 0; b < blocks; ++b) {
                uint64_t out = b + 1 == blocks && last ? last : blockSize;
                std::vector<unsigned char> part = inflateZlib(path, stream.data() + off, size_t(csize[b]), size_t(out));
                payload.insert(payload.end(), part.begin(), part.end());
                off += csize[b];
            }
        }
        decodeScalars(payload.data(), count, type, big, g.values.data());
    };
    if (format == "appended") {
        if (appendedAt == std::string::npos) throw IoError(path + ": DataArray format appended but no <AppendedData>");
        Tag app;
        nextTag(path, f, appendedAt, f.size(), "AppendedData", app, at);
        size_t base = app.end;
        while (base < f.size() && f[base] != '_') ++base;
        ++base;  // the data start just after '_'
        const uint64_t offset = uint64_t(std::strtoull(data.attr["offset"].c_str(), nullptr, 10));
        const bool b64 = app.attr["encoding"] == "base64";
        if (!b64 && app.attr["encoding"] != "raw") throw IoError(path + ": <AppendedData> encoding '" + app.attr["encoding"] + "'");
        if (base + offset > f.size()) throw IoError(path + ": DataArray offset " + std::to_string(offset) + " lies past the end of the file");
        ByteSource in{path, f.data() + base + offset, size_t(f.size() - base - offset), b64};
        decodeBinary(in);
    } else if (format == "binary") {
        size_t close = text.find("</DataArray>", data.end);
        if (close == std::string::npos) throw IoError(path + ": DataArray is not closed");
        checkDeclared(path, compressor.empty() ? double(bytes) : 0.0, double(close - data.end) * 0.75 + 8.0, "base64 voxel data");
        ByteSource in{path, f.data() + data.end, close - data.end, true};
        decodeBinary(in);
    } else if (format == "ascii") {
        size_t close = text.find("</DataArray>", data.end);
        if (close == std::string::npos) throw IoError(path + ": DataArray is not closed");
        checkDeclared(path, 2.0 * double(count), double(close - data.end) + 1.0, "ASCII values (at least 2 bytes each)");
        std::istringstream in(text.substr(data.end, close - data.end));
        for (size_t i = 0; i < count; ++i) {
            double v;
            if (!(in >> v)) throw IoError(path + ": DataArray ends after " + std::to_string(i) + " of " + std::to_string(count) + " values");
            g.values[i] = float(v);
        }
    } else {
        throw IoError(path + ": DataArray format '" + format + "' is not read");
    }
    countNonFinite(g);
    return g;
}

} // namespace brume
