// Triangle meshes (.obj, .ply ascii and binary, .off, .stl) through assimp (Debian: libassimp-dev).
#include "brume/core/error.h"
#include "dense.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <sys/stat.h>

namespace brume {

TriMesh readMesh(const std::string& path)
{
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) throw IoError(path + ": no such file");
    if (st.st_size == 0) throw IoError(path + ": file is empty");
    Assimp::Importer importer;
    // Node transforms applied, polygons triangulated, shared vertices merged (so edges can be counted).
    const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                       aiProcess_PreTransformVertices | aiProcess_SortByPType);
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
