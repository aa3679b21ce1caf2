// Writes small .vdb files with content no sample has, for the CLI test: nan.vdb holds NaN, infinite and
// negative voxels beside good ones; nan_temperature.vdb a good density and a temperature grid with a NaN;
// moving.vdb a density and a velocity grid.
#include "brume/core/error.h"
#include "brume/volume/builder.h"

#include <cstdio>
#include <limits>
#include <string>

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_test_files OUTDIR\n");
        return 2;
    }
    try {
        brume::GridBuilder b(0.1);
        b.fillBox({0, 0, 0}, {15, 15, 15}, 0.5f);
        b.setVoxel({3, 3, 3}, std::numeric_limits<float>::quiet_NaN());
        b.setVoxel({4, 3, 3}, std::numeric_limits<float>::infinity());
        b.setVoxel({5, 3, 3}, -2.0f);
        b.write(std::string(argv[1]) + "/nan.vdb");
        // A good density beside a temperature grid with one NaN voxel.
        brume::GridBuilder d(0.1), t(0.1);
        d.fillBox({0, 0, 0}, {15, 15, 15}, 0.5f);
        t.fillBox({0, 0, 0}, {15, 15, 15}, 1500.f);
        t.setVoxel({7, 7, 7}, std::numeric_limits<float>::quiet_NaN());
        brume::GridBuilder::writeGrids(std::string(argv[1]) + "/nan_temperature.vdb", {{"density", &d}, {"temperature", &t}});
        // moving.vdb: a box of density 0.5 and a velocity grid 'vel' of (-2, 0, 0.5) world units a second
        // over a larger box (the motion blur's CLI test).
        brume::GridBuilder m(0.1), vx(0.1), vy(0.1), vz(0.1);
        m.fillBox({0, 0, 0}, {15, 15, 15}, 0.5f);
        vx.fillBox({-24, -8, -8}, {23, 23, 23}, -2.0f);
        vy.fillBox({-24, -8, -8}, {23, 23, 23}, 0.0f);
        vz.fillBox({-24, -8, -8}, {23, 23, 23}, 0.5f);
        brume::GridBuilder::writeGrids(std::string(argv[1]) + "/moving.vdb", {{"density", &m}}, {{"vel", {&vx, &vy, &vz}}});
    } catch (const brume::Error& e) {
        std::fprintf(stderr, "make_test_files: %s\n", e.what());
        return 1;
    }
    return 0;
}
