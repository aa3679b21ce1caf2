// Small analytic scenes the render tests share: slabs and boxes of constant density, and orthographic
// cameras looking straight along an axis through them (so every pixel's ray has a closed form).
#pragma once
#include "brume/scene/camera.h"
#include "brume/scene/scene.h"
#include "brume/volume/builder.h"

#include <cmath>
#include <cstdint>
#include <string>

namespace brume::test {

// A small linear congruential generator: the same numbers on every machine.
struct Random {
    uint64_t state;
    explicit Random(uint64_t seed) : state(seed) {}
    double operator()()
    {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * 0x1.0p-53;
    }
};

// n^3 voxels of random values in [0, 1) from the origin, voxel size 1.
inline Volume randomGrid(int n, uint64_t seed)
{
    GridBuilder b(1.0);
    Random rnd(seed);
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z) b.setVoxel({x, y, z}, float(rnd()));
    return b.build();
}

// A smooth field 0.5 + 0.45 sin cos over 24^3 voxels of 0.5 (values 0.05 to 0.95), and a constant tile
// of 0.8 beside it.
inline Volume heterogeneous()
{
    GridBuilder b(0.5);
    for (int x = -12; x < 12; ++x)
        for (int y = -12; y < 12; ++y)
            for (int z = -12; z < 12; ++z)
                b.setVoxel({x, y, z}, float(0.5 + 0.45 * std::sin(0.7 * x) * std::cos(0.4 * y + 0.3 * z)));
    b.setTile(1, {16, 0, 0}, 0.8f);
    return b.build();
}

// A transfer function with a peak, a dip and colour changing across it (values 0 to 1).
inline const char* kTf = "0:0,0,0,0;0.3:0.2,0.4,1,0.2;0.55:1,0.3,0.1,1.5;0.7:1,0.6,0.2,0.1;1:1,1,1,0.6";

// The shading tests' ramp: f = 1 + 0.02 z over 40 x 40 x 20 voxels of side `voxel` (trilinear
// reproduces it exactly: gradient (0, 0, 0.02 / voxel) in world units).
inline Volume shadingRamp(double voxel)
{
    GridBuilder b(voxel);
    for (int x = 0; x < 40; ++x)
        for (int y = 0; y < 40; ++y)
            for (int z = 0; z < 20; ++z) b.setVoxel({x, y, z}, float(1.0 + 0.02 * z));
    return b.build();
}


inline MediumDesc withTf(const std::string& spec)
{
    MediumDesc m;
    m.transfer = parseTransferFunction(spec, "test");
    return m;
}

// Seen through the ramp: colour (0.9, 0.5, 0.2), opaque (kappa 5) only on the values 1.1 to 1.3, shaded
// Blinn-Phong with ka 0.15, kd 0.6, ks 0.4, n 8.
inline MediumDesc shadedBand()
{
    MediumDesc m = withTf("0:0.9,0.5,0.2,0;1.1:0.9,0.5,0.2,0;1.1001:0.9,0.5,0.2,5;1.3:0.9,0.5,0.2,5;1.31:0.9,0.5,0.2,0");
    m.shading.on = true;
    m.shading.ambient = 0.15;
    m.shading.diffuse = 0.6;
    m.shading.specular = 0.4;
    m.shading.shininess = 8;
    return m;
}

// A slab of constant density rho, thickness L voxels (z in [0, L)), voxel size 1, 400 voxels wide in x and y.
inline Volume slab(float rho, int L)
{
    GridBuilder b(1.0);
    b.fillBox({-200, -200, 0}, {199, 199, L - 1}, rho);
    return b.build();
}

// A box of constant value v: x and y in [0, 10), z from z0 to z1 (voxels, inclusive).
inline Volume zBox(int z0, int z1, float v)
{
    GridBuilder b(1.0);
    b.fillBox({0, 0, z0}, {9, 9, z1}, v);
    return b.build();
}

// size x size pixels looking down -z onto the slab from z = 50, 20 units wide.
inline Camera orthoDown(int size)
{
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {0.3, 0.2, 50};
    cam.lookAt = {0.3, 0.2, 0};
    cam.orthoWidth = 20;
    cam.width = cam.height = size;
    cam.prepare();
    return cam;
}

// 2 x 2 pixels looking along +z through a zBox, 2 units wide.
inline Camera orthoAlongZ()
{
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {4.3, 4.6, -20};
    cam.lookAt = {4.3, 4.6, 0};
    cam.orthoWidth = 2;
    cam.width = cam.height = 2;
    cam.prepare();
    return cam;
}

} // namespace brume::test
