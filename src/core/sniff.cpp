#include "brume/core/sniff.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>

namespace brume {
namespace {

bool startsWith(const unsigned char* b, size_t n, const char* s)
{
    size_t k = std::strlen(s);
    return n >= k && std::memcmp(b, s, k) == 0;
}

int32_t int32At(const unsigned char* b, bool swap)
{
    uint32_t v;
    std::memcpy(&v, b, 4);
    if (swap) v = __builtin_bswap32(v);
    return int32_t(v);
}

} // namespace

FileKind sniffFile(const std::string& path)
{
    unsigned char b[353] = {};  // one more than read: a terminating 0 for the text checks
    size_t n = 0;
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) return {};
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
        n = std::fread(b, 1, sizeof b - 1, f);
        std::fclose(f);
    }
    if (n >= 8) {
        int64_t m;
        std::memcpy(&m, b, 8);
        if (m == 0x56444220) return {"vdb", "an OpenVDB file"};
    }
    if (startsWith(b, n, "NanoVDB")) return {"nvdb", "a NanoVDB file"};
    for (bool swap : {false, true}) {
        if (n >= 348 && int32At(b, swap) == 348 && (std::memcmp(b + 344, "n+1", 4) == 0 || std::memcmp(b + 344, "ni1", 4) == 0))
            return {"nifti", "a NIfTI-1 volume"};
        if (n >= 12 && int32At(b, swap) == 540 && std::memcmp(b + 4, "n+2", 3) == 0) return {"nifti", "a NIfTI-2 volume"};
    }
    if (startsWith(b, n, "NRRD000")) return {"nrrd", "an NRRD volume"};
    if (n >= 212 && std::memcmp(b + 208, "MAP ", 4) == 0) return {"mrc", "an MRC/CCP4 map"};
    if (startsWith(b, n, "ply\n") || startsWith(b, n, "ply\r\n")) return {"mesh", "a PLY mesh"};
    if (startsWith(b, n, "OFF")) return {"mesh", "an OFF mesh"};
    if (startsWith(b, n, "solid ")) return {"mesh", "an ASCII STL mesh"};
    if (n >= 84) {
        uint32_t tris;
        std::memcpy(&tris, b + 80, 4);
        if (uint64_t(st.st_size) == 84 + 50ull * tris && tris > 0) return {"mesh", "a binary STL mesh"};
    }
    if (n >= 132 && std::memcmp(b + 128, "DICM", 4) == 0) return {"dicom", "a DICOM file"};
    if (startsWith(b, n, "\x1f\x8b")) return {"", "gzip-compressed data"};
    if (startsWith(b, n, "\x89PNG")) return {"", "a PNG image"};
    if (startsWith(b, n, "\xff\xd8\xff")) return {"", "a JPEG image"};
    if (startsWith(b, n, "\x76\x2f\x31\x01")) return {"", "an OpenEXR image"};
    if (startsWith(b, n, "II*") || startsWith(b, n, "MM\0*")) return {"", "a TIFF image"};
    if (startsWith(b, n, "\x89HDF")) return {"", "an HDF5 file"};
    if (startsWith(b, n, "PK\x03\x04")) return {"", "a ZIP archive"};
    if (startsWith(b, n, "%PDF")) return {"", "a PDF document"};
    if (startsWith(b, n, "\x7f" "ELF")) return {"", "a program (ELF)"};
    if (startsWith(b, n, "#!")) return {"", "a script"};
    if (startsWith(b, n, "# vtk DataFile")) return {"vtk", "a legacy VTK file"};
    if (startsWith(b, n, "<VTKFile") || (startsWith(b, n, "<?xml") && std::strstr(reinterpret_cast<const char*>(b), "<VTKFile")))
        return {"vti", "a VTK XML file"};
    if (startsWith(b, n, "<?xml")) return {"", "an XML file"};
    if (startsWith(b, n, "ObjectType") || startsWith(b, n, "NDims")) return {"metaimage", "a MetaImage file"};
    if (startsWith(b, n, "11111")) return {"", "an SLC volume (an old run-length format; VTK's vtkSLCReader reads it)"};
    if (startsWith(b, n, "{") || startsWith(b, n, "[")) return {"", "JSON or other text"};
    return {};
}

std::string notVdbMessage(const std::string& path)
{
    FileKind k = sniffFile(path);
    if (!k.format.empty())
        return path + ": not a .vdb file: it is " + k.what + " (brume info and brume render read it with --from " + k.format +
               ", or by its extension)";
    if (!k.what.empty()) return path + ": not a .vdb file: it is " + k.what + ", which brume does not read";
    return path + ": not a .vdb file, nor any format brume reads (unknown content)";
}

} // namespace brume
