#include "brume/gpu/gpu.h"
#include "brume/core/error.h"
#include "brume/scene/transfer.h"
#include "context.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace brume {
namespace {

const char kRaycastSource[] =
#include "raycast_comp.inc"
    ;
const char kFlatLayoutSource[] =
#include "flat_layout_h.inc"
    ;
const char kWalkSource[] =
#include "raycast_walk_glsl.inc"
    ;

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string mib(double bytes)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / (1024.0 * 1024.0));
    return buf;
}

[[noreturn]] void refuse(const std::string& what)
{
    throw UsageError("--device gpu does not render " + what + " yet: render this frame with --device cpu");
}

// What the GPU computes for the plan: the kernel's defines.
struct Kernel {
    bool trilinear = true, march = false, transfer = false, emission = false, lights = false;
    bool projection = false;  // RayKernel::Projection: blend 0 maximum, 1 minimum, 2 average
    int blend = 0;
};
constexpr int kMaxLights = 4;

// The lattice's stride asked for: the transmittance cache's where the plan has one, else every voxel (the
// GPU's stand-in for the CPU's exact shadow rays).
int latticeStrideFor(const RenderPlan& plan) { return plan.shadowCache ? std::max(1, plan.integrator.shadowCacheStride) : 1; }

Kernel kernelFor(const RenderPlan& plan, std::vector<std::string>* explain, const GpuOptions& opts)
{
    Kernel k;
    const IntegratorDesc& integ = plan.integrator;
    k.trilinear = integ.filter == Filter::Trilinear;
    if (plan.kernel == RayKernel::Background) {
        if (explain) explain->push_back("gpu: nothing absorbs or emits: every pixel is the background (no upload)");
        return k;
    }
    // The further parts of a plan the GPU computes (none yet: each it gains is added here).
    const std::vector<PlanPart> gpuHas;
    for (const PlanPartUse& u : planParts(plan))
        if (std::find(gpuHas.begin(), gpuHas.end(), u.part) == gpuHas.end()) refuse(u.name);
    if (plan.lights.size() > size_t(kMaxLights) && plan.scattering)
        refuse("more than " + std::to_string(kMaxLights) + " directional lights");
    k.lights = k.march = plan.scattering;
    const Layer& layer = plan.layers.at(0);
    MediumCoeffs m;
    const TransferFunction* tf = layer.medium->transfer();
    if (plan.kernel == RayKernel::Projection) {
        k.projection = true;
        k.blend = plan.projection.blend == Blend::Maximum ? 0 : plan.projection.blend == Blend::Minimum ? 1 : 2;
        k.transfer = plan.projection.transfer.has_value();
        if (explain) {
            const char* what[3] = {"largest", "smallest", "average"};
            explain->push_back(std::string("gpu: the ") + what[k.blend] + " value along each ray, exact (" +
                               (k.trilinear ? "the cubic's ends and critical points in each dual cell, eight texelFetch reads per point"
                                            : "each voxel's value") +
                               (k.blend == 2 ? ", Simpson's rule for the average" : ", nodes that cannot change it passed over") +
                               "), then " + (k.transfer ? "the transfer function's colour and opacity at it" : "grey over the grid's range"));
        }
        return k;
    }
    if (tf) {
        k.transfer = true;
        k.march = true;
    } else if (layer.medium->proportional(m)) {
        k.march = k.lights || plan.kernel == RayKernel::March;
    } else {
        refuse("a grid whose optics are neither a density nor a transfer function (" + layer.medium->describe() + ")");
    }
    k.emission = layer.medium->emits();
    if (!explain) return k;
    const char* filter = k.trilinear ? "trilinear" : "nearest";
    const std::string fetch = !k.trilinear ? "one texelFetch per voxel"
                              : opts.fetch == GpuFetch::Hardware ? "the texture unit's trilinear filter"
                                                                 : "eight texelFetch reads per point, interpolated in the shader";
    char step[64];
    std::snprintf(step, sizeof step, "%g", integ.step);
    if (k.lights)
        explain->push_back(std::string("gpu: single scattering from ") + std::to_string(plan.lights.size()) +
                           " directional light" + (plan.lights.size() == 1 ? "" : "s") +
                           ", each through a lattice of density integrals to the light built on the GPU by exact walks from "
                           "voxel centres (every " + std::to_string(latticeStrideFor(plan)) +
                           "th voxel, or coarser where it would not fit), read as the CPU's transmittance cache reads its own; "
                           "the camera ray marched at a step of " + step + " voxels, jittered per pixel as the CPU's march");
    else if (k.transfer)
        explain->push_back(std::string("gpu: the transfer function marched at a step of ") + step +
                           " voxels, jittered per pixel as the CPU's march (the GPU has no exact transfer-function integration: "
                           "--device cpu --integrator exact for it), " + filter + ", " + fetch);
    else if (k.march)
        explain->push_back(std::string("gpu: emission-absorption marched at a step of ") + step + " voxels, jittered per pixel as the CPU's march, " +
                           filter + ", " + fetch);
    else
        explain->push_back(std::string("gpu: emission-absorption in closed form per ") +
                           (k.trilinear ? "dual cell (Simpson's rule on the cubic along the ray: exact), "
                                        : "voxel (constant: exact), ") + fetch);
    explain->push_back(std::string("gpu: leaves as 9^3 bricks (8^3 voxels and the +1 apron) in an ") +
                       (opts.format == GpuFormat::R16F ? "R16F" : "R32F") +
                       " 3D texture atlas; upper and lower nodes (their ranges) in storage buffers; empty space skipped over the "
                       "same ranges as the CPU; float arithmetic (docs/gpu.md gives the agreement with the CPU)");
    char thr[64];
    std::snprintf(thr, sizeof thr, "%g", integ.threshold);
    explain->push_back(std::string("gpu: front to back, stopping once every channel's transmittance is below ") + thr +
                       (integ.backToFront ? " (back to front asked: the same image)" : ""));
    if (!k.emission) explain->push_back("gpu: the medium emits nothing: transmittance only");
    return k;
}

GLuint compile(const std::string& source)
{
    GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
    const char* src = source.c_str();
    glShaderSource(shader, 1, &src, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096] = {0};
        glGetShaderInfoLog(shader, sizeof log, nullptr, log);
        glDeleteShader(shader);
        throw UsageError(std::string("--device gpu: the raycaster does not compile on this driver: ") +
                         std::string(log).substr(0, std::string(log).find('\n')));
    }
    GLuint program = glCreateProgram();
    glAttachShader(program, shader);
    glLinkProgram(program);
    glDeleteShader(shader);
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096] = {0};
        glGetProgramInfoLog(program, sizeof log, nullptr, log);
        glDeleteProgram(program);
        throw UsageError(std::string("--device gpu: the raycaster does not link: ") + log);
    }
    return program;
}

// raycast.comp with its defines after #version and flat_layout.h in place of its include.
// The other entries (SHADOW_BUILD, PROBE) take only the filter's defines.
std::string shaderSource(const Kernel& k, const GpuOptions& opts, bool shadowBuild = false, bool probe = false)
{
    std::string s = kRaycastSource;
    std::string defines;
    const bool camera = !shadowBuild && !probe;
    if (probe) defines += "#define PROBE\n";
    if (shadowBuild) defines += "#define SHADOW_BUILD\n";
    if (k.trilinear) defines += "#define TRILINEAR\n";
    // A projection's extremes need the interpolant itself: it reads the texels whatever --gpu-filter says.
    if (k.trilinear && opts.fetch == GpuFetch::Hardware && !(camera && k.projection)) defines += "#define HARDWARE_FETCH\n";
    if (camera && k.projection) defines += "#define PROJECTION\n";
    if (camera && k.lights) defines += "#define LIGHTS\n";
    if (camera && k.march) defines += "#define MARCH\n";
    if (camera && k.transfer) defines += "#define TRANSFER\n";
    if (camera && k.emission) defines += "#define EMISSION\n";
    auto replaceLine = [&](const std::string& line, const std::string& with) {
        size_t at = s.find(line);
        BRUME_CHECK(at != std::string::npos, line);
        s.replace(at, line.size(), with);
    };
    replaceLine("#extension GL_GOOGLE_include_directive : require\n", "");
    replaceLine("#include \"brume/volume/flat_layout.h\"\n", kFlatLayoutSource);
    replaceLine("#include \"raycast_walk.glsl\"\n", kWalkSource);
    replaceLine("#version 430\n", "#version 430\n" + defines);
    return s;
}

} // namespace

std::vector<std::string> gpuExplain(const RenderPlan& plan, const GpuOptions& opts)
{
    std::vector<std::string> lines;
    kernelFor(plan, &lines, opts);
    return lines;
}

struct GpuRenderer::Impl {
    std::unique_ptr<GlContext> ctx;
    Kernel kernel;
    bool background = false;
    const Volume* vol = nullptr;
    IntegratorDesc integ;
    MediumCoeffs m;
    double unitDistance = 0.0;
    int tfCount = 0;
    GLuint treeBuffer = 0, tfBuffer = 0, atlas = 0, program = 0, output = 0;
    int outW = 0, outH = 0;
    Facts facts;
    glm::dvec3 environment{0.0};
    std::vector<Light> lights;
    GLuint lattices[kMaxLights] = {0, 0, 0, 0};
    int latticeStride = 1;
    glm::ivec3 latticeLo{0}, latticeSize{1};
    GLint fetchFilter = GL_NEAREST;
    double ceiling = 0.0, greyScale = 1.0;  // projections

    ~Impl()
    {
        if (!ctx) return;
        glDeleteBuffers(1, &treeBuffer);
        glDeleteBuffers(1, &tfBuffer);
        glDeleteTextures(1, &atlas);
        glDeleteTextures(1, &output);
        glDeleteTextures(kMaxLights, lattices);
        if (program) glDeleteProgram(program);
    }

    void upload(const GpuOptions& opts);
    void buildLattices(const GpuOptions& opts, int stride);
    void setCommonUniforms(GLuint p);
};

void GpuRenderer::Impl::setCommonUniforms(GLuint p)
{
    auto loc = [&](const char* name) { return glGetUniformLocation(p, name); };
    glUniform1i(loc("atlas"), 0);
    glUniform1i(loc("bricksX"), facts.bricks[0]);
    glUniform1i(loc("bricksY"), facts.bricks[1]);
    glUniform3f(loc("atlasTexels"), float(facts.bricks[0] * 9), float(facts.bricks[1] * 9), float(facts.bricks[2] * 9));
    glm::mat4 toIndex(vol->indexFromWorld);
    glUniformMatrix4fv(loc("indexFromWorld"), 1, GL_FALSE, &toIndex[0][0]);
    glUniform1f(loc("cellShift"), kernel.trilinear ? 0.f : 0.5f);
    const DensityTree& tree = vol->tree;
    const Coord &lo = tree.densityMin, &hi = tree.densityMax;
    // Every cell that reads a voxel with density: voxel cells [min, max + 1), dual cells [min - 1, max + 1).
    glUniform3f(loc("boxLo"), float(lo.x - 1), float(lo.y - 1), float(lo.z - 1));
    glUniform3f(loc("boxHi"), float(hi.x + 1), float(hi.y + 1), float(hi.z + 1));
    glUniform1f(loc("threshold"), float(integ.threshold));
    glUniform3f(loc("sigmaT"), float(m.sigmaT.x), float(m.sigmaT.y), float(m.sigmaT.z));
}

// Per light, the density integral from every lattice point (index s k, k from latticeLo) towards it, by
// the raycaster's own walk (SHADOW_BUILD), into an R32F 3D texture.
void GpuRenderer::Impl::buildLattices(const GpuOptions& opts, int stride)
{
    GLint max3D = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3D);
    const DensityTree& tree = vol->tree;
    const double budget = ctx->info.memoryBytes > 0.0 ? std::min(0.25 * ctx->info.memoryBytes, 2.0 * 1073741824.0) : 1073741824.0;
    for (;; stride *= 2) {
        auto floorDiv = [](int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
        latticeLo = {floorDiv(tree.densityMin.x - 1, stride), floorDiv(tree.densityMin.y - 1, stride), floorDiv(tree.densityMin.z - 1, stride)};
        const glm::ivec3 hi{-floorDiv(-(tree.densityMax.x + 1), stride), -floorDiv(-(tree.densityMax.y + 1), stride),
                            -floorDiv(-(tree.densityMax.z + 1), stride)};
        latticeSize = hi - latticeLo + 1;
        const double texels = double(latticeSize.x) * latticeSize.y * latticeSize.z;
        if ((latticeSize.x <= max3D && latticeSize.y <= max3D && latticeSize.z <= max3D &&
             texels * 4.0 * double(lights.size()) <= budget) || stride >= 4096)
            break;
    }
    latticeStride = stride;
    const GLuint program = compile(shaderSource(kernel, opts, true));
    glUseProgram(program);
    setCommonUniforms(program);
    auto loc = [&](const char* name) { return glGetUniformLocation(program, name); };
    glm::mat4 w(vol->worldFromIndex);
    glUniformMatrix4fv(loc("worldFromIndex"), 1, GL_FALSE, &w[0][0]);
    glUniform3f(loc("latticeLo"), float(latticeLo.x * stride), float(latticeLo.y * stride), float(latticeLo.z * stride));
    glUniform3i(loc("latticeSize"), latticeSize.x, latticeSize.y, latticeSize.z);
    glUniform1f(loc("latticeStride"), float(stride));
    const double minSigma = std::min({m.sigmaT.x > 0 ? m.sigmaT.x : 1e300, m.sigmaT.y > 0 ? m.sigmaT.y : 1e300, m.sigmaT.z > 0 ? m.sigmaT.z : 1e300});
    // Past this integral every channel's transmittance is below the threshold (as the CPU's shadow rays stop).
    glUniform1f(loc("stopAt"), integ.threshold > 0.0 && minSigma < 1e300 ? float(-std::log(integ.threshold) / minSigma) : 3.0e38f);
    glUniform1i(loc("latticeOut"), 1);
    glGenTextures(GLsizei(lights.size()), lattices);
    for (size_t l = 0; l < lights.size(); ++l) {
        // Set up on unit 1: unit 0 holds the atlas the walks read.
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_3D, lattices[l]);
        glTexStorage3D(GL_TEXTURE_3D, 1, GL_R32F, latticeSize.x, latticeSize.y, latticeSize.z);
        if (glGetError() != GL_NO_ERROR)
            throw UsageError("--device gpu: the driver cannot make a light's " + std::to_string(latticeSize.x) + "x" +
                             std::to_string(latticeSize.y) + "x" + std::to_string(latticeSize.z) + " transmittance lattice");
        glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, fetchFilter);
        glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, fetchFilter);
        for (GLenum e : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) glTexParameteri(GL_TEXTURE_3D, e, GL_CLAMP_TO_EDGE);
        const glm::dvec3 toLight = -glm::normalize(lights[l].direction);
        glUniform3f(loc("toLight"), float(toLight.x), float(toLight.y), float(toLight.z));
        glBindImageTexture(1, lattices[l], 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_3D, atlas);
        glDispatchCompute(GLuint((latticeSize.x + 7) / 8), GLuint((latticeSize.y + 7) / 8), GLuint(latticeSize.z));
    }
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    glFinish();
    glDeleteProgram(program);
    facts.latticeRays = double(latticeSize.x) * latticeSize.y * latticeSize.z * double(lights.size());
    facts.latticeStride = stride;
}

void GpuRenderer::Impl::upload(const GpuOptions& opts)
{
    const DensityTree& tree = vol->tree;
    // The header and the sections above the leaves, as one buffer bound in four ranges.
    FlatHeader empty{};
    const unsigned char* bytes = tree.buffer().bytes.get();
    const FlatHeader& h = bytes ? *reinterpret_cast<const FlatHeader*>(bytes) : empty;
    const size_t unit = BRUME_SECTION_BYTES;
    size_t upperBytes = bytes ? std::min(tree.buffer().size, size_t(h.leafOffset) * unit) : sizeof(FlatHeader);
    upperBytes = std::max(upperBytes, sizeof(FlatHeader));
    GLint max3D = 0;
    GLint64 maxBlock = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock);
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3D);
    if (double(upperBytes) > double(maxBlock))
        throw UsageError("--device gpu: the tree's nodes (" + mib(double(upperBytes)) + ") are larger than the driver's largest storage block (" +
                         mib(double(maxBlock)) + "): render with --device cpu");

    // The atlas: brick i at (i % bx, (i / bx) % by, i / (bx by)), bricks of 9^3 texels.
    const size_t leaves = tree.leaves.size(), perAxis = size_t(std::max(1, max3D / 9));
    size_t bx = std::min(perAxis, std::max<size_t>(1, size_t(std::ceil(std::cbrt(double(std::max<size_t>(1, leaves)))))));
    size_t by = std::min(perAxis, std::max<size_t>(1, size_t(std::ceil(std::sqrt(std::ceil(double(std::max<size_t>(1, leaves)) / double(bx)))))));
    size_t bz = std::max<size_t>(1, (leaves + bx * by - 1) / (bx * by));
    if (bz > perAxis) {
        bx = by = perAxis;
        bz = (leaves + bx * by - 1) / (bx * by);
    }
    const double texel = opts.format == GpuFormat::R16F ? 2.0 : 4.0;
    const double atlasBytes = double(bx * by * bz) * 729.0 * texel;
    if (bz > perAxis)
        throw UsageError("--device gpu: " + std::to_string(leaves) + " leaves do not fit a " + std::to_string(max3D) + "^3 texture atlas (" +
                         mib(atlasBytes) + "): render with --device cpu");
    const double need = atlasBytes + double(upperBytes);
    if (ctx->info.memoryBytes > 0.0 && need > 0.9 * ctx->info.memoryBytes)
        throw UsageError("--device gpu: the volume needs " + mib(need) + " on the device (atlas " + mib(atlasBytes) + ", tree " +
                         mib(double(upperBytes)) + "), which has " + mib(ctx->info.memoryBytes) + " free: render with --device cpu");
    facts.atlasBytes = atlasBytes;
    facts.treeBytes = double(upperBytes);
    facts.bricks[0] = int(bx), facts.bricks[1] = int(by), facts.bricks[2] = int(bz);

    glGenBuffers(1, &treeBuffer);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, treeBuffer);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(upperBytes), nullptr, GL_STATIC_DRAW);
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(sizeof(FlatHeader)), &h);
    if (bytes && upperBytes > sizeof(FlatHeader))
        glBufferSubData(GL_SHADER_STORAGE_BUFFER, GLintptr(sizeof(FlatHeader)), GLsizeiptr(upperBytes - sizeof(FlatHeader)),
                        bytes + sizeof(FlatHeader));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, treeBuffer);

    glGenTextures(1, &atlas);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_3D, atlas);
    const GLint filter = opts.fetch == GpuFetch::Hardware ? GL_LINEAR : GL_NEAREST;
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, filter);
    for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) glTexParameteri(GL_TEXTURE_3D, w, GL_CLAMP_TO_EDGE);
    const GLsizei W = GLsizei(bx * 9), H = GLsizei(by * 9), D = GLsizei(bz * 9);
    while (glGetError() != GL_NO_ERROR) {
    }
    glTexStorage3D(GL_TEXTURE_3D, 1, opts.format == GpuFormat::R16F ? GL_R16F : GL_R32F, W, H, D);
    if (glGetError() != GL_NO_ERROR)
        throw UsageError("--device gpu: the driver cannot make a " + std::to_string(W) + "x" + std::to_string(H) + "x" + std::to_string(D) +
                         " atlas (" + mib(atlasBytes) + "): render with --device cpu");
    // One layer of bricks at a time, transposed from the leaves' x-major order to the texture's x-fastest.
    std::vector<float> slab(size_t(W) * size_t(H) * 9, 0.f);
    for (size_t z = 0; z < bz; ++z) {
        std::fill(slab.begin(), slab.end(), 0.f);
        for (size_t j = 0; j < bx * by; ++j) {
            const size_t i = z * bx * by + j;
            if (i >= leaves) break;
            const LeafNode& leaf = tree.leaves[i];
            const size_t gx = (j % bx) * 9, gy = (j / bx) * 9;
            for (int x = 0; x < 9; ++x)
                for (int y = 0; y < 9; ++y)
                    for (int zz = 0; zz < 9; ++zz)
                        slab[(size_t(zz) * size_t(H) + gy + size_t(y)) * size_t(W) + gx + size_t(x)] = leaf.at(x, y, zz);
        }
        glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, GLint(z * 9), W, H, 9, GL_RED, GL_FLOAT, slab.data());
    }
    if (glGetError() != GL_NO_ERROR) throw UsageError("--device gpu: uploading the atlas failed (" + mib(atlasBytes) + ")");
}

GpuRenderer::GpuRenderer(const RenderPlan& plan, const GpuOptions& opts) : mImpl(std::make_unique<Impl>())
{
    Impl& g = *mImpl;
    g.kernel = kernelFor(plan, nullptr, opts);
    g.integ = plan.integrator;
    g.background = plan.kernel == RayKernel::Background;
    g.environment = plan.environment;
    if (g.kernel.lights) g.lights = plan.lights;
    g.fetchFilter = opts.fetch == GpuFetch::Hardware ? GL_LINEAR : GL_NEAREST;
    g.ctx = makeGlContext(opts.device);
    g.facts.device = g.ctx->info.renderer + " (" + g.ctx->info.version + ", EGL " + g.ctx->info.platform + ")";
    if (g.background) return;
    const Layer& layer = plan.layers[0];
    g.vol = layer.vol;
    layer.medium->proportional(g.m);
    auto t0 = Clock::now();
    g.upload(opts);
    const TransferFunction* tf = g.kernel.projection ? (plan.projection.transfer ? &*plan.projection.transfer : nullptr)
                                                     : layer.medium->transfer();
    g.ceiling = g.vol->tree.valueRange().hi;
    g.greyScale = plan.projection.scale;
    if (tf) {
        std::vector<float> data;
        for (const TransferPoint& p : tf->points)
            for (double v : {p.value, p.color.r, p.color.g, p.color.b, p.opacity}) data.push_back(float(v));
        g.tfCount = int(tf->points.size());
        g.unitDistance = tf->unitDistance;
        glGenBuffers(1, &g.tfBuffer);
        glBindBuffer(GL_SHADER_STORAGE_BUFFER, g.tfBuffer);
        glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, g.tfBuffer);
    }
    glFinish();
    g.facts.uploadSeconds = since(t0);
    if (g.kernel.lights) {
        t0 = Clock::now();
        g.buildLattices(opts, latticeStrideFor(plan));
        g.facts.latticeSeconds = since(t0);
    }
    t0 = Clock::now();
    g.program = compile(shaderSource(g.kernel, opts));
    // A driver may compile for the device at the first dispatch (llvmpipe's JIT takes seconds): a tiny frame
    // now, so that frames are timed without it. 3x3, not 1x1: llvmpipe compiles again for an image whose
    // sides are not powers of two, as most frames' are.
    FilmDesc none;
    RenderStats ignored;
    Camera one;
    one.width = one.height = 3;
    one.prepare();
    render(one, none, ignored);
    g.facts.compileSeconds = since(t0);
}

GpuRenderer::~GpuRenderer() = default;

const GpuRenderer::Facts& GpuRenderer::facts() const { return mImpl->facts; }

std::vector<float> GpuRenderer::probe(const std::vector<Coord>& cells)
{
    Impl& g = *mImpl;
    BRUME_CHECK(g.vol, "probe needs a volume");
    const GLuint program = compile(shaderSource(g.kernel, GpuOptions{}, false, true));
    glUseProgram(program);
    g.setCommonUniforms(program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_3D, g.atlas);
    std::vector<int> in;
    for (const Coord& c : cells)
        for (int v : {c.x, c.y, c.z}) in.push_back(v);
    std::vector<float> out(cells.size() * 7, -1.f);
    GLuint buffers[2];
    glGenBuffers(2, buffers);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers[0]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(std::max<size_t>(1, in.size()) * sizeof(int)), in.data(), GL_STATIC_DRAW);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, buffers[0]);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers[1]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(std::max<size_t>(1, out.size()) * sizeof(float)), nullptr, GL_DYNAMIC_READ);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, buffers[1]);
    glUniform1i(glGetUniformLocation(program, "probeCount"), int(cells.size()));
    glDispatchCompute(GLuint((cells.size() + 63) / 64), 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(out.size() * sizeof(float)), out.data());
    glDeleteBuffers(2, buffers);
    glDeleteProgram(program);
    return out;
}

Image GpuRenderer::render(const Camera& camera, const FilmDesc& film, RenderStats& stats)
{
    Impl& g = *mImpl;
    Image img(camera.width, camera.height);
    const glm::dvec4& bg = film.background;
    if (g.background) {
        // Nothing absorbs or emits: the CPU's compositing of an empty ray.
        for (size_t i = 0; i < size_t(img.width) * size_t(img.height); ++i)
            for (int c = 0; c < 4; ++c) img.rgba[i * 4 + size_t(c)] = c < 3 ? float(bg[c] * bg.w) : float(bg.w);
        stats.rays += uint64_t(img.width) * uint64_t(img.height);
        return img;
    }
    if (g.outW != camera.width || g.outH != camera.height) {
        glDeleteTextures(1, &g.output);
        glGenTextures(1, &g.output);
        glBindTexture(GL_TEXTURE_2D, g.output);
        glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, camera.width, camera.height);
        g.outW = camera.width;
        g.outH = camera.height;
    }
    glUseProgram(g.program);
    glBindImageTexture(0, g.output, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_3D, g.atlas);
    const GLuint p = g.program;
    auto loc = [&](const char* name) { return glGetUniformLocation(p, name); };
    auto v3 = [&](const char* name, const glm::dvec3& v) { glUniform3f(loc(name), float(v.x), float(v.y), float(v.z)); };
    g.setCommonUniforms(p);
    glUniform2i(loc("resolution"), camera.width, camera.height);
    glUniform1i(loc("perspective"), camera.type == CameraType::Perspective ? 1 : 0);
    v3("eye", camera.eye);
    v3("forward", camera.forward());
    v3("right", camera.right());
    v3("up", camera.upVector());
    glUniform1f(loc("halfWidth"), float(camera.halfWidth()));
    glUniform1f(loc("aspect"), float(double(camera.height) / double(camera.width)));
    v3("emissionRGB", g.m.emission);
    if (g.kernel.lights) {
        glUniform1i(loc("lightCount"), int(g.lights.size()));
        v3("sigmaS", g.m.sigmaS);
        glUniform1f(loc("phaseG"), float(g.m.g));
        for (size_t l = 0; l < g.lights.size(); ++l) {
            const std::string i = "[" + std::to_string(l) + "]";
            const glm::dvec3 toLight = -glm::normalize(g.lights[l].direction);
            v3(("lightToLight" + i).c_str(), toLight);
            v3(("lightRadiance" + i).c_str(), g.lights[l].radiance);
            // As ShadowCache: moving by dp in index space shortens the path to the light by dot(dp, this).
            v3(("lightGradient" + i).c_str(), glm::transpose(glm::dmat3(g.vol->worldFromIndex)) * toLight);
            glActiveTexture(GL_TEXTURE1 + GLenum(l));
            glBindTexture(GL_TEXTURE_3D, g.lattices[l]);
            glUniform1i(loc(("shadowLattice" + std::to_string(l)).c_str()), 1 + int(l));
        }
        glActiveTexture(GL_TEXTURE0);
        const float s = float(g.latticeStride);
        glUniform3f(loc("latticeLo"), float(g.latticeLo.x) * s, float(g.latticeLo.y) * s, float(g.latticeLo.z) * s);
        glUniform3f(loc("latticeDims"), float(g.latticeSize.x), float(g.latticeSize.y), float(g.latticeSize.z));
        glUniform1f(loc("latticeStride"), s);
    }
    glUniform4f(loc("background"), float(bg.x), float(bg.y), float(bg.z), float(bg.w));
    v3("environment", g.environment);
    glUniform1f(loc("stepVoxels"), float(g.integ.step));
    glUniform2ui(loc("seed"), GLuint(g.integ.seed & 0xffffffffu), GLuint(g.integ.seed >> 32));
    glUniform1i(loc("tfCount"), g.tfCount);
    glUniform1i(loc("blendMode"), g.kernel.blend);
    glUniform1f(loc("ceiling"), float(g.ceiling));
    glUniform1f(loc("greyScale"), float(g.greyScale));
    glUniform1f(loc("tfUnitDistance"), float(g.unitDistance));
    auto t0 = Clock::now();
    glDispatchCompute(GLuint((camera.width + 7) / 8), GLuint((camera.height + 7) / 8), 1);
    glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT);
    glFinish();
    g.facts.lastFrameSeconds = since(t0);
    t0 = Clock::now();
    glBindTexture(GL_TEXTURE_2D, g.output);
    glGetTexImage(GL_TEXTURE_2D, 0, GL_RGBA, GL_FLOAT, img.rgba.data());
    g.facts.lastReadbackSeconds = since(t0);
    if (GLenum e = glGetError(); e != GL_NO_ERROR) {
        char buf[16];
        std::snprintf(buf, sizeof buf, "0x%04x", unsigned(e));
        throw IoError(std::string("--device gpu: the frame failed on the device (GL error ") + buf + ")");
    }
    stats.rays += uint64_t(img.width) * uint64_t(img.height);
    stats.seconds += g.facts.lastFrameSeconds + g.facts.lastReadbackSeconds;
    return img;
}

} // namespace brume
