#include "context.h"
#include "brume/core/error.h"

#include <epoxy/gl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace brume {
namespace {

std::string eglErrorText()
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "EGL error 0x%04x", unsigned(eglGetError()));
    return buf;
}

// A display to try: how it is opened and named.
struct Candidate {
    std::string platform;
    EGLDisplay display = EGL_NO_DISPLAY;
    bool software = false;
};

std::vector<Candidate> candidates()
{
    std::vector<Candidate> out;
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration") &&
        epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device")) {
        EGLint n = 0;
        EGLDeviceEXT devices[16];
        if (eglQueryDevicesEXT(16, devices, &n)) {
            for (EGLint i = 0; i < n; ++i) {
                Candidate c;
                c.platform = "device " + std::to_string(i);
                const char* ext = eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
                c.software = ext && std::string(ext).find("EGL_MESA_device_software") != std::string::npos;
                c.display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                if (c.display != EGL_NO_DISPLAY) out.push_back(c);
            }
        }
    }
    // Mesa's surfaceless platform (llvmpipe where there is no GPU). With libepoxy the core
    // eglGetPlatformDisplay would be resolved against the client library's version: the EXT entry is used.
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
        Candidate c;
        c.platform = "surfaceless";
        c.display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (c.display != EGL_NO_DISPLAY) out.push_back(c);
    }
    // Hardware first, so that `--device gpu` takes a GPU over llvmpipe.
    std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return !a.software && b.software; });
    return out;
}

// Opens the candidate; on success the context is current and `info` filled.
bool open(const Candidate& c, GlContext& ctx)
{
    ctx.info.platform = c.platform;
    ctx.info.software = c.software;
    EGLint major = 0, minor = 0;
    if (!eglInitialize(c.display, &major, &minor)) {
        ctx.info.problem = "eglInitialize failed (" + eglErrorText() + ")";
        return false;
    }
    ctx.display = c.display;
    if (!eglBindAPI(EGL_OPENGL_API)) {
        ctx.info.problem = "no desktop OpenGL API (" + eglErrorText() + ")";
        return false;
    }
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx.context = eglCreateContext(c.display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (ctx.context == EGL_NO_CONTEXT) {
        ctx.info.problem = "no OpenGL 4.3 core context (" + eglErrorText() + ")";
        return false;
    }
    if (!eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx.context)) {
        ctx.info.problem = "eglMakeCurrent failed (" + eglErrorText() + ")";
        return false;
    }
    auto str = [](GLenum e) {
        const GLubyte* s = glGetString(e);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    ctx.info.renderer = str(GL_RENDERER);
    ctx.info.vendor = str(GL_VENDOR);
    ctx.info.version = str(GL_VERSION);
    if (ctx.info.renderer.find("llvmpipe") != std::string::npos || ctx.info.renderer.find("softpipe") != std::string::npos)
        ctx.info.software = true;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &ctx.info.max3DTexture);
    // Free memory where the driver says (NVIDIA, AMD); a software driver uses the machine's memory.
    if (epoxy_has_gl_extension("GL_NVX_gpu_memory_info")) {
        GLint kb = 0;
        glGetIntegerv(0x9049, &kb);  // GPU_MEMORY_INFO_CURRENT_AVAILABLE_VIDMEM_NVX
        ctx.info.memoryBytes = double(kb) * 1024.0;
    } else if (epoxy_has_gl_extension("GL_ATI_meminfo")) {
        GLint kb[4] = {0, 0, 0, 0};
        glGetIntegerv(0x87FC, kb);  // TEXTURE_FREE_MEMORY_ATI
        ctx.info.memoryBytes = double(kb[0]) * 1024.0;
    } else if (ctx.info.software) {
        ctx.info.memoryBytes = double(sysconf(_SC_AVPHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
    }
    ctx.info.usable = true;
    return true;
}

} // namespace

GlContext::~GlContext()
{
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    eglTerminate(display);
}

bool gpuBuilt() { return true; }

std::vector<GpuDevice> listGpuDevices()
{
    std::vector<GpuDevice> out;
    for (const Candidate& c : candidates()) {
        GlContext ctx;
        open(c, ctx);
        out.push_back(ctx.info);
    }
    return out;
}

std::unique_ptr<GlContext> makeGlContext(int index)
{
    std::vector<Candidate> all = candidates();
    if (all.empty())
        throw UsageError("--device gpu: EGL finds no device (install libegl-mesa0 and libgl1-mesa-dri for Mesa's software driver, or a GPU driver)");
    if (index >= int(all.size()))
        throw UsageError("--device gpu:" + std::to_string(index) + ": there are " + std::to_string(all.size()) +
                         " devices (brume info --device lists them)");
    std::string problems;
    for (int i = index < 0 ? 0 : index; i < int(all.size()); ++i) {
        auto ctx = std::make_unique<GlContext>();
        if (open(all[size_t(i)], *ctx)) return ctx;
        problems += (problems.empty() ? "" : "; ") + all[size_t(i)].platform + ": " + ctx->info.problem;
        if (index >= 0) break;
    }
    throw UsageError("--device gpu: no usable OpenGL 4.3 device (" + problems + ")");
}

} // namespace brume
