// Small analytic scenes the render tests share: slabs and boxes of constant density, and orthographic
// cameras looking straight along an axis through them (so every pixel's ray has a closed form).
#pragma once
#include "brume/scene/camera.h"
#include "brume/scene/scene.h"
#include "brume/volume/builder.h"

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

// A medium given by a transfer function in the inline form.
inline MediumDesc withTf(const std::string& spec)
{
    MediumDesc m;
    m.transfer = parseTransferFunction(spec, "test");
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
