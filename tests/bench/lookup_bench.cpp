// lookup_bench FILE.vdb: the cost of the trilinear density lookups a traversal makes, through OpenVDB's
// tree (ValueAccessor + BoxSampler, as vdb_render samples) and through brume's flat tree (leaf with
// apron, the cell's eight corners read directly). Same points, same order: points every 0.5 voxel along
// rays through the grid's bounding box. A benchmarking aid, not part of brume; it includes OpenVDB
// because it measures OpenVDB.
#include "brume/volume/volume.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: lookup_bench FILE.vdb\n");
        return 2;
    }
    openvdb::initialize();
    openvdb::io::File file(argv[1]);
    file.open(false);
    openvdb::FloatGrid::Ptr grid;
    openvdb::GridPtrVecPtr grids = file.getGrids();
    for (auto& g : *grids)
        if (!grid) grid = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    if (!grid) {
        std::fprintf(stderr, "lookup_bench: no float grid\n");
        return 1;
    }
    brume::Volume vol = brume::loadVolume(argv[1], grid->getName());
    openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    std::vector<openvdb::Vec3d> pts;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    openvdb::Vec3d lo = box.min().asVec3d(), ext = box.max().asVec3d() - lo;
    while (pts.size() < 20000000) {
        openvdb::Vec3d a(lo.x() + u(rng) * ext.x(), lo.y() + u(rng) * ext.y(), lo.z() - 1);
        openvdb::Vec3d d(u(rng) - 0.5, u(rng) - 0.5, 1.0);
        d.normalize();
        for (double t = 0; t < ext.z() + 2; t += 0.5) pts.push_back(a + d * t);
    }
    using clock = std::chrono::steady_clock;
    double sumA = 0, sumB = 0;
    auto t0 = clock::now();
    {
        auto acc = grid->getConstAccessor();
        for (const auto& p : pts) sumA += openvdb::tools::BoxSampler::sample(acc, p);
    }
    auto t1 = clock::now();
    {
        const brume::DensityTree& tree = vol.tree;
        const brume::LeafNode* leaf = nullptr;
        brume::Coord leafOrigin{1 << 30, 0, 0};
        for (const auto& p : pts) {
            brume::Coord i{int(std::floor(p.x())), int(std::floor(p.y())), int(std::floor(p.z()))};
            brume::Coord o{i.x & ~7, i.y & ~7, i.z & ~7};
            if (o != leafOrigin) {
                leafOrigin = o;
                leaf = tree.leafAt(i);
            }
            double ux = p.x() - i.x, uy = p.y() - i.y, uz = p.z() - i.z;
            float c[8];
            for (int k = 0; k < 8; ++k) {
                int dx = k >> 2, dy = (k >> 1) & 1, dz = k & 1;
                c[k] = leaf ? leaf->at((i.x & 7) + dx, (i.y & 7) + dy, (i.z & 7) + dz)
                            : tree.valueAt({i.x + dx, i.y + dy, i.z + dz});
            }
            double c00 = c[0] + (c[1] - c[0]) * uz, c01 = c[2] + (c[3] - c[2]) * uz;
            double c10 = c[4] + (c[5] - c[4]) * uz, c11 = c[6] + (c[7] - c[6]) * uz;
            double c0 = c00 + (c01 - c00) * uy, c1 = c10 + (c11 - c10) * uy;
            sumB += c0 + (c1 - c0) * ux;
        }
    }
    auto t2 = clock::now();
    double a = std::chrono::duration<double>(t1 - t0).count(), b = std::chrono::duration<double>(t2 - t1).count();
    std::printf("%zu trilinear lookups: OpenVDB accessor+BoxSampler %.1f ns each, brume flat tree %.1f ns each "
                "(%.2fx); sums %.6g %.6g\n",
                pts.size(), 1e9 * a / double(pts.size()), 1e9 * b / double(pts.size()), a / b, sumA, sumB);
    return 0;
}
