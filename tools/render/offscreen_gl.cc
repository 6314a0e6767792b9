#include "tools/render/offscreen_gl.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <fmt/core.h>

namespace rqf {
namespace {

std::string EglError(const char* what) { return fmt::format("{} failed (EGL error 0x{:x})", what, eglGetError()); }

// glGetString, fetched through EGL so that the binary does not link libGL.
using GetStringFn = const unsigned char* (*)(unsigned int);
constexpr unsigned int kGlRenderer = 0x1F01;  // GL_RENDERER

}  // namespace

StatusOr<std::unique_ptr<OffscreenGl>> OffscreenGl::Create() {
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_platform_display) {
    return FailedPreconditionError("EGL has no eglGetPlatformDisplayEXT (install libegl1 and libegl-mesa0)");
  }
  EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) {
    return FailedPreconditionError(EglError("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)") +
                                   ": Mesa's surfaceless EGL platform is missing (libegl-mesa0)");
  }
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) {
    return FailedPreconditionError(EglError("eglInitialize") + " (libgl1-mesa-dri provides the software driver)");
  }
  std::unique_ptr<OffscreenGl> gl(new OffscreenGl());
  gl->display_ = display;
  const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RED_SIZE,   8, EGL_GREEN_SIZE, 8,
                               EGL_BLUE_SIZE,    8,               EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24,
                               EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint count = 0;
  if (!eglChooseConfig(display, attributes, &config, 1, &count) || count < 1) {
    return FailedPreconditionError(EglError("eglChooseConfig (RGBA8, depth 24, desktop OpenGL)"));
  }
  if (!eglBindAPI(EGL_OPENGL_API)) return FailedPreconditionError(EglError("eglBindAPI(EGL_OPENGL_API)"));
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) return FailedPreconditionError(EglError("eglCreateContext"));
  gl->context_ = context;
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    return FailedPreconditionError(EglError("eglMakeCurrent without a surface"));
  }
  return gl;
}

OffscreenGl::~OffscreenGl() {
  if (!display_) return;
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context_) eglDestroyContext(display_, context_);
  eglTerminate(display_);
}

const char* OffscreenGl::renderer() const {
  auto get_string = reinterpret_cast<GetStringFn>(eglGetProcAddress("glGetString"));
  const unsigned char* name = get_string ? get_string(kGlRenderer) : nullptr;
  return name ? reinterpret_cast<const char*>(name) : "unknown";
}

}  // namespace rqf
