// What the dense readers share: element decoding, the declared-size guard, zlib.
#include "brume/core/error.h"
#include "dense.h"

#include <zlib.h>

#include <cstring>

namespace brume {

size_t scalarBytes(Scalar t)
{
    switch (t) {
    case Scalar::U8: case Scalar::I8: return 1;
    case Scalar::U16: case Scalar::I16: return 2;
    case Scalar::U32: case Scalar::I32: case Scalar::F32: return 4;
    case Scalar::U64: case Scalar::I64: case Scalar::F64: return 8;
    }
    return 0;
}

namespace {

template <class T> float as(const unsigned char* b)
{
    T v;
    std::memcpy(&v, b, sizeof v);
    return float(v);
}

} // namespace

void decodeScalars(const unsigned char* src, size_t n, Scalar t, bool bigEndian, float* out)
{
    const size_t bytes = scalarBytes(t);
    const bool swap = bigEndian != (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__);
    unsigned char b[8];
    for (size_t i = 0; i < n; ++i) {
        std::memcpy(b, src + i * bytes, bytes);
        if (swap)
            for (size_t x = 0; x < bytes / 2; ++x) std::swap(b[x], b[bytes - 1 - x]);
        switch (t) {
        case Scalar::U8: out[i] = float(b[0]); break;
        case Scalar::I8: out[i] = float(int8_t(b[0])); break;
        case Scalar::U16: out[i] = as<uint16_t>(b); break;
        case Scalar::I16: out[i] = as<int16_t>(b); break;
        case Scalar::U32: out[i] = as<uint32_t>(b); break;
        case Scalar::I32: out[i] = as<int32_t>(b); break;
        case Scalar::U64: out[i] = as<uint64_t>(b); break;
        case Scalar::I64: out[i] = as<int64_t>(b); break;
        case Scalar::F32: out[i] = as<float>(b); break;
        case Scalar::F64: out[i] = as<double>(b); break;
        }
    }
}

void checkDeclared(const std::string& path, double declaredBytes, double most, const std::string& what)
{
    if (declaredBytes > most)
        throw IoError(path + ": the header declares " + std::to_string(size_t(declaredBytes)) + " bytes of " + what +
                      ", more than its " + std::to_string(size_t(most)) + " bytes of data can hold (truncated?)");
}

std::vector<unsigned char> inflateZlib(const std::string& path, const unsigned char* src, size_t n, size_t expected)
{
    // Deflate inflates at most about 1032:1: a claim beyond that is refused before allocating.
    checkDeclared(path, double(expected), 1100.0 * double(n) + 64.0, "inflated data");
    std::vector<unsigned char> out(expected);
    uLongf got = uLongf(expected);
    int rc = uncompress(out.data(), &got, src, uLong(n));
    if (rc != Z_OK || got != expected)
        throw IoError(path + ": corrupt or short zlib data (" + std::string(rc == Z_OK ? "short" : zError(rc)) + ")");
    return out;
}

} // namespace brume
