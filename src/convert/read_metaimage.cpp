// MetaImage (.mhd with a detached .raw/.zraw, .mha with the data attached), read here: the format is a
// text header of "Key = Value" lines (https://itk.org/Wiki/ITK/MetaIO/Documentation) and ITK's reader
// comes with ITK, a dependency far larger than this reader. Placement follows ITK, the format's owner:
// voxel (i, j, k)'s centre at Offset + sum over axes a of TransformMatrix row a * ElementSpacing[a] *
// index[a] (ITK's MetaImageIO takes row a of the matrix as the direction of index axis a).
#include "brume/core/error.h"
#include "dense.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>

namespace brume {
namespace {

std::string trim(const std::string& s)
{
    size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

std::vector<double> numbersIn(const std::string& path, const std::string& key, const std::string& text, size_t n)
{
    std::istringstream in(text);
    std::vector<double> v;
    double x;
    while (in >> x) v.push_back(x);
    if (v.size() != n || !in.eof())
        throw IoError(path + ": MetaImage " + key + " must hold " + std::to_string(n) + " numbers, got '" + text + "'");
    for (double d : v)
        if (!std::isfinite(d)) throw IoError(path + ": MetaImage " + key + " holds a value that is not finite");
    return v;
}

bool isTrue(const std::string& v) { return v == "True" || v == "true" || v == "TRUE" || v == "1"; }

std::string folderOf(const std::string& path)
{
    size_t slash = path.rfind('/');
    return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

} // namespace

DenseGrid readMetaImage(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path + ": no such file");
    std::map<std::string, std::string> h;
    std::string line;
    uint64_t dataStart = 0;
    // Keys up to ElementDataFile, which is always the last.
    for (int lines = 0; std::getline(in, line); ++lines) {
        if (lines > 1000) throw IoError(path + ": not a MetaImage header (no ElementDataFile in its first 1000 lines)");
        size_t eq = line.find('=');
        if (eq == std::string::npos) {
            if (trim(line).empty()) continue;
            throw IoError(path + ": not a MetaImage header line: '" + line.substr(0, 60) + "'");
        }
        std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
        h[key] = value;
        if (key == "ElementDataFile") {
            dataStart = uint64_t(in.tellg());
            break;
        }
    }
    if (!h.count("ElementDataFile")) throw IoError(path + ": MetaImage header without ElementDataFile");
    if (h.count("ObjectType") && h["ObjectType"] != "Image") throw IoError(path + ": MetaImage ObjectType " + h["ObjectType"] + ", not Image");
    if (!h.count("NDims") || h["NDims"] != "3") throw IoError(path + ": MetaImage NDims " + (h.count("NDims") ? h["NDims"] : "missing") + "; brume reads 3-D images");
    if (h.count("ElementNumberOfChannels") && h["ElementNumberOfChannels"] != "1")
        throw IoError(path + ": MetaImage with " + h["ElementNumberOfChannels"] + " channels per voxel; brume reads one");
    if (!h.count("DimSize")) throw IoError(path + ": MetaImage without DimSize");
    std::vector<double> dims = numbersIn(path, "DimSize", h["DimSize"], 3);
    DenseGrid g;
    for (int k = 0; k < 3; ++k) {
        if (!(dims[size_t(k)] >= 1 && dims[size_t(k)] <= 65536 && dims[size_t(k)] == std::floor(dims[size_t(k)])))
            throw IoError(path + ": MetaImage DimSize " + h["DimSize"] + " out of range");
        g.n[k] = int64_t(dims[size_t(k)]);
    }
    static const std::map<std::string, Scalar> types = {
        {"MET_UCHAR", Scalar::U8},      {"MET_CHAR", Scalar::I8},        {"MET_USHORT", Scalar::U16}, {"MET_SHORT", Scalar::I16},
        {"MET_UINT", Scalar::U32},      {"MET_INT", Scalar::I32},        {"MET_ULONG", Scalar::U32},  {"MET_LONG", Scalar::I32},
        {"MET_ULONG_LONG", Scalar::U64}, {"MET_LONG_LONG", Scalar::I64}, {"MET_FLOAT", Scalar::F32},  {"MET_DOUBLE", Scalar::F64}};
    auto type = types.find(h.count("ElementType") ? h["ElementType"] : "");
    if (type == types.end()) throw IoError(path + ": MetaImage ElementType '" + h["ElementType"] + "' is not a scalar brume reads");
    const bool big = isTrue(h.count("BinaryDataByteOrderMSB") ? h["BinaryDataByteOrderMSB"] : h["ElementByteOrderMSB"]);
    const bool compressed = h.count("CompressedData") && isTrue(h["CompressedData"]);
    if (h.count("BinaryData") && !isTrue(h["BinaryData"])) throw IoError(path + ": MetaImage text data (BinaryData False) is not read");
    // Placement: spacing (ElementSpacing, else ElementSize), Offset (or Position, Origin), TransformMatrix
    // (or Rotation, Orientation), row-major, row a the direction of axis a.
    std::vector<double> spacing{1, 1, 1}, offset{0, 0, 0}, m{1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (const char* k : {"ElementSize", "ElementSpacing"})
        if (h.count(k)) spacing = numbersIn(path, k, h[k], 3);
    for (const char* k : {"Origin", "Position", "Offset"})
        if (h.count(k)) offset = numbersIn(path, k, h[k], 3);
    for (const char* k : {"Orientation", "Rotation", "TransformMatrix"})
        if (h.count(k)) m = numbersIn(path, k, h[k], 9);
    for (int a = 0; a < 3; ++a) {
        for (int r = 0; r < 3; ++r) g.worldFromIndex[a][r] = m[size_t(3 * a + r)] * spacing[size_t(a)];
        g.worldFromIndex[3][a] = offset[size_t(a)];
    }
    if (h.count("AnatomicalOrientation")) g.about.push_back("  anatomical orientation " + h["AnatomicalOrientation"] + " (as the header says)");
    // MetaImage is ITK's format, whose physical space is LPS (as 3D Slicer reads it): as RAS (dense.h).
    const bool lps[3] = {true, true, false};
    toRas(g, lps, "ITK physical space (LPS)");
    // The data: attached (LOCAL), or one detached file.
    const size_t count = size_t(g.n[0] * g.n[1] * g.n[2]), bytes = count * scalarBytes(type->second);
    std::string file = h["ElementDataFile"];
    if (file == "LIST" || file.find('%') != std::string::npos)
        throw IoError(path + ": MetaImage data split over several files (ElementDataFile " + file + ") is not read");
    std::string dataPath = path;
    if (file != "LOCAL") dataPath = file[0] == '/' ? file : folderOf(path) + file;
    struct stat st{};
    if (stat(dataPath.c_str(), &st) != 0) throw IoError(path + ": its data file " + dataPath + " does not exist");
    uint64_t start = file == "LOCAL" ? dataStart : 0;
    if (h.count("HeaderSize")) {
        long long hs = std::atoll(h["HeaderSize"].c_str());
        start = hs >= 0 ? start + uint64_t(hs) : uint64_t(st.st_size) - std::min<uint64_t>(uint64_t(st.st_size), bytes);  // -1: at the end
    }
    const uint64_t available = uint64_t(st.st_size) > start ? uint64_t(st.st_size) - start : 0;
    checkDeclared(path, double(bytes), compressed ? 1100.0 * double(available) + 64.0 : double(available), "voxel data");
    std::ifstream data(dataPath, std::ios::binary);
    data.seekg(std::streamoff(start));
    std::vector<unsigned char> raw(size_t(compressed ? available : bytes));
    data.read(reinterpret_cast<char*>(raw.data()), std::streamsize(raw.size()));
    if (!data) throw IoError(path + ": cannot read its voxel data from " + dataPath);
    if (compressed) raw = inflateZlib(path, raw.data(), raw.size(), bytes);
    g.values.resize(count);
    decodeScalars(raw.data(), count, type->second, big, g.values.data());
    countNonFinite(g);
    return g;
}

} // namespace brume
