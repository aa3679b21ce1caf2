// make_blob_field OUT.vdb [BLOBS [RADIUS [DOMAIN [SEED]]]]: a large sparse benchmark volume, soft spheres
// (density 1 - (d/r)^2) of RADIUS voxels at random places in a DOMAIN^3 box, written zip-compressed.
// Defaults: 12800 blobs of radius 11.7 in 2048^3, about 85M active voxels. A benchmarking aid (scripts/
// bench-load), not part of brume; it includes OpenVDB because it writes with it.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

int main(int argc, char** argv)
{
    if (argc < 2 || argc > 6) {
        std::fprintf(stderr, "usage: make_blob_field OUT.vdb [BLOBS [RADIUS [DOMAIN [SEED]]]]\n");
        return 2;
    }
    const int blobs = argc > 2 ? std::atoi(argv[2]) : 12800;
    const double radius = argc > 3 ? std::atof(argv[3]) : 11.7;
    const int domain = argc > 4 ? std::atoi(argv[4]) : 2048;
    const unsigned seed = argc > 5 ? unsigned(std::atoi(argv[5])) : 1u;
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.f);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto acc = grid->getAccessor();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(radius, domain - radius);
    const int r = int(std::ceil(radius));
    for (int b = 0; b < blobs; ++b) {
        const double cx = pos(rng), cy = pos(rng), cz = pos(rng);
        for (int x = int(cx) - r; x <= int(cx) + r; ++x)
            for (int y = int(cy) - r; y <= int(cy) + r; ++y)
                for (int z = int(cz) - r; z <= int(cz) + r; ++z) {
                    const double d2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz)) / (radius * radius);
                    if (d2 >= 1.0) continue;
                    const openvdb::Coord c(x, y, z);
                    acc.setValue(c, std::max(acc.getValue(c), float(1.0 - d2)));
                }
    }
    openvdb::io::File file(argv[1]);
    file.write({grid});
    file.close();
    std::printf("%s: %d blobs, %llu active voxels, %llu leaves\n", argv[1], blobs,
                (unsigned long long)grid->activeVoxelCount(), (unsigned long long)grid->tree().leafCount());
    return 0;
}
