#include "brume/render/shadow_cache.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace brume {

ShadowCache::ShadowCache(const RayContext& ctx, const glm::dvec3& direction, WalkCounters& counters)
    : mTree(&ctx.vol->tree), mNearest(ctx.filter == Filter::Nearest), mValues(ctx.vol->tree.leaves.size() * 729, 0.f)
{
    // Moving by dp in index space moves by worldFromIndex * dp in the world, shortening the path to the
    // light by dot(worldFromIndex * dp, toLight) = dot(dp, transpose(linear part) * toLight).
    mGradient = glm::transpose(glm::dmat3(ctx.vol->worldFromIndex)) * (-glm::normalize(direction));
    const DensityTree& tree = *mTree;
    const glm::dvec3 toLight = -glm::normalize(direction);
    const double inf = std::numeric_limits<double>::infinity();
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
    // Each leaf's own voxels first, then the apron: copied from the neighbour leaf where there is one.
    tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
        WalkCounters& c = local.local();
        const LeafNode& leaf = tree.leaves[i];
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z)
                    mValues[i * 729 + size_t(LeafNode::index(x, y, z))] =
                        fromVoxel({leaf.origin.x + x, leaf.origin.y + y, leaf.origin.z + z}, c);
    });
    tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
        WalkCounters& c = local.local();
        const LeafNode& leaf = tree.leaves[i];
        for (int x = 0; x < 9; ++x)
            for (int y = 0; y < 9; ++y)
                for (int z = 0; z < 9; ++z) {
                    if (x < 8 && y < 8 && z < 8) continue;
                    Coord ijk{leaf.origin.x + x, leaf.origin.y + y, leaf.origin.z + z};
                    const LeafNode* n = tree.leafAt(ijk);
                    float v = n ? mValues[size_t(n - tree.leaves.data()) * 729 + size_t(LeafNode::index(x & 7, y & 7, z & 7))]
                                : fromVoxel(ijk, c);
                    mValues[i * 729 + size_t(LeafNode::index(x, y, z))] = v;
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
    if (mNearest) {
        Coord c{int32_t(std::floor(p.x + 0.5)), int32_t(std::floor(p.y + 0.5)), int32_t(std::floor(p.z + 0.5))};
        const LeafNode* leaf = mTree->leafAt(c);
        if (!leaf) return -1.0;
        int x = c.x & 7, y = c.y & 7, z = c.z & 7;
        double D = mValues[size_t(leaf - mTree->leaves.data()) * 729 + size_t(LeafNode::index(x, y, z))];
        double rho = leaf->at(x, y, z);
        return std::max(0.0, D - rho * glm::dot(p - glm::dvec3(c.x, c.y, c.z), mGradient));
    }
    Coord i{int32_t(std::floor(p.x)), int32_t(std::floor(p.y)), int32_t(std::floor(p.z))};
    const LeafNode* leaf = mTree->leafAt(i);
    if (!leaf) return -1.0;
    const float* v = &mValues[size_t(leaf - mTree->leaves.data()) * 729];
    int x = i.x & 7, y = i.y & 7, z = i.z & 7;
    double ux = p.x - i.x, uy = p.y - i.y, uz = p.z - i.z;
    auto at = [&](int dx, int dy, int dz) { return double(v[LeafNode::index(x + dx, y + dy, z + dz)]); };
    double c00 = at(0, 0, 0) + (at(0, 0, 1) - at(0, 0, 0)) * uz, c01 = at(0, 1, 0) + (at(0, 1, 1) - at(0, 1, 0)) * uz;
    double c10 = at(1, 0, 0) + (at(1, 0, 1) - at(1, 0, 0)) * uz, c11 = at(1, 1, 0) + (at(1, 1, 1) - at(1, 1, 0)) * uz;
    double c0 = c00 + (c01 - c00) * uy, c1 = c10 + (c11 - c10) * uy;
    return c0 + (c1 - c0) * ux;
}

} // namespace brume
