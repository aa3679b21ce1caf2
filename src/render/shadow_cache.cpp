#include "brume/render/shadow_cache.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace brume {

ShadowCache::ShadowCache(const RayContext& ctx, const glm::dvec3& direction, int stride, WalkCounters& counters)
    : mTree(&ctx.vol->tree), mNearest(ctx.filter == Filter::Nearest), mStride(stride), mDim(8 / stride + 1),
      mValues(ctx.vol->tree.leaves.size() * size_t(mDim * mDim * mDim), 0.f)
{
    // Moving by dp in index space moves by worldFromIndex * dp in the world, shortening the path to the
    // light by dot(worldFromIndex * dp, toLight) = dot(dp, transpose(linear part) * toLight).
    mGradient = glm::transpose(glm::dmat3(ctx.vol->worldFromIndex)) * (-glm::normalize(direction));
    const DensityTree& tree = *mTree;
    const glm::dvec3 toLight = -glm::normalize(direction);
    const double inf = std::numeric_limits<double>::infinity();
    const int dim = mDim, own = dim - 1, s = mStride;
    const size_t perLeaf = size_t(dim * dim * dim);
    tbb::enumerable_thread_specific<WalkCounters> local;
    // The cache holds exact density integrals whatever the frame's shadow rays do (--shadow-step marches
    // only the rays that do not read the cache).
    RayContext exact = ctx;
    exact.shadowStep = 0.0;
    auto fromVoxel = [&](const Coord& ijk, WalkCounters& c) {
        glm::dvec3 w = glm::dvec3(ctx.vol->worldFromIndex * glm::dvec4(ijk.x, ijk.y, ijk.z, 1.0));
        ++c.shadowRays;
        return float(shadowDensityIntegral(exact, w, toLight, inf, c));
    };
    auto at = [&](int x, int y, int z) { return size_t((x * dim + y) * dim + z); };
    // Each leaf's own lattice points first (every stride-th voxel), then the far faces' points: copied
    // from the neighbour leaf, whose own points they are, where there is one.
    tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
        WalkCounters& c = local.local();
        const LeafNode& leaf = tree.leaves[i];
        for (int x = 0; x < own; ++x)
            for (int y = 0; y < own; ++y)
                for (int z = 0; z < own; ++z)
                    mValues[i * perLeaf + at(x, y, z)] = fromVoxel({leaf.origin.x + s * x, leaf.origin.y + s * y, leaf.origin.z + s * z}, c);
    });
    tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
        WalkCounters& c = local.local();
        const LeafNode& leaf = tree.leaves[i];
        for (int x = 0; x < dim; ++x)
            for (int y = 0; y < dim; ++y)
                for (int z = 0; z < dim; ++z) {
                    if (x < own && y < own && z < own) continue;
                    Coord ijk{leaf.origin.x + s * x, leaf.origin.y + s * y, leaf.origin.z + s * z};
                    const LeafNode* n = tree.leafAt(ijk);
                    float v = n ? mValues[size_t(n - tree.leaves.data()) * perLeaf +
                                          at((ijk.x - n->origin.x) / s, (ijk.y - n->origin.y) / s, (ijk.z - n->origin.z) / s)]
                                : fromVoxel(ijk, c);
                    mValues[i * perLeaf + at(x, y, z)] = v;
                }
    });
    for (const WalkCounters& c : local) {
        counters.cells += c.cells;
        counters.nodes += c.nodes;
        counters.shadowRays += c.shadowRays;
    }
}

double ShadowCache::densityIntegral(const glm::dvec3& p) const
{
    const size_t perLeaf = size_t(mDim * mDim * mDim);
    if (mNearest && mStride == 1) {
        Coord c{int32_t(std::floor(p.x + 0.5)), int32_t(std::floor(p.y + 0.5)), int32_t(std::floor(p.z + 0.5))};
        const LeafNode* leaf = mTree->leafAt(c);
        if (!leaf) return -1.0;
        int x = c.x & 7, y = c.y & 7, z = c.z & 7;
        double D = mValues[size_t(leaf - mTree->leaves.data()) * perLeaf + size_t(LeafNode::index(x, y, z))];
        double rho = leaf->at(x, y, z);
        return std::max(0.0, D - rho * glm::dot(p - glm::dvec3(c.x, c.y, c.z), mGradient));
    }
    Coord i{int32_t(std::floor(p.x)), int32_t(std::floor(p.y)), int32_t(std::floor(p.z))};
    const LeafNode* leaf = mTree->leafAt(i);
    if (!leaf) return -1.0;
    const float* v = &mValues[size_t(leaf - mTree->leaves.data()) * perLeaf];
    // The lattice cell holding p, in units of the stride, and p's place in it.
    const double s = mStride;
    glm::dvec3 q((p.x - leaf->origin.x) / s, (p.y - leaf->origin.y) / s, (p.z - leaf->origin.z) / s);
    int x = std::min(int(q.x), mDim - 2), y = std::min(int(q.y), mDim - 2), z = std::min(int(q.z), mDim - 2);
    double ux = q.x - x, uy = q.y - y, uz = q.z - z;
    auto at = [&](int dx, int dy, int dz) { return double(v[((x + dx) * mDim + y + dy) * mDim + z + dz]); };
    double c00 = at(0, 0, 0) + (at(0, 0, 1) - at(0, 0, 0)) * uz, c01 = at(0, 1, 0) + (at(0, 1, 1) - at(0, 1, 0)) * uz;
    double c10 = at(1, 0, 0) + (at(1, 0, 1) - at(1, 0, 0)) * uz, c11 = at(1, 1, 0) + (at(1, 1, 1) - at(1, 1, 0)) * uz;
    double c0 = c00 + (c01 - c00) * uy, c1 = c10 + (c11 - c10) * uy;
    return c0 + (c1 - c0) * ux;
}

} // namespace brume
