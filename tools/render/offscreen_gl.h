// OffscreenGl: an OpenGL context with no display and no window, for MuJoCo's offscreen renderer.
//
// EGL on Mesa's surfaceless platform (EGL_MESA_platform_surfaceless): software rendering (llvmpipe) on any
// machine with Debian's libegl1 + libegl-mesa0 + libgl1-mesa-dri, GPU rendering where Mesa finds a render
// node. The context is desktop OpenGL (EGL_OPENGL_API), compatibility profile, which MuJoCo 2.2's renderer
// needs; it is made current on the calling thread and has no surface: MuJoCo draws into its own offscreen
// framebuffer (mjFB_OFFSCREEN).
//
// Link libEGL only. With libGL in the same binary MuJoCo's GL loader fails ("gladLoadGL error").
//
// Thread safety: the context is current on the thread that created it; use it there only.
#pragma once

#include <memory>

#include "common/status.h"

namespace rqf {

class OffscreenGl {
 public:
  // kFailedPrecondition with what failed (no EGL display, no surfaceless platform, no config or context).
  static StatusOr<std::unique_ptr<OffscreenGl>> Create();
  ~OffscreenGl();
  OffscreenGl(const OffscreenGl&) = delete;
  OffscreenGl& operator=(const OffscreenGl&) = delete;

  // GL_RENDERER of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const char* renderer() const;

 private:
  OffscreenGl() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
};

}  // namespace rqf
