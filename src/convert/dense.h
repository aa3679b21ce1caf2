// Private to src/convert: a dense scalar array with the affine map its format gives, and a triangle mesh.
#pragma once
#include "brume/volume/input.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace brume {

struct DenseGrid {
    int64_t n[3] = {0, 0, 0};
    std::vector<float> values;  // x fastest, then y, then z
    glm::dmat4 worldFromIndex{1.0};  // voxel (i, j, k)'s centre; column vectors
    size_t nan = 0, infinite = 0;   // non-finite values read
    std::vector<std::string> about;  // what `info` adds for this format (coordinates, series, atoms)
    std::vector<std::string> notes;  // warnings and notes for the user ("warning: PATH: ...")
    float at(int64_t i, int64_t j, int64_t k) const { return values[size_t((k * n[1] + j) * n[0] + i)]; }
};

// Element types of the dense formats, and their decoding to float in either byte order.
enum class Scalar { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64 };
size_t scalarBytes(Scalar t);
void decodeScalars(const unsigned char* src, size_t n, Scalar t, bool bigEndian, float* out);

// Refuses, before allocating, a header that declares more bytes than its data could hold (`most`: the
// file's bytes, or what they could inflate to).
void checkDeclared(const std::string& path, double declaredBytes, double most, const std::string& what);

// Inflates zlib data (`expected` bytes out); throws IoError naming `path` when it is corrupt or short.
std::vector<unsigned char> inflateZlib(const std::string& path, const unsigned char* src, size_t n, size_t expected);

// Vertices welded by position: triangles that meet share vertex indices.
struct TriMesh {
    std::vector<glm::vec3> points;
    std::vector<glm::uvec3> triangles;
    size_t degenerate = 0;  // triangles dropped because welding left them with a repeated corner
};

// Each throws IoError naming the file and the problem.
DenseGrid readNifti(const std::string& path);
DenseGrid readNrrd(const std::string& path);
DenseGrid readMrc(const std::string& path);
DenseGrid readRaw(const std::string& path, const InputOptions& o);
DenseGrid readMetaImage(const std::string& path);
DenseGrid readVtkLegacy(const std::string& path);
DenseGrid readVtkXml(const std::string& path);
DenseGrid readCube(const std::string& path);
// DICOM: a folder or several files (one series of slices; `series` picks one where they hold several), or
// one file (a multi-frame file or a single slice).
DenseGrid readDicom(const std::vector<std::string>& paths, const std::string& series);
// The series among those files: "UID (modality, description, N files)".
std::vector<std::string> listDicomSeries(const std::vector<std::string>& paths);
TriMesh readMesh(const std::string& path);

// brume's world for medical data is RAS (+x the patient's right, +y anterior, +z superior, as NIfTI and 3D
// Slicer): a reader whose format places voxels in another patient frame flips the world axes that differ
// (`flip[a]`: world axis a negated; DICOM's LPS is {true, true, false}) and says so in `about`.
void toRas(DenseGrid& g, const bool flip[3], const std::string& frame);

// Counts NaN and infinite values (they are kept in the array; the caller decides).
void countNonFinite(DenseGrid& g);

} // namespace brume
