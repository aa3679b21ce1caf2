// Triangle meshes (.obj, .ply ascii and binary, .off, .stl) through assimp (Debian: libassimp-dev).
#include "brume/core/error.h"
#include "dense.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <sys/stat.h>
#include <zlib.h>

#include <vector>

namespace brume {

TriMesh readMesh(const std::string& path)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    if (st.st_size == 0) throw IoError(path + ": file is empty");
    Assimp::Importer importer;
    // Node transforms applied, polygons triangulated, shared vertices merged (so edges can be counted).
    const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices | aiProcess_SortByPType;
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
    TriMesh mesh;
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
        const aiMesh* am = scene->mMeshes[m];
        uint32_t base = uint32_t(mesh.points.size());
        for (unsigned v = 0; v < am->mNumVertices; ++v) mesh.points.emplace_back(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
            const aiFace& face = am->mFaces[f];
            if (face.mNumIndices != 3) continue;  // points and lines
            mesh.triangles.emplace_back(base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]);
        }
    }
    if (mesh.triangles.empty()) throw IoError(path + ": the mesh has no triangles");
    for (const glm::vec3& p : mesh.points)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw IoError(path + ": the mesh has a vertex that is NaN or infinite");
    return mesh;
}

} // namespace brume
