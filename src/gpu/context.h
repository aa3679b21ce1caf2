// A headless OpenGL 4.3 core context through EGL: a device of EGL_EXT_platform_device (a GPU driver, or
// Mesa's software device), else Mesa's surfaceless platform. No window system, no surface.
#pragma once
#include "brume/gpu/gpu.h"

#include <epoxy/egl.h>

#include <memory>

namespace brume {

struct GlContext {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    GpuDevice info;
    ~GlContext();
};

// The device at `index` of listGpuDevices() (-1: the first usable one), current on this thread. Throws
// UsageError saying what was found and why none could be used.
std::unique_ptr<GlContext> makeGlContext(int index);

} // namespace brume
