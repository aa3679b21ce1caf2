// Raw arrays: --dims X,Y,Z --type T [--endian little|big] [--header-bytes N] [--voxel-size S | --spacing
// SX,SY,SZ] [--origin X,Y,Z], x fastest: any header-plus-array file read by hand with its placement.
#include "brume/core/error.h"
#include "dense.h"

#include <fstream>

namespace brume {

namespace {

bool scalarNamed(const std::string& t, Scalar& s)
{
    static const std::pair<const char*, Scalar> names[] = {{"u8", Scalar::U8},   {"i8", Scalar::I8},   {"u16", Scalar::U16},
                                                           {"i16", Scalar::I16}, {"u32", Scalar::U32}, {"i32", Scalar::I32},
                                                           {"u64", Scalar::U64}, {"i64", Scalar::I64}, {"f32", Scalar::F32},
                                                           {"f64", Scalar::F64}};
    for (const auto& [name, scalar] : names)
        if (t == name) {
            s = scalar;
            return true;
        }
    return false;
}

} // namespace

DenseGrid readRaw(const std::string& path, const InputOptions& o)
{
    Scalar type;
    if (!scalarNamed(o.type, type)) throw UsageError("--type must be u8, i8, u16, i16, u32, i32, u64, i64, f32 or f64 for a raw array");
    for (int k = 0; k < 3; ++k)
        if (o.dims[k] <= 0) throw UsageError("a raw array needs --dims X,Y,Z");
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path + ": no such file");
    const uint64_t size = uint64_t(in.tellg()), count = uint64_t(o.dims[0]) * uint64_t(o.dims[1]) * uint64_t(o.dims[2]);
    const uint64_t bytes = count * scalarBytes(type), skip = o.headerBytes;
    if (skip > size || size - skip != bytes)
        throw IoError(path + ": " + std::to_string(size) + " bytes" + (skip ? " (" + std::to_string(skip) + " of them header)" : "") +
                      ", but " + std::to_string(o.dims[0]) + "x" + std::to_string(o.dims[1]) + "x" + std::to_string(o.dims[2]) + " " +
                      o.type + " values need " + std::to_string(bytes));
    in.seekg(std::streamoff(skip));
    std::vector<unsigned char> raw(static_cast<size_t>(bytes));
    in.read(reinterpret_cast<char*>(raw.data()), std::streamsize(bytes));
    if (!in) throw IoError(path + ": cannot read");
    DenseGrid g;
    for (int k = 0; k < 3; ++k) g.n[k] = o.dims[k];
    g.values.resize(size_t(count));
    decodeScalars(raw.data(), size_t(count), type, o.bigEndian, g.values.data());
    const double uniform = o.voxelSize > 0 ? o.voxelSize : 1.0;
    for (int k = 0; k < 3; ++k) g.worldFromIndex[k][k] = o.spacing[k] > 0 ? o.spacing[k] : uniform;
    if (o.hasOrigin) g.worldFromIndex[3] = glm::dvec4(o.origin[0], o.origin[1], o.origin[2], 1.0);
    countNonFinite(g);
    return g;
}

} // namespace brume
