#include "brume/render/shadow_cache.h"
#include "brume/render/surfaces.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace brume {

ShadowCache::ShadowCache(const RayContext& ctx, const Light& light, int stride, CacheBuild build, WalkCounters& counters)
    : mTree(&ctx.vol->tree), mStride(stride), mDim(8 / stride + 1),
      mValues(ctx.vol->tree.leaves.size() * size_t(mDim * mDim * mDim), 0.f)
{
    const bool directional = light.type == Light::Type::Directional;
    mNearest = ctx.filter == Filter::Nearest;
    mMoveAlongLight = mNearest && stride == 1 && directional;
    // Moving by dp in index space moves by worldFromIndex * dp in the world, shortening the path to the
    // light by dot(worldFromIndex * dp, toLight) = dot(dp, transpose(linear part) * toLight).
    const glm::dvec3 toLight = directional ? -glm::normalize(light.direction) : glm::dvec3(0.0);
    mGradient = glm::transpose(glm::dmat3(ctx.vol->worldFromIndex)) * toLight;
    if (!directional) build = CacheBuild::Rays;  // the sweep needs parallel light
    const DensityTree& tree = *mTree;
    const double inf = std::numeric_limits<double>::infinity();
    const int dim = mDim, own = dim - 1, s = mStride;
    const size_t perLeaf = size_t(dim * dim * dim);
    tbb::enumerable_thread_specific<WalkCounters> local;
    // The cache holds exact density integrals whatever the frame's shadow rays do (--shadow-step marches
    // only the rays that do not read the cache).
    RayContext exact = ctx;
    exact.shadowStep = 0.0;
    auto worldAt = [&](const Coord& ijk) { return glm::dvec3(ctx.vol->worldFromIndex * glm::dvec4(ijk.x, ijk.y, ijk.z, 1.0)); };
    auto fromVoxel = [&](const Coord& ijk, WalkCounters& c) {
        ++c.shadowRays;
        const glm::dvec3 w = worldAt(ijk);
        if (directional) return float(shadowDensityIntegral(exact, w, toLight, inf, c));
        glm::dvec3 to, radiance;
        double dist;
        if (!lightGeometry(light, w, to, dist, radiance)) return 0.f;  // on the light
        return float(shadowDensityIntegral(exact, w, to, dist, c));
    };
    auto at = [&](int x, int y, int z) { return size_t((x * dim + y) * dim + z); };
    // A lattice point's value where it is some leaf's own point (already computed), else by an exact ray.
    auto latticeValue = [&](const Coord& ijk, WalkCounters& c) {
        const LeafNode* n = tree.leafAt(ijk);
        return n ? mValues[size_t(n - tree.leaves.data()) * perLeaf +
                           at((ijk.x - n->origin.x) / s, (ijk.y - n->origin.y) / s, (ijk.z - n->origin.z) / s)]
                 : fromVoxel(ijk, c);
    };
    if (build == CacheBuild::Rays) {
        tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
            WalkCounters& c = local.local();
            const LeafNode& leaf = tree.leaves[i];
            for (int x = 0; x < own; ++x)
                for (int y = 0; y < own; ++y)
                    for (int z = 0; z < own; ++z)
                        mValues[i * perLeaf + at(x, y, z)] = fromVoxel({leaf.origin.x + s * x, leaf.origin.y + s * y, leaf.origin.z + s * z}, c);
        });
    } else {
        sweep(ctx, toLight, local, latticeValue);
    }
    // The far faces' points: copied from the neighbour leaf, whose own points they are, where there is one.
    tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
        WalkCounters& c = local.local();
        const LeafNode& leaf = tree.leaves[i];
        for (int x = 0; x < dim; ++x)
            for (int y = 0; y < dim; ++y)
                for (int z = 0; z < dim; ++z) {
                    if (x < own && y < own && z < own) continue;
                    mValues[i * perLeaf + at(x, y, z)] = latticeValue({leaf.origin.x + s * x, leaf.origin.y + s * y, leaf.origin.z + s * z}, c);
                }
    });
    // Leaves whose light a surface may block (their box, the 8 voxels and the trilinear dual cells that start in
    // them, swept towards a directional light): their cells ask the surfaces point by point.
    if (ctx.occluders && ctx.occluders->meshes() > 0 && directional) {
        mBlocked.assign(tree.leaves.size(), 0);
        tbb::parallel_for(size_t(0), tree.leaves.size(), [&](size_t i) {
            const LeafNode& leaf = tree.leaves[i];
            glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
            for (int k = 0; k < 8; ++k) {
                const glm::dvec3 corner(leaf.origin.x + ((k >> 2) ? 8 : 0), leaf.origin.y + (((k >> 1) & 1) ? 8 : 0), leaf.origin.z + ((k & 1) ? 8 : 0));
                const glm::dvec3 w(ctx.vol->worldFromIndex * glm::dvec4(corner, 1.0));
                lo = glm::min(lo, w);
                hi = glm::max(hi, w);
            }
            mBlocked[i] = ctx.occluders->mayBlock(lo, hi, toLight) ? 1 : 0;
        });
    }
    for (const WalkCounters& c : local) {
        counters.cells += c.cells;
        counters.nodes += c.nodes;
        counters.shadowRays += c.shadowRays;
        counters.samples += c.samples;
    }
}

template <class LatticeValue>
void ShadowCache::sweep(const RayContext& ctx, const glm::dvec3& toLight, tbb::enumerable_thread_specific<WalkCounters>& local,
                        LatticeValue& latticeValue)
{
    // The sweep: D(p) = D(q) + the exact density integral from p to q, where q is where p's ray to the light
    // crosses the lattice plane one leaf (8 voxels) further towards the light across the light's dominant
    // axis a. That plane lies in the upstream neighbour leaves, done before this one: leaves go in
    // wavefronts of their distance from the light, and the leaves of one wavefront are independent. D(q) is
    // the bilinear blend of the four lattice points around q in that plane. A step of a whole leaf (not one
    // voxel) keeps the interpolations along a chain to one per 8 voxels of light path, so their error (where
    // D is not linear across the plane, as at every shadow edge) accumulates 8 times less.
    const DensityTree& tree = *mTree;
    const int dim = mDim, own = dim - 1, s = mStride;
    const size_t perLeaf = size_t(dim * dim * dim);
    const glm::dvec3 l = glm::dmat3(ctx.vol->indexFromWorld) * toLight;  // index units per world unit
    int a = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(l[k]) > std::abs(l[a])) a = k;
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const int sgnA = l[a] < 0.0 ? -1 : 1;
    const double H = 8.0 / std::abs(l[a]);  // world length from p to q
    const glm::dvec3 shift = H * l;         // q - p in index space: 8 voxels along a
    RayContext exact = ctx;
    exact.shadowStep = 0.0;
    exact.threshold = 0.0;  // the piece is short; its integral is whole
    std::vector<std::pair<int64_t, uint32_t>> order(tree.leaves.size());
    for (size_t i = 0; i < order.size(); ++i) {
        const Coord& o = tree.leaves[i].origin;
        int64_t key = 0;
        for (int k = 0; k < 3; ++k) key += (l[k] < 0.0 ? -1 : 1) * int64_t(o[k] >> 3);
        order[i] = {-key, uint32_t(i)};  // upstream (a larger key) first
    }
    std::sort(order.begin(), order.end());
    // Each leaf reads, for each of its own planes across a, lattice points of the plane 8 voxels upstream in
    // a window of (3 own + 3)^2 around its own columns, each fetched once (an exact ray where the point is
    // outside every leaf).
    const int win = 3 * own + 3;
    for (size_t lo = 0; lo < order.size();) {
        size_t hi = lo;
        while (hi < order.size() && order[hi].first == order[lo].first) ++hi;
        tbb::parallel_for(lo, hi, [&](size_t k) {
            WalkCounters& cnt = local.local();
            thread_local std::vector<double> plane;
            plane.assign(size_t(own) * win * win, std::numeric_limits<double>::quiet_NaN());
            const uint32_t i = order[k].second;
            const LeafNode& leaf = tree.leaves[i];
            const int baseB = leaf.origin[b] / s - own - 1, baseC = leaf.origin[c] / s - own - 1;
            auto planeValue = [&](int oa, int lb, int lc) {
                double& v = plane[(size_t(oa) * win + size_t(lb - baseB)) * win + size_t(lc - baseC)];
                if (std::isnan(v)) {
                    Coord g;
                    g[a] = leaf.origin[a] + s * oa + 8 * sgnA;
                    g[b] = lb * s;
                    g[c] = lc * s;
                    v = latticeValue(g, cnt);
                }
                return v;
            };
            for (int x = 0; x < own; ++x)
                for (int y = 0; y < own; ++y)
                    for (int z = 0; z < own; ++z) {
                        const int o[3] = {x, y, z};
                        Coord p{leaf.origin.x + s * x, leaf.origin.y + s * y, leaf.origin.z + s * z};
                        const double qb = (p[b] + shift[b]) / s, qc = (p[c] + shift[c]) / s;
                        const double fb = std::floor(qb), fc = std::floor(qc);
                        const double ub = qb - fb, uc = qc - fc;
                        const int lb = int(fb), lc = int(fc);
                        const int oa = o[a];
                        double D = (1 - ub) * (1 - uc) * planeValue(oa, lb, lc);
                        if (uc > 0.0) D += (1 - ub) * uc * planeValue(oa, lb, lc + 1);
                        if (ub > 0.0) D += ub * (1 - uc) * planeValue(oa, lb + 1, lc);
                        if (ub > 0.0 && uc > 0.0) D += ub * uc * planeValue(oa, lb + 1, lc + 1);
                        const glm::dvec3 w = glm::dvec3(ctx.vol->worldFromIndex * glm::dvec4(p.x, p.y, p.z, 1.0));
                        ++cnt.shadowRays;  // a short one: the piece to the plane upstream
                        D += shadowDensityIntegral(exact, w, toLight, H, cnt);
                        mValues[size_t(i) * perLeaf + size_t((o[0] * dim + o[1]) * dim + o[2])] = float(D);
                    }
        });
        lo = hi;
    }
}

bool ShadowCache::dualCellCorners(const Coord& ijk, float out[8]) const
{
    if (mNearest) return false;
    const LeafNode* leaf = mTree->leafAt(ijk);
    if (!leaf) return false;
    if (!mBlocked.empty() && mBlocked[size_t(leaf - mTree->leaves.data())]) return false;
    const float* v = &mValues[size_t(leaf - mTree->leaves.data()) * size_t(mDim * mDim * mDim)];
    const int lx = ijk.x - leaf->origin.x, ly = ijk.y - leaf->origin.y, lz = ijk.z - leaf->origin.z;
    if (mStride == 1) {
        for (int k = 0; k < 8; ++k)
            out[k] = v[((lx + (k >> 2)) * mDim + ly + ((k >> 1) & 1)) * mDim + lz + (k & 1)];
        return true;
    }
    // The lattice cell holding the dual cell, and the dual cell's corners' places in it.
    const int s = mStride, x = lx / s, y = ly / s, z = lz / s;
    auto at = [&](int dx, int dy, int dz) { return double(v[((x + dx) * mDim + y + dy) * mDim + z + dz]); };
    for (int k = 0; k < 8; ++k) {
        const double ux = double(lx - s * x + (k >> 2)) / s, uy = double(ly - s * y + ((k >> 1) & 1)) / s,
                     uz = double(lz - s * z + (k & 1)) / s;
        double c00 = at(0, 0, 0) + (at(0, 0, 1) - at(0, 0, 0)) * uz, c01 = at(0, 1, 0) + (at(0, 1, 1) - at(0, 1, 0)) * uz;
        double c10 = at(1, 0, 0) + (at(1, 0, 1) - at(1, 0, 0)) * uz, c11 = at(1, 1, 0) + (at(1, 1, 1) - at(1, 1, 0)) * uz;
        double c0 = c00 + (c01 - c00) * uy, c1 = c10 + (c11 - c10) * uy;
        out[k] = float(c0 + (c1 - c0) * ux);
    }
    return true;
}

double ShadowCache::densityIntegral(const glm::dvec3& p) const
{
    const size_t perLeaf = size_t(mDim * mDim * mDim);
    if (mMoveAlongLight) {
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
