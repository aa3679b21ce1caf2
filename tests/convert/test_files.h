// Small files in the converter's input formats, written from their specifications, for the converter's
// tests (convert_test.cpp) and the bad-input files (tools/make_convert_files.cpp).
#pragma once
#include <nifti/nifti1.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace brume::testfiles {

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


} // namespace brume::testfiles
