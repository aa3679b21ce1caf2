// The hierarchical DDA against brute force: the same optical depth and the same non-empty intervals as an
// independent walk over every cell (plane crossings sorted, no hierarchy, no skipping) and as a tiny-step
// march, on random sparse grids and on the rays that break careless traversals.
#include "brume/render/integrator.h"
#include "brume/traverse/hdda.h"
#include "brume/volume/builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace brume;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

struct Segment { double t0, t1, integral; };

// Records every segment the walk hands out, with its exact density integral.
struct RecordingVisitor {
    const CellRay& r;
    bool trilinear;
    std::vector<Segment> segs;
    bool constant(double t0, double t1, float v)
    {
        segs.push_back({t0, t1, double(v) * (t1 - t0)});
        return true;
    }
    bool cell(double t0, double t1, const Coord& ijk, const float* c)
    {
        double integral;
        if (!trilinear) {
            integral = double(c[0]) * (t1 - t0);
        } else {
            auto f = [&](double t) {
                glm::dvec3 u = r.o + t * r.d - glm::dvec3(ijk.x, ijk.y, ijk.z);
                double v = 0;
                for (int k = 0; k < 8; ++k)
                    v += c[k] * ((k & 4) ? u.x : 1 - u.x) * ((k & 2) ? u.y : 1 - u.y) * ((k & 1) ? u.z : 1 - u.z);
                return v;
            };
            integral = (t1 - t0) * (f(t0) + 4 * f(0.5 * (t0 + t1)) + f(t1)) / 6;
        }
        segs.push_back({t0, t1, integral});
        return true;
    }
};

// Trilinear density in cell c at local position u in [0, 1]^3, from voxel lookups only (no aprons, no ranges).
double trilinearInCell(const DensityTree& tree, const Coord& c, const glm::dvec3& u)
{
    double v = 0;
    for (int k = 0; k < 8; ++k)
        v += tree.valueAt({c.x + (k >> 2), c.y + ((k >> 1) & 1), c.z + (k & 1)}) * ((k & 4) ? u.x : 1 - u.x) *
             ((k & 2) ? u.y : 1 - u.y) * ((k & 1) ? u.z : 1 - u.z);
    return v;
}

// Density at a cell-space point.
double bruteDensity(const DensityTree& tree, bool trilinear, const glm::dvec3& q)
{
    Coord i{int(std::floor(q.x)), int(std::floor(q.y)), int(std::floor(q.z))};
    if (!trilinear) return tree.valueAt(i);
    return trilinearInCell(tree, i, q - glm::dvec3(i.x, i.y, i.z));
}

// Brute force: every plane crossing of the density box, sorted; each piece between two crossings lies in one
// cell, found from its midpoint, and is integrated exactly (Simpson is exact on the cubic).
double bruteIntegral(const DensityTree& tree, bool trilinear, const CellRay& r, double ta, double tb)
{
    if (!tree.hasDensity()) return 0;
    glm::dvec3 lo(tree.densityMin.x, tree.densityMin.y, tree.densityMin.z);
    glm::dvec3 hi(tree.densityMax.x + 1.0, tree.densityMax.y + 1.0, tree.densityMax.z + 1.0);
    if (trilinear) lo -= 1.0;
    if (!clipToBox(r, lo, hi, ta, tb)) return 0;
    std::vector<double> ts{ta, tb};
    for (int a = 0; a < 3; ++a) {
        if (r.d[a] == 0) continue;
        for (double p = lo[a]; p <= hi[a]; p += 1.0) {
            double t = (p - r.o[a]) / r.d[a];
            if (t > ta && t < tb) ts.push_back(t);
        }
    }
    std::sort(ts.begin(), ts.end());
    double sum = 0;
    for (size_t k = 0; k + 1 < ts.size(); ++k) {
        double t0 = ts[k], t1 = ts[k + 1];
        if (!(t1 > t0)) continue;
        double tm = 0.5 * (t0 + t1);
        glm::dvec3 pm = r.o + tm * r.d;
        Coord c{int(std::floor(pm.x)), int(std::floor(pm.y)), int(std::floor(pm.z))};
        // Evaluate inside the midpoint's cell so that the piece's ends use that cell's corners.
        auto f = [&](double t) {
            glm::dvec3 q = r.o + t * r.d;
            if (!trilinear) return double(tree.valueAt(c));
            q = glm::clamp(q, glm::dvec3(c.x, c.y, c.z), glm::dvec3(c.x + 1.0, c.y + 1.0, c.z + 1.0));
            return trilinearInCell(tree, c, q - glm::dvec3(c.x, c.y, c.z));
        };
        sum += (t1 - t0) * (f(t0) + 4 * f(tm) + f(t1)) / 6;
    }
    return sum;
}

// A random sparse grid: scattered voxels, small dense clusters, leaf-sized and lower-node-sized tiles.
Volume randomGrid(uint32_t seed, Coord offset)
{
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> pos(-150, 150);
    std::uniform_real_distribution<float> val(0.01f, 2.f);
    GridBuilder b(1.0);
    for (int i = 0; i < 300; ++i) b.setVoxel({offset.x + pos(rng), offset.y + pos(rng), offset.z + pos(rng)}, val(rng));
    for (int c = 0; c < 6; ++c) {
        Coord o{offset.x + pos(rng), offset.y + pos(rng), offset.z + pos(rng)};
        for (int x = 0; x < 12; ++x)
            for (int y = 0; y < 12; ++y)
                for (int z = 0; z < 12; ++z)
                    if (rng() % 3) b.setVoxel({o.x + x, o.y + y, o.z + z}, val(rng));
    }
    for (int t = 0; t < 4; ++t) b.setTile(1, {offset.x + pos(rng), offset.y + pos(rng), offset.z + pos(rng)}, val(rng));
    b.setTile(2, {offset.x + 130, offset.y - 140, offset.z + 10}, 0.5f);
    return b.build();
}

struct TestRay { CellRay r; double tmin, tmax; std::string what; };

std::vector<TestRay> testRays(const DensityTree& tree, uint32_t seed)
{
    std::vector<TestRay> rays;
    glm::dvec3 lo(tree.densityMin.x, tree.densityMin.y, tree.densityMin.z);
    glm::dvec3 hi(tree.densityMax.x + 1, tree.densityMax.y + 1, tree.densityMax.z + 1);
    glm::dvec3 c = 0.5 * (lo + hi);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int i = 0; i < 60; ++i) {
        glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        glm::dvec3 o = c + glm::dvec3(u(rng), u(rng), u(rng)) * 0.6 * (hi - lo) - d * 400.0;
        rays.push_back({{o, d}, 0, kInf, "random"});
    }
    for (int i = 0; i < 20; ++i) {  // starting inside, finite end
        glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        glm::dvec3 o = c + glm::dvec3(u(rng), u(rng), u(rng)) * 0.4 * (hi - lo);
        rays.push_back({{o, d}, 0, 150.0, "inside"});
    }
    // Along node faces, edges and through corners, with +0 and -0 components.
    glm::dvec3 f(std::floor(c.x / 8) * 8, std::floor(c.y / 8) * 8, std::floor(c.z / 8) * 8);
    for (double zero : {0.0, -0.0}) {
        for (double s : {1.0, -1.0}) {
            rays.push_back({{{f.x, f.y + 3.25, lo.z - 10}, {zero, zero, s}}, -kInf, kInf, "on face x"});
            rays.push_back({{{f.x, f.y, lo.z - 10}, {zero, zero, s}}, -kInf, kInf, "on edge xy"});
            rays.push_back({{{lo.x - 10, f.y, f.z}, {s, zero, zero}}, -kInf, kInf, "on edge yz"});
            rays.push_back({{{f.x + 128 - f.x, f.y + 0.5, f.z}, {zero, s * 0.6, 0.8}}, -kInf, kInf, "on lower face"});
            rays.push_back({{{c.x + 0.5, c.y + 0.5, lo.z - 5}, {zero, zero, s}}, 0, kInf, "axis"});
        }
    }
    glm::dvec3 dd = glm::normalize(glm::dvec3(1, 1, 1));
    rays.push_back({{f - 200.0 * dd, dd}, 0, kInf, "through corners"});
    rays.push_back({{f + 200.0 * dd, -dd}, 0, kInf, "through corners backwards"});
    glm::dvec3 d2 = glm::normalize(glm::dvec3(1, 1, 0));
    rays.push_back({{f - 200.0 * d2, d2}, 0, kInf, "diagonal on a face"});
    return rays;
}

void checkAgainstBruteForce(const Volume& vol, uint32_t seed)
{
    for (bool tri : {false, true}) {
        for (const TestRay& tr : testRays(vol.tree, seed)) {
            RecordingVisitor vis{tr.r, tri, {}};
            WalkCounters counters;
            TreeWalker<RecordingVisitor> walker(vol.tree, tri, vis, counters);
            ASSERT_TRUE(walker.walk(tr.r, tr.tmin, tr.tmax));
            double sum = 0;
            for (size_t k = 0; k < vis.segs.size(); ++k) {
                sum += vis.segs[k].integral;
                ASSERT_LT(vis.segs[k].t0, vis.segs[k].t1) << tr.what;
                if (k) {
                    ASSERT_LE(vis.segs[k - 1].t1, vis.segs[k].t0) << tr.what << ": segments out of order";
                }
            }
            double ref = bruteIntegral(vol.tree, tri, tr.r, tr.tmin, tr.tmax);
            // Both sides sum the same exact per-cell integrals in double; only the order of additions differs.
            EXPECT_NEAR(sum, ref, 1e-9 * (1.0 + ref)) << tr.what << (tri ? " trilinear" : " nearest");

            // Intervals: a tiny-step march finds density only inside segments the walk handed out.
            if (!std::isfinite(tr.tmax) || !std::isfinite(tr.tmin)) continue;
            const double h = 0.01;
            size_t k = 0;
            for (double t = tr.tmin + 0.5 * h; t < tr.tmax; t += h) {
                if (bruteDensity(vol.tree, tri, tr.r.o + t * tr.r.d) <= 0) continue;
                while (k < vis.segs.size() && vis.segs[k].t1 < t) ++k;
                ASSERT_TRUE(k < vis.segs.size() && vis.segs[k].t0 <= t) << tr.what << ": density at t=" << t << " missed";
            }
        }
    }
}

} // namespace

TEST(Hdda, MatchesBruteForceOnRandomSparseGrids)
{
    for (uint32_t seed = 1; seed <= 4; ++seed) {
        Volume vol = randomGrid(seed, {0, 0, 0});
        checkAgainstBruteForce(vol, seed);
    }
}

TEST(Hdda, MatchesBruteForceAMillionVoxelsFromTheOrigin)
{
    Volume vol = randomGrid(7, {1000003, -1000000, 999989});
    checkAgainstBruteForce(vol, 7);
}

TEST(Hdda, MatchesBruteForceWhereDataStartsAtNodeBoundaries)
{
    // Voxels just on the +side of leaf, lower, upper and root boundaries with nothing below them: the
    // trilinear filter's dual cells reach into the empty -side nodes, which the walk must still visit.
    GridBuilder b(1.0);
    for (int base : {8, 128, 4096, 8192 + 4096}) {
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
                for (int z = 0; z < 3; ++z) b.setVoxel({base + x, base + y, base + z}, 1.0f + float(x + y + z));
    }
    b.setTile(1, {4096 + 64, 4096, 4096}, 2.0f);
    Volume vol = b.build();
    for (bool tri : {false, true}) {
        for (int base : {8, 128, 4096, 8192 + 4096}) {
            for (glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, -1),
                                 glm::normalize(glm::dvec3(1, 1, 1)), glm::normalize(glm::dvec3(-1, -1, -1)),
                                 glm::normalize(glm::dvec3(1, 0.5, 0.25))}) {
                glm::dvec3 target(base + 0.75, base + 0.6, base + 0.35);
                CellRay r{target - 50.0 * d, d};
                RecordingVisitor vis{r, tri, {}};
                WalkCounters counters;
                TreeWalker<RecordingVisitor> walker(vol.tree, tri, vis, counters);
                walker.walk(r, 0, kInf);
                double sum = 0;
                for (auto& sg : vis.segs) sum += sg.integral;
                double ref = bruteIntegral(vol.tree, tri, r, 0, kInf);
                EXPECT_GT(ref, 0.5);
                EXPECT_NEAR(sum, ref, 1e-9 * (1 + ref)) << base << (tri ? " trilinear" : " nearest") << " d=" << d.x
                                                        << "," << d.y << "," << d.z;
            }
        }
    }
}

TEST(Hdda, TinyStepMarchAgreesWithExactIntegral)
{
    // Independent of the plane-crossing brute force: a midpoint march with step h converges to the exact
    // integral, at first order across the nearest filter's jumps and at second order for the trilinear one.
    Volume vol = randomGrid(11, {0, 0, 0});
    auto rays = testRays(vol.tree, 11);
    for (bool tri : {false, true}) {
        for (size_t i = 0; i < 20; ++i) {
            const TestRay& tr = rays[i];
            double ta = tr.tmin, tb = 1000.0;
            glm::dvec3 lo(vol.tree.densityMin.x - 1, vol.tree.densityMin.y - 1, vol.tree.densityMin.z - 1);
            glm::dvec3 hi(vol.tree.densityMax.x + 1, vol.tree.densityMax.y + 1, vol.tree.densityMax.z + 1);
            if (!clipToBox(tr.r, lo, hi, ta, tb)) continue;
            double h = 0.002, march = 0;
            for (double t = ta + 0.5 * h; t < tb; t += h) march += bruteDensity(vol.tree, tri, tr.r.o + t * tr.r.d) * h;
            RecordingVisitor vis{tr.r, tri, {}};
            WalkCounters counters;
            TreeWalker<RecordingVisitor> walker(vol.tree, tri, vis, counters);
            walker.walk(tr.r, ta, tb);
            double exact = 0, length = 0;
            for (auto& s : vis.segs) {
                exact += s.integral;
                length += s.t1 - s.t0;
            }
            // Nearest: each segment end is at most one jump of at most 2 (the largest value), costing h/2 * 2.
            // Trilinear: the density is continuous; the midpoint rule errs by at most length * h^2 / 24 *
            // max|rho''| inside cells (|rho''| <= 42 along a unit ray for corner values in [0, 2]) and by
            // h^2 / 8 * |jump of rho'| <= 0.9 h^2 at each cell face (|grad rho| <= 2 sqrt 3).
            const double tol = tri ? h * h * (1.75 * length + 0.9 * double(vis.segs.size() + 1)) : double(vis.segs.size() + 1) * h;
            EXPECT_NEAR(march, exact, tol + 1e-9) << i;
        }
    }
}

TEST(Hdda, EmptyGridVisitsNothingAndTerminates)
{
    GridBuilder b(1.0);
    Volume vol = b.build();
    EXPECT_FALSE(vol.tree.hasDensity());
    CellRay r{{0.5, 0.5, -100}, {0, 0, 1}};
    RecordingVisitor vis{r, true, {}};
    WalkCounters counters;
    TreeWalker<RecordingVisitor> walker(vol.tree, true, vis, counters);
    EXPECT_TRUE(walker.walk(r, -kInf, kInf));
    EXPECT_TRUE(vis.segs.empty());
}

TEST(Hdda, NaNRayTerminates)
{
    Volume vol = randomGrid(3, {0, 0, 0});
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CellRay r{{nan, 0, 0}, {1, nan, 0}};
    RecordingVisitor vis{r, true, {}};
    WalkCounters counters;
    TreeWalker<RecordingVisitor> walker(vol.tree, true, vis, counters);
    walker.walk(r, 0, kInf);  // must return (a hang fails by the test's timeout)
    // A NaN ray meets no box: no segment, no cell, nothing handed to the integrator.
    EXPECT_TRUE(vis.segs.empty());
    EXPECT_EQ(counters.cells, 0u);
}

TEST(Hdda, TilesAtEveryLevelAreIntegratedInClosedForm)
{
    // A constant region made only of tiles: the walk hands out a few constant segments, not voxel cells.
    GridBuilder b(1.0);
    b.setTile(2, {0, 0, 0}, 0.25f);  // one lower-node tile, 128^3 voxels
    Volume vol = b.build();
    for (bool tri : {false, true}) {
        CellRay r{{64.25, 64.5, -50}, {0, 0, 1}};
        RecordingVisitor vis{r, tri, {}};
        WalkCounters counters;
        TreeWalker<RecordingVisitor> walker(vol.tree, tri, vis, counters);
        walker.walk(r, 0, kInf);
        double sum = 0;
        for (auto& s : vis.segs) sum += s.integral;
        // Nearest: 128 voxels of 0.25. Trilinear: the density ramps from 0 at cell -1 to 0.25 at 0 and back
        // from 127 to 128, which integrates to the same 128 * 0.25.
        EXPECT_NEAR(sum, 32.0, 1e-12) << tri;
        EXPECT_LT(vis.segs.size(), 40u) << "the interior should be constant segments";
    }
}
