// MRC / CCP4 density maps, read here: the format is one 1024-byte header of fixed 4-byte words (MRC2014,
// https://www.ccpem.ac.uk/mrc_format/mrc2014.php) and Debian's only C library for it (libccp4's cmaplib)
// comes with the CCP4 suite's environment; a short reader of the fixed fields is simpler than that glue.
#include "brume/core/error.h"
#include "dense.h"

#include <cmath>
#include <cstring>
#include <fstream>

namespace brume {
namespace {

uint32_t swap32(uint32_t v) { return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24); }

float halfToFloat(uint16_t h)
{
    uint32_t s = (h >> 15) & 1u, e = (h >> 10) & 31u, m = h & 1023u;
    float v = e == 0 ? std::ldexp(float(m), -24) : e == 31 ? (m ? NAN : INFINITY) : std::ldexp(float(m | 1024u), int(e) - 25);
    return s ? -v : v;
}

} // namespace

DenseGrid readMrc(const std::string& path)
{
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path + ": no such file");
    const uint64_t size = uint64_t(in.tellg());
    if (size < 1024) throw IoError(path + ": " + std::to_string(size) + " bytes: shorter than an MRC header (1024 bytes)");
    in.seekg(0);
    unsigned char h[1024];
    in.read(reinterpret_cast<char*>(h), 1024);
    // Byte order: the machine stamp (word 54) says 0x44 0x4? for little endian, 0x11 0x11 for big.
    bool big = h[212] == 0x11 && h[213] == 0x11;
    auto word = [&](int w) {
        uint32_t v;
        std::memcpy(&v, h + 4 * (w - 1), 4);
        return big ? swap32(v) : v;
    };
    auto i32 = [&](int w) { return int32_t(word(w)); };
    auto f32 = [&](int w) { uint32_t v = word(w); float f; std::memcpy(&f, &v, 4); return double(f); };
    const int64_t nc = i32(1), nr = i32(2), ns = i32(3);
    const int mode = i32(4);
    const bool stamped = std::memcmp(h + 208, "MAP ", 4) == 0;
    int bytes = mode == 0 ? 1 : mode == 1 || mode == 6 || mode == 12 ? 2 : mode == 2 ? 4 : 0;
    if (!stamped && (bytes == 0 || nc <= 0 || nr <= 0 || ns <= 0)) throw IoError(path + ": not an MRC or CCP4 map (no 'MAP ' stamp)");
    if (bytes == 0) throw IoError(path + ": MRC mode " + std::to_string(mode) + " is not a real scalar map (modes 0, 1, 2, 6, 12)");
    if (nc <= 0 || nr <= 0 || ns <= 0 || nc > 65536 || nr > 65536 || ns > 65536)
        throw IoError(path + ": dimensions " + std::to_string(nc) + " x " + std::to_string(nr) + " x " + std::to_string(ns) + " are out of range");
    const int64_t ext = i32(24);
    const uint64_t count = uint64_t(nc * nr * ns), need = 1024 + uint64_t(std::max<int64_t>(ext, 0)) + count * uint64_t(bytes);
    if (ext < 0 || need > size)
        throw IoError(path + ": the header describes " + std::to_string(need) + " bytes but the file has " + std::to_string(size) + " (truncated?)");
    int axis[3] = {i32(17) - 1, i32(18) - 1, i32(19) - 1};  // which of x, y, z columns, rows and sections run along
    if (axis[0] == -1 && axis[1] == -1 && axis[2] == -1) axis[0] = 0, axis[1] = 1, axis[2] = 2;
    bool perm = axis[0] >= 0 && axis[0] < 3 && axis[1] >= 0 && axis[1] < 3 && axis[2] >= 0 && axis[2] < 3 &&
                axis[0] != axis[1] && axis[1] != axis[2] && axis[0] != axis[2];
    if (!perm) throw IoError(path + ": MAPC/MAPR/MAPS are not a permutation of 1, 2, 3");
    const int64_t m[3] = {i32(8), i32(9), i32(10)};
    const double cell[3] = {f32(11), f32(12), f32(13)};
    // Right angles exactly (cos(pi / 2) is 6e-17 in double): an orthogonal cell gives a scale and
    // translation, not an affine map with rounding-level skew.
    auto cosDeg = [](double d) { return d == 90.0 ? 0.0 : std::cos(d * M_PI / 180.0); };
    auto sinDeg = [](double d) { return d == 90.0 ? 1.0 : std::sin(d * M_PI / 180.0); };
    for (int k = 0; k < 3; ++k)
        if (m[k] <= 0 || !(cell[k] > 0) || !std::isfinite(cell[k]))
            throw IoError(path + ": cell size " + std::to_string(cell[k]) + " over " + std::to_string(m[k]) + " intervals is no voxel size");
    // The cell's axes a, b, c in Cartesian Angstrom (a along x, b in the xy plane), divided into voxels.
    double ca = cosDeg(f32(14)), cb = cosDeg(f32(15)), cg = cosDeg(f32(16)), sg = sinDeg(f32(16));
    if (!(sg > 1e-6)) throw IoError(path + ": cell angle gamma " + std::to_string(f32(16)) + " is degenerate");
    double cy = (ca - cb * cg) / sg, cz2 = 1.0 - cb * cb - cy * cy;
    if (!(cz2 > 1e-12)) throw IoError(path + ": the cell angles are degenerate");
    glm::dvec3 step[3] = {glm::dvec3(cell[0], 0, 0) / double(m[0]), glm::dvec3(cell[1] * cg, cell[1] * sg, 0) / double(m[1]),
                          glm::dvec3(cell[2] * cb, cell[2] * cy, cell[2] * std::sqrt(cz2)) / double(m[2])};
    // Index (i, j, k) = (column, row, section). The map's corner is the MRC2014 origin (words 50-52) where
    // it is set, else the CCP4 start indices (words 5-7, in voxels along the columns, rows, sections).
    glm::dvec3 origin(f32(50), f32(51), f32(52));
    const int64_t start[3] = {i32(5), i32(6), i32(7)};
    if (!(origin.x == 0 && origin.y == 0 && origin.z == 0) && !stamped) origin = glm::dvec3(0.0);
    DenseGrid g;
    g.n[0] = nc;
    g.n[1] = nr;
    g.n[2] = ns;
    glm::dvec3 corner = origin;
    if (origin == glm::dvec3(0.0))
        for (int k = 0; k < 3; ++k) corner += double(start[k]) * step[axis[k]];
    for (int k = 0; k < 3; ++k) g.worldFromIndex[k] = glm::dvec4(step[axis[k]], 0.0);
    g.worldFromIndex[3] = glm::dvec4(corner, 1.0);

    std::vector<unsigned char> raw(count * size_t(bytes));
    in.seekg(std::streamoff(1024 + ext));
    in.read(reinterpret_cast<char*>(raw.data()), std::streamsize(raw.size()));
    if (!in) throw IoError(path + ": cannot read the map's data");
    g.values.resize(count);
    for (size_t i = 0; i < count; ++i) {
        const unsigned char* p = raw.data() + i * size_t(bytes);
        if (bytes == 1) { g.values[i] = float(int8_t(p[0])); continue; }
        if (bytes == 2) {
            uint16_t v = big ? uint16_t(p[0] << 8 | p[1]) : uint16_t(p[1] << 8 | p[0]);
            g.values[i] = mode == 1 ? float(int16_t(v)) : mode == 6 ? float(v) : halfToFloat(v);
            continue;
        }
        uint32_t v;
        std::memcpy(&v, p, 4);
        if (big) v = swap32(v);
        std::memcpy(&g.values[i], &v, 4);
    }
    countNonFinite(g);
    return g;
}

} // namespace brume
