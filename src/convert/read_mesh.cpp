// Triangle meshes (.obj, .ply ascii and binary, .off, .stl) through assimp (Debian: libassimp-dev).
#include "brume/core/error.h"
#include "dense.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <sys/stat.h>
#include <zlib.h>

#include <cstring>
#include <unordered_map>
#include <vector>

namespace brume {

TriMesh readMesh(const std::string& path)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    if (st.st_size == 0) throw IoError(path + ": file is empty");
    Assimp::Importer importer;
    // Node transforms applied, polygons triangulated; vertices are welded below by position alone (assimp's
    // JoinIdenticalVertices also compares normals, so an STL's corners, one per face normal, stay apart).
    const unsigned flags = aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType;
    const aiScene* scene = nullptr;
    if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
        // Gzipped meshes (the Stanford models ship so): inflated in memory, the inner extension as the hint.
        gzFile gz = gzopen(path.c_str(), "rb");
        if (!gz) throw IoError(path + ": cannot open");
        std::vector<char> buf;
        char chunk[1 << 16];
        int n;
        while ((n = gzread(gz, chunk, sizeof chunk)) > 0) {
            buf.insert(buf.end(), chunk, chunk + n);
            if (buf.size() > (size_t(1) << 32)) break;
        }
        int err = 0;
        const char* msg = gzerror(gz, &err);
        std::string why = err < 0 ? msg : "";
        gzclose(gz);
        if (n < 0 || !why.empty()) throw IoError(path + ": corrupt gzip data: " + why);
        std::string inner = path.substr(0, path.size() - 3);
        std::string hint = inner.substr(inner.rfind('.') + 1);
        scene = importer.ReadFileFromMemory(buf.data(), buf.size(), flags, hint.c_str());
    } else {
        scene = importer.ReadFile(path, flags);
    }
    if (!scene) {
        std::string e = importer.GetErrorString();
        for (char& c : e)
            if (c == '\n') c = ' ';
        throw IoError(path + ": cannot read the mesh: " + e);
    }
    // Weld: one vertex per distinct position (bit for bit, with -0 as +0), so that triangles that share a
    // corner share an index and edges can be counted; triangles left with a repeated corner are dropped.
    TriMesh mesh;
    std::unordered_map<uint64_t, std::vector<uint32_t>> byHash;
    auto weld = [&](const aiVector3D& v) {
        glm::vec3 p(v.x + 0.f, v.y + 0.f, v.z + 0.f);  // + 0.f turns -0 into +0
        uint32_t bits[3];
        std::memcpy(bits, &p, sizeof bits);
        uint64_t h = (uint64_t(bits[0]) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(bits[1]) * 0xC2B2AE3D27D4EB4Full) ^ bits[2];
        std::vector<uint32_t>& bucket = byHash[h];
        for (uint32_t i : bucket)
            if (mesh.points[i] == p) return i;
        bucket.push_back(uint32_t(mesh.points.size()));
        mesh.points.push_back(p);
        return bucket.back();
    };
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
        const aiMesh* am = scene->mMeshes[m];
        std::vector<uint32_t> index(am->mNumVertices);
        for (unsigned v = 0; v < am->mNumVertices; ++v) index[v] = weld(am->mVertices[v]);
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
            const aiFace& face = am->mFaces[f];
            if (face.mNumIndices != 3) continue;  // points and lines
            glm::uvec3 t(index[face.mIndices[0]], index[face.mIndices[1]], index[face.mIndices[2]]);
            if (t.x == t.y || t.y == t.z || t.z == t.x) {
                ++mesh.degenerate;
                continue;
            }
            mesh.triangles.push_back(t);
        }
    }
    if (mesh.triangles.empty()) throw IoError(path + ": the mesh has no triangles");
    for (const glm::vec3& p : mesh.points)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw IoError(path + ": the mesh has a vertex that is NaN or infinite");
    return mesh;
}

} // namespace brume
