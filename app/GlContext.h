#pragma once
// A GL 4.5 core context current on the calling thread: a window's (GlWindow) or a
// headless one (EglContext, which needs no display). Frames are drawn into the
// engine's own render targets, so a headless run needs no window at all.

#include <fv/render/SharedGlContext.h>

#include <memory>
#include <string>

namespace fv {

class GlContext {
 public:
  virtual ~GlContext() = default;
  // "llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6", and
  // " (EGL)" after it for a headless EGL context.
  virtual std::string glDescription() const = 0;
  // A context sharing this one's objects, for a worker thread (made on first call;
  // owned by this one). Null when the GL cannot make one.
  virtual SharedGlContext* sharedContext() = 0;
};

// A context for drawing without showing anything (headless runs, screenshots,
// benchmarks, tests): EGL on a GPU device, or on Mesa's software device, with no
// display; where EGL gives none, a hidden GLFW window of width x height (which needs
// a display). FARVOXELS_GL=egl or FARVOXELS_GL=window in the environment picks one
// alone. Throws fv::Error saying why each failed.
std::unique_ptr<GlContext> makeHeadlessGl(int width, int height, const std::string& title, bool debug = false);

// The renderer and version strings of the current context.
std::string currentGlDescription();
// GL debug messages (all but notifications) to stderr, when the context has KHR_debug.
void enableGlDebugOutput();

}  // namespace fv
