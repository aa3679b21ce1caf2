// The GPU raycaster against the CPU renderer on whatever OpenGL device EGL finds (Mesa's llvmpipe in CI):
// the samples, every real file of ../shared/data/vdb, closed forms, the transfer function's march, lit
// frames through the light lattices, the half-float atlas, and the tree as the shader reads it. Where no
// context can be made a test skips, and fails under CI=true.
#include "brume/convert/convert.h"
#include "brume/core/error.h"
#include "brume/gpu/gpu.h"
#include "brume/render/renderer.h"
#include "brume/scene/transfer.h"
#include "brume/volume/builder.h"
#include "brume/volume/volume.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

namespace brume {
namespace {

namespace fs = std::filesystem;

bool underCi()
{
    const char* c = std::getenv("CI");
    return c && std::string(c) == "true";
}

// The GPU renderer for a plan, or null with the reason (a test skips on it, or fails under CI).
std::unique_ptr<GpuRenderer> makeGpu(const RenderPlan& plan, std::string& why, GpuOptions opts = {})
{
    try {
        return std::make_unique<GpuRenderer>(plan, opts);
    } catch (const UsageError& e) {
        why = e.what();
        return nullptr;
    }
}
#define GPU_OR_SKIP(var, plan, ...)                                                          \
    std::string why_##var;                                                                   \
    auto var = makeGpu(plan, why_##var, ##__VA_ARGS__);                                      \
    if (!var) {                                                                              \
        if (underCi()) FAIL() << "no GPU context under CI=true: " << why_##var;              \
        GTEST_SKIP() << why_##var;                                                           \
    }

double maxDifference(const Image& a, const Image& b)
{
    EXPECT_EQ(a.rgba.size(), b.rgba.size());
    double worst = 0.0;
    for (size_t i = 0; i < a.rgba.size() && i < b.rgba.size(); ++i) worst = std::max(worst, double(std::abs(a.rgba[i] - b.rgba[i])));
    return worst;
}

bool blank(const Image& img)
{
    float lo = img.rgba[3], hi = img.rgba[3];
    for (size_t i = 3; i < img.rgba.size(); i += 4) {
        lo = std::min(lo, img.rgba[i]);
        hi = std::max(hi, img.rgba[i]);
    }
    return hi - lo < 1e-3f;
}

// How far float on the GPU may be from double on the CPU for a ray crossing at most `cells` cells. Each
// segment composites in float: its optical depth, exp, the emission's expm1 and the products round to a few
// ulps (2^-24 relative) of values at most max(1, e/sigma) (T <= 1, L <= e/sigma); the walk's boundaries
// round to an ulp of their cell coordinate, which changes nothing to first order where the value is
// continuous (trilinear) and moves at most one ulp of depth per face where it jumps (nearest). 16 roundings
// a cell bound all of it; the errors add at worst linearly along the ray.
double floatTolerance(double cells, double emissionOverSigma)
{
    return 16.0 * 0x1.0p-24 * cells * std::max(1.0, emissionOverSigma);
}

// The largest number of cells a ray crosses in the volume's density box (3 sides' worth).
double cellsAcross(const Volume& v)
{
    const DensityTree& t = v.tree;
    return 3.0 * (2.0 + std::max({t.densityMax.x - t.densityMin.x, t.densityMax.y - t.densityMin.y, t.densityMax.z - t.densityMin.z}));
}

Camera viewOf(const Volume& vol, int w, int h)
{
    glm::dvec3 lo, hi;
    vol.densityBoundsWorld(true, lo, hi);
    Camera cam = frameBox(lo, hi, CameraType::Perspective, 40.0, w, h);
    cam.eye += glm::dvec3(0.31, 0.17, 0.0) * glm::length(hi - lo);  // oblique: rays cross faces of all three axes
    cam.prepare();
    return cam;
}

// A medium with an optical depth of about 5 across the volume and emission e = 0.7 sigma.
MediumDesc chosenMedium(const Volume& vol)
{
    const ChosenCoefficients c = chooseCoefficients(vol, true, false);
    MediumDesc m;
    m.sigmaA = glm::dvec3(c.sigmaT > 0.0 ? c.sigmaT : 1.0) * glm::dvec3(1.0, 0.8, 0.6);
    m.emission = 0.7 * m.sigmaA;
    m.coefficientsGiven = true;
    return m;
}

// Grey absorption sigma and emission e per unit value.
MediumDesc grey(double sigma, double e)
{
    MediumDesc m;
    m.sigmaA = glm::dvec3(sigma);
    m.emission = glm::dvec3(e);
    m.coefficientsGiven = true;
    return m;
}

struct Pair {
    Image cpu, gpu;
    bool rendered = false;
};

// The same frame on both: the CPU's renderFrame and the GPU raycaster.
Pair both(const LoadedScene& scene, const Camera& cam, std::string& why, GpuOptions opts = {})
{
    Pair p;
    RenderPlan plan = makePlan(scene);
    FilmDesc film;
    film.background = {0.1, 0.2, 0.3, 0.5};
    RenderStats s;
    p.cpu = renderFrame(cam, plan, film, {2, false}, s);
    auto gpu = makeGpu(plan, why, opts);
    if (!gpu) return p;
    p.gpu = gpu->render(cam, film, s);
    p.rendered = true;
    return p;
}
#define BOTH_OR_SKIP(var, scene, cam, ...)                                                   \
    std::string why_##var;                                                                   \
    Pair var = both(scene, cam, why_##var, ##__VA_ARGS__);                                   \
    if (!var.rendered) {                                                                     \
        if (underCi()) FAIL() << "no GPU context under CI=true: " << why_##var;              \
        GTEST_SKIP() << why_##var;                                                           \
    }

class Samples : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        dir = fs::temp_directory_path() / ("brume_gpu_samples_" + std::to_string(::getpid()));
        fs::create_directories(dir);
        ASSERT_EQ(std::system((std::string(BRUME_SAMPLES_EXE) + " " + dir.string() + " >/dev/null").c_str()), 0);
    }
    static void TearDownTestSuite() { fs::remove_all(dir); }
    static fs::path dir;
};
fs::path Samples::dir;

TEST_F(Samples, ExactAndMarchedFramesAgreeWithTheCpu)
{
    for (const char* name : {"cloud", "box", "blobs", "sphere", "fire"}) {
        const Volume vol = loadVolume((dir / (std::string(name) + ".vdb")).string(), "");
        const MediumDesc m = chosenMedium(vol);
        const Camera cam = viewOf(vol, 40, 30);
        for (int variant = 0; variant < 3; ++variant) {
            IntegratorDesc integ;
            integ.filter = variant == 1 ? Filter::Nearest : Filter::Trilinear;
            if (variant == 2) integ.type = IntegratorType::March, integ.step = 0.5;
            SCOPED_TRACE(std::string(name) + " variant " + std::to_string(variant));
            BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {}, integ), cam);
            EXPECT_FALSE(blank(p.cpu));
            EXPECT_LE(maxDifference(p.cpu, p.gpu), floatTolerance(cellsAcross(vol) / (variant == 2 ? 0.5 : 1.0), 0.7));
        }
    }
}

// The lit march through the light lattices, GPU against the CPU's cache at the same stride built the same
// way (an exact walk from every lattice point): a scattering medium of albedo sigma_s / (sigma_a + sigma_s),
// lit by one directional light of `intensity`, whose radiance is at most that (scaled so in the tolerance).
void expectLitMarchAgrees(const Volume& vol, double sigmaA, double sigmaS, double g, const glm::dvec3& toward, double intensity,
                          int stride, int w, int h)
{
    MediumDesc m;
    m.sigmaA = glm::dvec3(sigmaA);
    m.sigmaS = glm::dvec3(sigmaS);
    m.g = g;
    m.coefficientsGiven = true;
    LightDesc light;
    light.direction = glm::normalize(toward);
    light.intensity = intensity;
    IntegratorDesc integ;
    integ.type = IntegratorType::March;
    integ.shadowCache = true;
    integ.shadowCacheStride = stride;
    integ.shadowCacheBuild = CacheBuild::Rays;
    const Camera cam = viewOf(vol, w, h);
    BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {light}, integ), cam);
    EXPECT_FALSE(blank(p.cpu));
    EXPECT_LE(maxDifference(p.cpu, p.gpu), floatTolerance(cellsAcross(vol), intensity));
}

TEST_F(Samples, LitMarchThroughTheLightLatticeAgreesWithTheCpuCache)
{
    expectLitMarchAgrees(loadVolume((dir / "cloud.vdb").string(), ""), 0.5, 9.0, 0.6, {-0.75, -0.35, -0.56}, 25.0, 4, 32, 18);
}

// The same through a volume placed off the origin, rotated and scaled: the light lattice's points go from
// index to world and back, so a lattice read at the wrong place shows only where the transform translates.
TEST(Gpu, LitMarchOfAPlacedVolumeAgreesWithTheCpuCache)
{
    GridBuilder b(1.0);
    const glm::dmat4 placed = glm::translate(glm::dmat4(1.0), glm::dvec3(31.0, -12.5, 7.25)) *
                              glm::rotate(glm::dmat4(1.0), 0.6, glm::normalize(glm::dvec3(1.0, 2.0, 0.5))) *
                              glm::scale(glm::dmat4(1.0), glm::dvec3(0.5, 0.7, 0.4));
    b.setTransform(placed);
    for (int x = -12; x <= 12; ++x)
        for (int y = -12; y <= 12; ++y)
            for (int z = -12; z <= 12; ++z) {
                const double r = std::sqrt(double(x * x + y * y + z * z));
                if (r < 12.0) b.setVoxel({x, y, z}, float((1.0 - r / 12.0) * (0.6 + 0.4 * std::sin(0.7 * x + 0.3 * y))));
            }
    expectLitMarchAgrees(b.build(), 0.2, 3.0, 0.4, {-0.5, -0.7, -0.3}, 10.0, 2, 32, 24);
}

TEST(Gpu, ConstantBoxHasTheClosedFormAlpha)
{
    // A 10x10x10 box of density 0.5 (leaves and tiles) seen along z: alpha = 1 - exp(-sigma rho L) exactly.
    GridBuilder b(1.0);
    b.fillBox({0, 0, 0}, {9, 9, 9}, 0.5f);
    const Volume vol = b.build();
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.eye = {4.5, 4.5, 40};
    cam.lookAt = {4.5, 4.5, 0};
    cam.orthoWidth = 6;
    cam.width = cam.height = 8;
    cam.prepare();
    for (Filter f : {Filter::Nearest, Filter::Trilinear}) {
        MediumDesc m;
        m.sigmaA = glm::dvec3(0.3);
        m.coefficientsGiven = true;
        IntegratorDesc integ;
        integ.filter = f;
        RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, integ));
        GPU_OR_SKIP(gpu, plan);
        RenderStats s;
        const Image img = gpu->render(cam, FilmDesc{}, s);
        // Trilinear: the box's voxels span 9 units between centres plus half a voxel of falling density at
        // each face, whose integral is the same half voxel at full density: L = 10 either way.
        const double want = 1.0 - std::exp(-0.3 * 0.5 * 10.0);
        for (size_t i = 3; i < img.rgba.size(); i += 4)
            EXPECT_NEAR(img.rgba[i], want, 4e-7) << "pixel " << i / 4;  // a few float roundings of 0.78
    }
}

TEST(Gpu, RealFilesAgreeWithTheCpu)
{
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(BRUME_SHARED_DATA)) {
        const std::string path = e.path().string();
        if (e.path().extension() != ".vdb" && e.path().extension() != ".nvdb") continue;
        SCOPED_TRACE(path);
        const Volume vol = readVolume(path, "", InputOptions{});
        const MediumDesc m = chosenMedium(vol);
        const Camera cam = viewOf(vol, 32, 24);
        for (Filter f : {Filter::Trilinear, Filter::Nearest}) {
            IntegratorDesc integ;
            integ.filter = f;
            BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {}, integ), cam);
            EXPECT_LE(maxDifference(p.cpu, p.gpu), floatTolerance(cellsAcross(vol), 0.7));
        }
        ++files;
    }
    EXPECT_GE(files, 8u);
}

// A dense 40^3 field of smooth blobs for transfer functions (values 0..1, none empty inside).
Volume blobField()
{
    GridBuilder b(1.0);
    for (int x = 0; x < 40; ++x)
        for (int y = 0; y < 40; ++y)
            for (int z = 0; z < 40; ++z) {
                const double v = 0.5 + 0.25 * std::sin(0.3 * x) * std::cos(0.23 * y) + 0.25 * std::sin(0.17 * z + 0.1 * x);
                b.setVoxel({x, y, z}, float(std::clamp(v, 0.0, 1.0)));
            }
    return b.build();
}

TEST(Gpu, TransferFunctionMarchAgreesWithTheCpuMarch)
{
    const Volume vol = blobField();
    const Camera cam = viewOf(vol, 32, 24);
    // Opacity as extinction, a colormap (relative values), and opacity per unit distance (VTK's).
    for (const char* spec : {"0:0,0,0,0;0.4:0.2,0.5,1,0.05;0.6:1,0.8,0.2,0.4;1:1,1,1,0.02", "viridis", "0:0,0,0,0;0.5:1,0.5,0.2,0.3;1:1,1,1,0.6"}) {
        MediumDesc m;
        m.transfer = parseTransferFunction(spec, "test");
        if (spec[0] == '0' && std::string(spec).find("0.6;") == std::string::npos) m.transfer->unitDistance = 2.0;
        IntegratorDesc integ;
        integ.type = IntegratorType::March;
        integ.step = 0.5;
        SCOPED_TRACE(spec);
        BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {}, integ), cam);
        EXPECT_FALSE(blank(p.cpu));
        // Colours are at most 1 (L <= max colour): e/sigma is 1 here.
        EXPECT_LE(maxDifference(p.cpu, p.gpu), floatTolerance(cellsAcross(vol) / 0.5, 1.0));
    }
}

TEST_F(Samples, ProjectionsAgreeWithTheCpu)
{
    // Maximum, minimum and average, grey and through a transfer function, both filters. The value found is
    // the CPU's to float rounding: at a critical point the cubic is flat (a float error in its place moves
    // the value by its square), at a cell's end by the end's place (below).
    const Volume vol = loadVolume((dir / "cloud.vdb").string(), "");
    const Camera cam = viewOf(vol, 32, 24);
    for (Blend blend : {Blend::Maximum, Blend::Minimum, Blend::Average})
        for (Filter f : {Filter::Trilinear, Filter::Nearest})
            for (bool tf : {false, true}) {
                MediumDesc m;
                if (tf) m.transfer = parseTransferFunction("0:0,0,0,0;0.3:0.2,0.4,1,0.3;1:1,0.9,0.6,1", "test");
                IntegratorDesc integ;
                integ.blend = blend;
                integ.filter = f;
                SCOPED_TRACE(std::to_string(int(blend)) + (f == Filter::Nearest ? " nearest" : " trilinear") + (tf ? " tf" : " grey"));
                BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {}, integ), cam);
                if (!tf) {
                    EXPECT_FALSE(blank(p.cpu));  // grey is opaque wherever a ray meets data
                }
                // The average sums a ray's cells in float: the float tolerance. An extreme at a cell's end
                // moves with the end's place, which float puts within an ulp of the largest cell coordinate
                // the ray reaches (the box's 115 plus its length, 693 cells), at a slope of at most the
                // value range (1) per cell: 4 ulps of 808.
                const double extreme = 4.0 * 0x1.0p-24 * 808.0;
                EXPECT_LE(maxDifference(p.cpu, p.gpu), blend == Blend::Average ? floatTolerance(cellsAcross(vol), 1.0) : extreme);
            }
}

TEST(Gpu, ProjectionFindsAMaximumInsideACell)
{
    // One dual cell with 0 at two opposite corners and 1 at the six others: along its main diagonal the
    // value is 1 - (1-s)^3 - s^3, 0 at both ends and 0.75 in the middle, so only the cubic's critical point
    // finds the maximum. An orthographic view down the diagonal puts the middle pixel's ray on it.
    GridBuilder b(1.0);
    for (int k = 1; k < 7; ++k) b.setVoxel({k >> 2, (k >> 1) & 1, k & 1}, 1.f);
    const Volume vol = b.build();
    Camera cam;
    cam.type = CameraType::Orthographic;
    cam.lookAt = {0.5, 0.5, 0.5};
    cam.eye = cam.lookAt + 10.0 * glm::normalize(glm::dvec3(1.0, 1.0, 1.0));
    cam.orthoWidth = 0.9;
    cam.width = cam.height = 9;
    cam.prepare();
    IntegratorDesc integ;
    integ.blend = Blend::Maximum;
    BOTH_OR_SKIP(p, LoadedScene::single(&vol, MediumDesc{}, {}, integ), cam);
    // Film background alpha 0.5 and opaque grey: the middle pixel's red is the maximum, 0.75.
    const size_t mid = (4 * 9 + 4) * 4;
    EXPECT_NEAR(p.cpu.rgba[mid], 0.75, 1e-6);
    EXPECT_NEAR(p.gpu.rgba[mid], 0.75, 1e-5);  // float, where the cubic is flat: a few ulps
    EXPECT_LE(maxDifference(p.cpu, p.gpu), 1e-5);
}

TEST(Gpu, HalfFloatAtlasStaysWithinItsRounding)
{
    const Volume vol = blobField();
    const Camera cam = viewOf(vol, 32, 24);
    const MediumDesc m = grey(0.1, 0.05);
    GpuOptions half;
    half.format = GpuFormat::R16F;
    BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {}, IntegratorDesc{}), cam, half);
    const double err = maxDifference(p.cpu, p.gpu);
    // R16F keeps 11 significant bits: every value, so every segment's depth tau, moves by at most 2^-11
    // relative; T = exp(-tau) then moves by at most 2^-11 tau exp(-tau) <= 2^-11 / e, and L (at most e/sigma
    // = 0.5 here, below 1) no more. The float tolerance comes on top.
    EXPECT_LE(err, 0x1.0p-11 / std::exp(1.0) + floatTolerance(cellsAcross(vol), 1.0));
    EXPECT_GT(err, 1e-7);  // the half floats are really used
}

TEST(Gpu, HardwareFilterAgreesOnASoftwareDevice)
{
    const Volume vol = blobField();
    const Camera cam = viewOf(vol, 32, 24);
    const MediumDesc m = grey(0.1, 0.07);
    GpuOptions hw;
    hw.fetch = GpuFetch::Hardware;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, IntegratorDesc{}));
    GPU_OR_SKIP(gpu, plan, hw);
    BOTH_OR_SKIP(p, LoadedScene::single(&vol, m, {}, IntegratorDesc{}), cam, hw);
    // llvmpipe filters with float weights: the float tolerance. A GPU's texture unit interpolates with 8-bit
    // weights (up to 2^-9 of the neighbours' spread, at most 1 here, in each value): depth moves by at most
    // 2^-9 of the ray's density integral (40 cells of at most 1 times sigma 0.1 = 4 across 3 sides: 12).
    const bool software = gpu->facts().device.find("llvmpipe") != std::string::npos;
    EXPECT_LE(maxDifference(p.cpu, p.gpu), software ? floatTolerance(cellsAcross(vol), 1.0) : 0x1.0p-9 * 12.0 * 0.1 * 3.0);
}

TEST(Gpu, ShaderReadsTheTreeAsTheCpu)
{
    // Values and ranges at voxels in and around real trees (leaves, tiles, empty space, several root
    // entries), read by the shader's own lookups, equal DensityTree's.
    for (const std::string& path : {std::string(BRUME_SHARED_DATA) + "/gaffer_sphere.vdb", std::string(BRUME_SHARED_DATA) + "/taichi_cloud.vdb"}) {
        SCOPED_TRACE(path);
        const Volume vol = loadVolume(path, "");
        RenderPlan plan = makePlan(LoadedScene::single(&vol, chosenMedium(vol), {}, IntegratorDesc{}));
        GPU_OR_SKIP(gpu, plan);
        const DensityTree& t = vol.tree;
        std::vector<Coord> cells;
        uint64_t s = 12345;
        auto next = [&](int lo, int hi) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            return lo + int((s >> 33) % uint64_t(hi - lo + 1));
        };
        for (int i = 0; i < 20000; ++i)
            cells.push_back({next(t.densityMin.x - 20, t.densityMax.x + 20), next(t.densityMin.y - 20, t.densityMax.y + 20),
                             next(t.densityMin.z - 20, t.densityMax.z + 20)});
        const std::vector<float> got = gpu->probe(cells);
        int wrong = 0, inside = 0;
        for (size_t i = 0; i < cells.size(); ++i) {
            const float* g = &got[i * 7];
            inside += t.valueAt(cells[i]) > 0.f;
            bool ok = g[0] == t.valueAt(cells[i]);
            for (int level = 1; level <= 3; ++level) {
                const Range r = t.plainRange(level, cells[i]);
                ok = ok && g[2 * level - 1] == r.lo && g[2 * level] == r.hi;
            }
            if (!ok && wrong < 3)
                ADD_FAILURE() << "voxel " << cells[i].x << "," << cells[i].y << "," << cells[i].z << ": gpu value " << g[0] << " ranges "
                              << g[1] << ".." << g[2] << " " << g[3] << ".." << g[4] << " " << g[5] << ".." << g[6] << "; cpu value "
                              << t.valueAt(cells[i]) << " ranges " << t.plainRange(1, cells[i]).lo << ".." << t.plainRange(1, cells[i]).hi
                              << " " << t.plainRange(2, cells[i]).lo << ".." << t.plainRange(2, cells[i]).hi << " "
                              << t.plainRange(3, cells[i]).lo << ".." << t.plainRange(3, cells[i]).hi;
            wrong += !ok;
        }
        EXPECT_EQ(wrong, 0);
        EXPECT_GT(inside, 1000);  // the probes reach the density, not only empty space
    }
}

TEST(Gpu, RefusesWhatItDoesNotRender)
{
    const Volume vol = blobField();
    MediumDesc m;
    m.isosurfaces.push_back(IsoSurface{});
    m.isosurfaces.back().value = 0.5;
    RenderPlan plan = makePlan(LoadedScene::single(&vol, m, {}, IntegratorDesc{}));
    try {
        gpuExplain(plan, GpuOptions{});
        FAIL() << "an isosurface frame was accepted";
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("isosurfaces"), std::string::npos) << e.what();
    }
}

} // namespace
} // namespace brume
