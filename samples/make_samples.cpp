// Writes the sample volumes into a folder:
//   cloud.vdb   fractal noise inside a sphere, 256^3 voxels (the default sample)
//   box.vdb     a constant-density box, 64 x 48 x 32 voxels
//   sphere.vdb  a fog sphere of radius 40 voxels with a smooth edge
//   fire.vdb    a flame: smoke density and a temperature grid in Kelvin
//   blobs.vdb   six soft blobs spread over a 3000^3-voxel domain (eight root nodes), almost all of it empty
// Usage: brume_samples OUTDIR [--cloud-size N]   (N: cloud resolution, default 256)
#include "brume/core/error.h"
#include "brume/volume/builder.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

using namespace brume;

namespace {

uint32_t hash3(int x, int y, int z, uint32_t seed)
{
    uint32_t h = seed ^ (uint32_t(x) * 0x8da6b343u) ^ (uint32_t(y) * 0xd8163841u) ^ (uint32_t(z) * 0xcb1ab31fu);
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

double smooth(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// Gradient noise in about [-1, 1].
double gradientNoise(double x, double y, double z, uint32_t seed)
{
    int ix = int(std::floor(x)), iy = int(std::floor(y)), iz = int(std::floor(z));
    double fx = x - ix, fy = y - iy, fz = z - iz;
    auto grad = [&](int dx, int dy, int dz) {
        uint32_t h = hash3(ix + dx, iy + dy, iz + dz, seed);
        double gx = double(h & 0xff) / 127.5 - 1.0, gy = double((h >> 8) & 0xff) / 127.5 - 1.0,
               gz = double((h >> 16) & 0xff) / 127.5 - 1.0;
        return gx * (fx - dx) + gy * (fy - dy) + gz * (fz - dz);
    };
    double u = smooth(fx), v = smooth(fy), w = smooth(fz);
    auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    return lerp(lerp(lerp(grad(0, 0, 0), grad(0, 0, 1), w), lerp(grad(0, 1, 0), grad(0, 1, 1), w), v),
                lerp(lerp(grad(1, 0, 0), grad(1, 0, 1), w), lerp(grad(1, 1, 0), grad(1, 1, 1), w), v), u);
}

double fbm(double x, double y, double z)
{
    double sum = 0, amp = 0.5, freq = 1;
    for (int o = 0; o < 5; ++o) {
        sum += amp * gradientNoise(x * freq, y * freq, z * freq, 1234u + uint32_t(o));
        amp *= 0.5;
        freq *= 2.03;
    }
    return sum;
}

void makeCloud(const std::string& path, int n)
{
    GridBuilder b(2.56 / n);  // 2.56 world units across whatever the resolution
    std::vector<float> dense(size_t(n) * n * n);
    const double r0 = 0.45 * n;
    tbb::parallel_for(0, n, [&](int x) {
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z) {
                double px = (x + 0.5) / n - 0.5, py = (y + 0.5) / n - 0.5, pz = (z + 0.5) / n - 0.5;
                double r = std::sqrt(px * px + py * py + pz * pz) * n / r0;  // 1 at the sphere's surface
                double d = 0.0;
                if (r < 1.0) {
                    double edge = std::min(1.0, (1.0 - r) / 0.3);  // fades out over the outer 30% of the radius
                    d = std::clamp((fbm(px * 6 + 10, py * 6, pz * 6) + 0.6 * (1.0 - r) - 0.12) * 3.0, 0.0, 1.0) *
                        edge * edge * (3 - 2 * edge);
                }
                dense[(size_t(x) * n + y) * n + z] = float(d);
            }
    });
    for (int x = 0; x < n; ++x)
        for (int y = 0; y < n; ++y)
            for (int z = 0; z < n; ++z) {
                float v = dense[(size_t(x) * n + y) * n + z];
                if (v > 0.f) b.setVoxel({x - n / 2, y - n / 2, z - n / 2}, v);
            }
    b.write(path, "density");
}

void makeBox(const std::string& path)
{
    GridBuilder b(0.05);
    b.fillBox({-32, -24, -16}, {31, 23, 15}, 1.0f);
    b.write(path, "density");
}

void makeSphere(const std::string& path)
{
    GridBuilder b(0.05);
    const int r = 40;
    for (int x = -r - 2; x <= r + 2; ++x)
        for (int y = -r - 2; y <= r + 2; ++y)
            for (int z = -r - 2; z <= r + 2; ++z) {
                double d = std::sqrt(double(x * x + y * y + z * z));
                double v = std::clamp((r - d) / 3.0, 0.0, 1.0);  // a 3-voxel ramp at the surface
                if (v > 0) b.setVoxel({x, y, z}, float(v));
            }
    b.write(path, "density");
}

void makeBlobs(const std::string& path)
{
    GridBuilder b(1.0);
    // Spread across the origin on every axis, so the blobs live in eight different root nodes.
    const int centres[6][3] = {{-1400, -900, -1200}, {1300, 200, 900},   {-300, 1400, 600},
                               {900, -1300, -500},   {1450, 1450, 1450}, {-1000, -200, 1300}};
    for (const auto& c : centres) {
        const int r = 48;
        for (int x = -r; x <= r; ++x)
            for (int y = -r; y <= r; ++y)
                for (int z = -r; z <= r; ++z) {
                    double d = std::sqrt(double(x * x + y * y + z * z)) / r;
                    if (d < 1.0) b.setVoxel({c[0] + x, c[1] + y, c[2] + z}, float(1.0 - d * d));
                }
    }
    b.write(path, "density");
}

// A flame: a tapering column of turbulent noise, with smoke density and a temperature grid (K) that is
// hottest low in the core.
void makeFire(const std::string& path)
{
    const double vs = 0.02;
    GridBuilder density(vs), temperature(vs);
    const int r = 40, h = 160;
    for (int x = -r; x <= r; ++x)
        for (int y = 0; y < h; ++y)
            for (int z = -r; z <= r; ++z) {
                double fy = double(y) / h;
                double radius = r * (1.0 - 0.7 * fy);
                double d = std::sqrt(double(x * x + z * z)) / radius;
                double n = fbm(x * 0.06, y * 0.04 - 3.0, z * 0.06);
                double shape = 1.0 - d + 0.6 * n;
                if (shape <= 0.0) continue;
                double core = std::clamp(shape * (1.2 - fy), 0.0, 1.0);
                density.setVoxel({x, y, z}, float(0.15 + 0.5 * std::clamp(shape, 0.0, 1.0) * fy));
                if (core > 0.05) temperature.setVoxel({x, y, z}, float(800.0 + 2200.0 * core));
            }
    GridBuilder::writeGrids(path, {{"density", &density}, {"temperature", &temperature}});
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2 || std::string(argv[1]) == "--help") {
        std::fprintf(stderr, "usage: brume_samples OUTDIR [--cloud-size N]\n");
        return argc < 2 ? 2 : 0;
    }
    std::string dir = argv[1];
    int n = 256;
    if (argc == 4 && std::string(argv[2]) == "--cloud-size") n = std::atoi(argv[3]);
    if (n < 8 || n > 1024) {
        std::fprintf(stderr, "brume_samples: --cloud-size must be in [8, 1024]\n");
        return 2;
    }
    try {
        makeCloud(dir + "/cloud.vdb", n);
        makeBox(dir + "/box.vdb");
        makeSphere(dir + "/sphere.vdb");
        makeBlobs(dir + "/blobs.vdb");
        makeFire(dir + "/fire.vdb");
    } catch (const Error& e) {
        std::fprintf(stderr, "brume_samples: %s\n", e.what());
        return 1;
    }
    return 0;
}
