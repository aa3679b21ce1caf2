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
    bool trilinear = true, march = false, transfer = false, emission = false;
};

Kernel kernelFor(const RenderPlan& plan, std::vector<std::string>* explain, const GpuOptions& opts)
{
    Kernel k;
    const IntegratorDesc& integ = plan.integrator;
    k.trilinear = integ.filter == Filter::Trilinear;
    if (plan.kernel == RayKernel::Background) {
        if (explain) explain->push_back("gpu: nothing absorbs or emits: every pixel is the background (no upload)");
        return k;
    }
    switch (plan.kernel) {
    case RayKernel::Projection: refuse("projections (--blend max, min or average)");
    case RayKernel::Isosurface: refuse("isosurfaces (--iso)");
    case RayKernel::PreIntegrated: refuse("pre-integration (--integrator preintegrated)");
    case RayKernel::Slices: refuse("object order (--integrator slices)");
    default: break;
    }
    if (plan.multipleScattering) refuse("multiple scattering (--bounces)");
    if (plan.scattering) refuse("lights (scattering)");
    if (plan.slice) refuse("a slice plane (--slice-plane)");
    if (plan.layers.size() != 1) refuse("several grids in one frame (emission or temperature grids, several volumes)");
    const Layer& layer = plan.layers[0];
    if (layer.shaded) refuse("DVR shading (--shade)");
    if (layer.gradientOpacity) refuse("gradient opacity (--tf-gradient)");
    if (layer.isosurfaces && !layer.isosurfaces->empty()) refuse("isosurfaces (--iso)");
    if (plan.colored) refuse("a colour grid");
    MediumCoeffs m;
    const TransferFunction* tf = layer.medium->transfer();
    if (tf) {
        k.transfer = true;
        k.march = true;
    } else if (layer.medium->proportional(m)) {
        k.march = plan.kernel == RayKernel::March;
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
    if (k.transfer)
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
std::string shaderSource(const Kernel& k, const GpuOptions& opts)
{
    std::string s = kRaycastSource;
    std::string defines;
    if (k.trilinear) defines += "#define TRILINEAR\n";
    if (opts.fetch == GpuFetch::Hardware) defines += "#define HARDWARE_FETCH\n";
    if (k.march) defines += "#define MARCH\n";
    if (k.transfer) defines += "#define TRANSFER\n";
    if (k.emission) defines += "#define EMISSION\n";
    auto replaceLine = [&](const std::string& line, const std::string& with) {
        size_t at = s.find(line);
        BRUME_CHECK(at != std::string::npos, line);
        s.replace(at, line.size(), with);
    };
    replaceLine("#extension GL_GOOGLE_include_directive : require\n", "");
    replaceLine("#include \"brume/volume/flat_layout.h\"\n", kFlatLayoutSource);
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

    ~Impl()
    {
        if (!ctx) return;
        glDeleteBuffers(1, &treeBuffer);
        glDeleteBuffers(1, &tfBuffer);
        glDeleteTextures(1, &atlas);
        glDeleteTextures(1, &output);
        if (program) glDeleteProgram(program);
    }

    void upload(const GpuOptions& opts);
};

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
    GLint align = 0, max3D = 0;
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &align);
    GLint64 maxBlock64 = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock64);
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3D);
    if (align > 0 && unit % size_t(align) != 0)
        throw UsageError("--device gpu: the driver aligns storage buffers to " + std::to_string(align) + " bytes; the tree's sections to " +
                         std::to_string(unit));
    const size_t sections[3][2] = {{size_t(h.rootOffset) * unit, size_t(h.rootCount) * sizeof(RootEntry)},
                                   {size_t(h.upperOffset) * unit, size_t(h.upperCount) * sizeof(FlatUpper)},
                                   {size_t(h.lowerOffset) * unit, size_t(h.lowerCount) * sizeof(FlatLower)}};
    for (const auto& sec : sections)
        if (double(sec[1]) > double(maxBlock64))
            throw UsageError("--device gpu: a section of the tree (" + mib(double(sec[1])) + ") is larger than the driver's largest storage block (" +
                             mib(double(maxBlock64)) + "): render with --device cpu");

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
    glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 0, treeBuffer, 0, GLsizeiptr(sizeof(FlatHeader)));
    for (int i = 0; i < 3; ++i) {
        const bool some = sections[i][1] > 0 && sections[i][0] + sections[i][1] <= upperBytes;
        // An empty section is never read; its binding points at the header so that it is valid.
        glBindBufferRange(GL_SHADER_STORAGE_BUFFER, GLuint(i + 1), treeBuffer, some ? GLintptr(sections[i][0]) : 0,
                          some ? GLsizeiptr(sections[i][1]) : GLsizeiptr(sizeof(FlatHeader)));
    }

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
    g.ctx = makeGlContext(opts.device);
    g.facts.device = g.ctx->info.renderer + " (" + g.ctx->info.version + ", EGL " + g.ctx->info.platform + ")";
    if (g.background) return;
    const Layer& layer = plan.layers[0];
    g.vol = layer.vol;
    layer.medium->proportional(g.m);
    auto t0 = Clock::now();
    g.upload(opts);
    if (const TransferFunction* tf = layer.medium->transfer()) {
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
    t0 = Clock::now();
    g.program = compile(shaderSource(g.kernel, opts));
    g.facts.compileSeconds = since(t0);
}

GpuRenderer::~GpuRenderer() = default;

const GpuRenderer::Facts& GpuRenderer::facts() const { return mImpl->facts; }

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
    glUniform1i(loc("atlas"), 0);
    glUniform2i(loc("resolution"), camera.width, camera.height);
    glUniform1i(loc("bricksX"), g.facts.bricks[0]);
    glUniform1i(loc("bricksY"), g.facts.bricks[1]);
    glUniform3f(loc("atlasTexels"), float(g.facts.bricks[0] * 9), float(g.facts.bricks[1] * 9), float(g.facts.bricks[2] * 9));
    glUniform1i(loc("perspective"), camera.type == CameraType::Perspective ? 1 : 0);
    v3("eye", camera.eye);
    v3("forward", camera.forward());
    v3("right", camera.right());
    v3("up", camera.upVector());
    glUniform1f(loc("halfWidth"), float(camera.halfWidth()));
    glUniform1f(loc("aspect"), float(double(camera.height) / double(camera.width)));
    glm::mat4 m(g.vol->indexFromWorld);
    glUniformMatrix4fv(loc("indexFromWorld"), 1, GL_FALSE, &m[0][0]);
    glUniform1f(loc("cellShift"), g.kernel.trilinear ? 0.f : 0.5f);
    const DensityTree& tree = g.vol->tree;
    const Coord &lo = tree.densityMin, &hi = tree.densityMax;
    // Every cell that reads a voxel with density: voxel cells [min, max + 1), dual cells [min - 1, max + 1).
    glUniform3f(loc("boxLo"), float(lo.x - 1), float(lo.y - 1), float(lo.z - 1));
    glUniform3f(loc("boxHi"), float(hi.x + 1), float(hi.y + 1), float(hi.z + 1));
    glUniform1f(loc("threshold"), float(g.integ.threshold));
    v3("sigmaT", g.m.sigmaT);
    v3("emissionRGB", g.m.emission);
    glUniform4f(loc("background"), float(bg.x), float(bg.y), float(bg.z), float(bg.w));
    v3("environment", glm::dvec3(0.0));
    glUniform1f(loc("stepVoxels"), float(g.integ.step));
    glUniform2ui(loc("seed"), GLuint(g.integ.seed & 0xffffffffu), GLuint(g.integ.seed >> 32));
    glUniform1i(loc("tfCount"), g.tfCount);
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
