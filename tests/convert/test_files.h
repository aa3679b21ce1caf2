// Small files in the converter's input formats, written from their specifications, for the converter's
// tests (convert_test.cpp) and the bad-input files (tools/make_convert_files.cpp).
#pragma once
#include <nifti/nifti1.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace brume::testfiles {

// A temporary folder, removed with everything in it when the test ends.
struct TempDir {
    std::string path;
    TempDir()
    {
        char t[] = "/tmp/brume-test-XXXXXX";
        path = mkdtemp(t);
    }
    ~TempDir() { std::string c = "rm -rf '" + path + "'"; (void)!std::system(c.c_str()); }
    std::string operator/(const std::string& f) const { return path + "/" + f; }
};

// A 4 x 3 x 5 test pattern, x fastest: value 1 + i + 10 j + 100 k (never 0, so every voxel is active).
constexpr int NX = 4, NY = 3, NZ = 5;
inline float pattern(int i, int j, int k) { return float(1 + i + 10 * j + 100 * k); }

inline void writeBytes(const std::string& path, const void* data, size_t n)
{
    std::ofstream out(path, std::ios::binary);
    out.write(static_cast<const char*>(data), std::streamsize(n));
}

inline std::vector<float> patternData()
{
    std::vector<float> d;
    for (int k = 0; k < NZ; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i) d.push_back(pattern(i, j, k));
    return d;
}

inline nifti_1_header niftiHeader(short datatype, short bitpix)
{
    nifti_1_header h;
    std::memset(&h, 0, sizeof h);
    h.sizeof_hdr = 348;
    h.dim[0] = 3;
    h.dim[1] = NX;
    h.dim[2] = NY;
    h.dim[3] = NZ;
    h.dim[4] = h.dim[5] = h.dim[6] = h.dim[7] = 1;
    h.datatype = datatype;
    h.bitpix = bitpix;
    h.pixdim[0] = 1;
    h.pixdim[1] = 0.7f;
    h.pixdim[2] = 1.3f;
    h.pixdim[3] = 2.1f;
    h.vox_offset = 352;
    std::memcpy(h.magic, "n+1\0", 4);
    return h;
}

// A single-file .nii: the header (nifti_1_header or nifti_2_header), an empty extension flag, the data.
template <class Header> void writeNifti(const std::string& path, const Header& h, const void* data, size_t bytes)
{
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);
    char ext[4] = {0, 0, 0, 0};
    out.write(ext, 4);
    out.write(static_cast<const char*>(data), std::streamsize(bytes));
}

inline std::vector<unsigned char> mrcHeader(int mode, const int n[3], const int start[3], const int axes[3], const float cell[6],
                                     const float origin[3])
{
    std::vector<unsigned char> h(1024, 0);
    auto i32 = [&](int w, int32_t v) { std::memcpy(&h[size_t(4 * (w - 1))], &v, 4); };
    auto f32 = [&](int w, float v) { std::memcpy(&h[size_t(4 * (w - 1))], &v, 4); };
    for (int k = 0; k < 3; ++k) {
        i32(1 + k, n[k]);
        i32(5 + k, start[k]);
        i32(17 + k, axes[k]);
        f32(50 + k, origin[k]);
    }
    i32(4, mode);
    // Sampling intervals along x, y, z: the extents of the axes that columns, rows, sections run along.
    int m[3];
    for (int k = 0; k < 3; ++k) m[axes[k] - 1] = n[k];
    for (int k = 0; k < 3; ++k) i32(8 + k, m[k]);
    for (int k = 0; k < 6; ++k) f32(11 + k, cell[k]);
    std::memcpy(&h[208], "MAP ", 4);
    h[212] = 0x44;
    h[213] = 0x44;
    return h;
}

// A triangle mesh, and writers for it.
struct Mesh {
    std::vector<std::array<float, 3>> v;
    std::vector<std::array<int, 3>> t;
};

// The cube [x0, x0 + side]^3, outward-facing triangles.
inline Mesh cubeMesh(float x0, float side)
{
    Mesh m;
    for (int c = 0; c < 8; ++c)
        m.v.push_back({x0 + side * float(c & 1), x0 + side * float((c >> 1) & 1), x0 + side * float((c >> 2) & 1)});
    m.t = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    return m;
}

// An icosphere: the icosahedron with each triangle split in four `levels` times, vertices pushed out to
// the sphere of radius r around c; closed, outward-facing.
inline Mesh icosphere(int levels, float r, std::array<float, 3> c = {0, 0, 0})
{
    const float g = 1.6180339887f;
    std::vector<std::array<double, 3>> v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                                            {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    std::vector<std::array<int, 3>> t = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                         {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                         {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    auto unit = [](std::array<double, 3> p) {
        double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        return std::array<double, 3>{p[0] / n, p[1] / n, p[2] / n};
    };
    for (auto& p : v) p = unit(p);
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<int, int>, int> mid;
        auto midpoint = [&](int a, int b) {
            auto key = std::make_pair(std::min(a, b), std::max(a, b));
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            v.push_back(unit({v[a][0] + v[b][0], v[a][1] + v[b][1], v[a][2] + v[b][2]}));
            return mid[key] = int(v.size()) - 1;
        };
        std::vector<std::array<int, 3>> next;
        for (auto& f : t) {
            int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), d = midpoint(f[2], f[0]);
            next.push_back({f[0], a, d});
            next.push_back({f[1], b, a});
            next.push_back({f[2], d, b});
            next.push_back({a, b, d});
        }
        t = next;
    }
    Mesh m;
    for (auto& p : v) m.v.push_back({float(c[0] + r * p[0]), float(c[1] + r * p[1]), float(c[2] + r * p[2])});
    m.t = t;
    return m;
}

// STL as real exporters write it: each triangle's three corners stored again, with the face's normal.
inline void writeStl(const std::string& path, const Mesh& m, bool binary)
{
    auto normal = [&](const std::array<int, 3>& f) {
        const auto &a = m.v[size_t(f[0])], &b = m.v[size_t(f[1])], &c = m.v[size_t(f[2])];
        float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        std::array<float, 3> n = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (float& x : n) x /= len;
        return n;
    };
    std::ofstream out(path, std::ios::binary);
    if (binary) {
        char header[80] = "binary STL written by brume's tests";
        out.write(header, 80);
        uint32_t n = uint32_t(m.t.size());
        out.write(reinterpret_cast<const char*>(&n), 4);
        for (const auto& f : m.t) {
            auto nv = normal(f);
            out.write(reinterpret_cast<const char*>(nv.data()), 12);
            for (int k = 0; k < 3; ++k) out.write(reinterpret_cast<const char*>(m.v[size_t(f[k])].data()), 12);
            uint16_t attr = 0;
            out.write(reinterpret_cast<const char*>(&attr), 2);
        }
        return;
    }
    out << "solid test\n";
    out.precision(9);
    for (const auto& f : m.t) {
        auto nv = normal(f);
        out << " facet normal " << nv[0] << " " << nv[1] << " " << nv[2] << "\n  outer loop\n";
        for (int k = 0; k < 3; ++k) {
            const auto& p = m.v[size_t(f[k])];
            out << "   vertex " << p[0] << " " << p[1] << " " << p[2] << "\n";
        }
        out << "  endloop\n endfacet\n";
    }
    out << "endsolid test\n";
}

} // namespace brume::testfiles
