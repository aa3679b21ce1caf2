// Raw arrays: --dims X,Y,Z --type u8|u16|i16|u32|f32|f64 [--endian little|big] [--voxel-size S], x fastest.
#include "brume/core/error.h"
#include "dense.h"

#include <cstring>
#include <fstream>

namespace brume {

DenseGrid readRaw(const std::string& path, const int dims[3], const std::string& type, bool bigEndian, double voxelSize)
{
    int bytes = type == "u8" ? 1 : type == "u16" || type == "i16" ? 2 : type == "u32" || type == "f32" ? 4 : type == "f64" ? 8 : 0;
    if (bytes == 0) throw UsageError("convert: --type must be u8, u16, i16, u32, f32 or f64 for a raw array");
    for (int k = 0; k < 3; ++k)
        if (dims[k] <= 0) throw UsageError("convert: a raw array needs --dims X,Y,Z");
    if (!(voxelSize > 0)) voxelSize = 1.0;
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path + ": no such file");
    const uint64_t size = uint64_t(in.tellg()), count = uint64_t(dims[0]) * uint64_t(dims[1]) * uint64_t(dims[2]);
    if (size != count * uint64_t(bytes))
        throw IoError(path + ": " + std::to_string(size) + " bytes, but " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                      std::to_string(dims[2]) + " " + type + " values need " + std::to_string(count * uint64_t(bytes)));
    in.seekg(0);
    std::vector<unsigned char> raw(static_cast<size_t>(size));
    in.read(reinterpret_cast<char*>(raw.data()), std::streamsize(size));
    if (!in) throw IoError(path + ": cannot read");
    DenseGrid g;
    for (int k = 0; k < 3; ++k) g.n[k] = dims[k];
    g.values.resize(size_t(count));
    const bool swap = bigEndian != (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__);
    for (size_t i = 0; i < size_t(count); ++i) {
        unsigned char b[8];
        std::memcpy(b, raw.data() + i * size_t(bytes), size_t(bytes));
        if (swap)
            for (int x = 0; x < bytes / 2; ++x) std::swap(b[x], b[bytes - 1 - x]);
        float v = 0;
        if (type == "u8") v = float(b[0]);
        else if (type == "u16") { uint16_t t; std::memcpy(&t, b, 2); v = float(t); }
        else if (type == "i16") { int16_t t; std::memcpy(&t, b, 2); v = float(t); }
        else if (type == "u32") { uint32_t t; std::memcpy(&t, b, 4); v = float(t); }
        else if (type == "f32") std::memcpy(&v, b, 4);
        else { double t; std::memcpy(&t, b, 8); v = float(t); }
        g.values[i] = v;
    }
    g.worldFromIndex = glm::dmat4(voxelSize);
    g.worldFromIndex[3][3] = 1.0;
    countNonFinite(g);
    return g;
}

} // namespace brume
