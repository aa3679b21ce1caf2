// Private to src/convert: a dense scalar array with the affine map its format gives, and a triangle mesh.
#pragma once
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
    float at(int64_t i, int64_t j, int64_t k) const { return values[size_t((k * n[1] + j) * n[0] + i)]; }
};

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
DenseGrid readRaw(const std::string& path, const int dims[3], const std::string& type, bool bigEndian, double voxelSize);
TriMesh readMesh(const std::string& path);

// Counts NaN and infinite values (they are kept in the array; the caller decides).
void countNonFinite(DenseGrid& g);

} // namespace brume
