#include "brume/render/shading.h"
#include "brume/render/integrator.h"
#include "brume/volume/volume.h"
#include "cell_math.h"

#include <cmath>

namespace brume {

glm::dvec3 gradientAtCell(const DensityTree& tree, Filter filter, const glm::dvec3& q)
{
    const Coord i{int32_t(std::floor(q.x)), int32_t(std::floor(q.y)), int32_t(std::floor(q.z))};
    if (filter == Filter::Nearest) {
        auto v = [&](int dx, int dy, int dz) { return double(tree.valueAt({i.x + dx, i.y + dy, i.z + dz})); };
        return 0.5 * glm::dvec3(v(1, 0, 0) - v(-1, 0, 0), v(0, 1, 0) - v(0, -1, 0), v(0, 0, 1) - v(0, 0, -1));
    }
    double c[8];
    const LeafNode* leaf = tree.leafAt(i);
    for (int k = 0; k < 8; ++k) {
        const int dx = k >> 2, dy = (k >> 1) & 1, dz = k & 1;
        c[k] = leaf ? leaf->at((i.x & 7) + dx, (i.y & 7) + dy, (i.z & 7) + dz) : tree.valueAt({i.x + dx, i.y + dy, i.z + dz});
    }
    return lerp3Gradient(c, q - glm::dvec3(i.x, i.y, i.z));
}

glm::dvec3 smoothGradientAtCell(const DensityTree& tree, const glm::dvec3& q)
{
    const Coord i{int32_t(std::floor(q.x)), int32_t(std::floor(q.y)), int32_t(std::floor(q.z))};
    // The 4^3 voxels from i - 1 to i + 2: from one leaf where they lie in it (its apron holds +1), else
    // one lookup each.
    float b[4][4][4];
    const LeafNode* leaf = tree.leafAt(i);
    const int lx = i.x & 7, ly = i.y & 7, lz = i.z & 7;
    if (leaf && lx >= 1 && ly >= 1 && lz >= 1 && lx <= 6 && ly <= 6 && lz <= 6) {
        for (int x = 0; x < 4; ++x)
            for (int y = 0; y < 4; ++y)
                for (int z = 0; z < 4; ++z) b[x][y][z] = leaf->at(lx - 1 + x, ly - 1 + y, lz - 1 + z);
    } else {
        for (int x = 0; x < 4; ++x)
            for (int y = 0; y < 4; ++y)
                for (int z = 0; z < 4; ++z) b[x][y][z] = tree.valueAt({i.x - 1 + x, i.y - 1 + y, i.z - 1 + z});
    }
    const glm::dvec3 u = q - glm::dvec3(i.x, i.y, i.z);
    glm::dvec3 g(0.0);
    for (int k = 0; k < 8; ++k) {
        const int cx = 1 + (k >> 2), cy = 1 + ((k >> 1) & 1), cz = 1 + (k & 1);
        const double w = ((k >> 2) ? u.x : 1 - u.x) * (((k >> 1) & 1) ? u.y : 1 - u.y) * ((k & 1) ? u.z : 1 - u.z);
        g += w * 0.5 * glm::dvec3(double(b[cx + 1][cy][cz]) - b[cx - 1][cy][cz], double(b[cx][cy + 1][cz]) - b[cx][cy - 1][cz],
                                  double(b[cx][cy][cz + 1]) - b[cx][cy][cz - 1]);
    }
    return g;
}

glm::dvec3 worldGradient(const Volume& vol, Filter filter, const glm::dvec3& x, bool smooth)
{
    glm::dvec3 q(vol.indexFromWorld * glm::dvec4(x, 1.0));
    if (filter == Filter::Nearest) q += 0.5;
    const glm::dvec3 g = filter == Filter::Trilinear && smooth ? smoothGradientAtCell(vol.tree, q) : gradientAtCell(vol.tree, filter, q);
    // index = M x + c, so d f / d x = M^T d f / d index.
    return glm::transpose(glm::dmat3(vol.indexFromWorld)) * g;
}

namespace {

// The lights' diffuse and specular sums at x for unit normal n (two sided), camera ray direction d.
void blinnPhong(const DvrShading& s, const glm::dvec3& n, const glm::dvec3& x, const glm::dvec3& d, glm::dvec3& diffuse,
                glm::dvec3& specular)
{
    diffuse = specular = glm::dvec3(0.0);
    auto add = [&](const glm::dvec3& toLight, const glm::dvec3& radiance) {
        const glm::dvec3 h = glm::normalize(toLight - d);
        diffuse += radiance * std::abs(glm::dot(n, toLight));
        specular += radiance * std::pow(std::abs(glm::dot(n, h)), s.shininess);
    };
    if (s.lights.empty()) {
        add(-d, glm::dvec3(1.0));
        return;
    }
    for (const Light& l : s.lights) {
        glm::dvec3 toLight, radiance;
        double dist;
        if (lightGeometry(l, x, toLight, dist, radiance)) add(toLight, radiance);
    }
}

} // namespace

glm::dvec3 shadeEmission(const DvrShading& s, const glm::dvec3& E, double kappa, const glm::dvec3& g, const glm::dvec3& x,
                         const glm::dvec3& d)
{
    const double mag = glm::length(g);
    const double w = std::min(1.0, mag / s.gradientScale);
    if (!(w > 0.0)) return E;
    glm::dvec3 diffuse, specular;
    blinnPhong(s, g / mag, x, d, diffuse, specular);
    const glm::dvec3 shaded = E * (s.ambient + s.diffuse * diffuse) + kappa * s.specular * specular;
    return (1.0 - w) * E + w * shaded;
}

glm::dvec3 shadeSurface(const DvrShading& s, const glm::dvec3& C, const glm::dvec3& n, const glm::dvec3& x, const glm::dvec3& d)
{
    glm::dvec3 diffuse, specular;
    blinnPhong(s, n, x, d, diffuse, specular);
    return C * (s.ambient + s.diffuse * diffuse) + s.specular * specular;
}

} // namespace brume
