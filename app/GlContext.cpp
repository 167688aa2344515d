#include "GlContext.h"

#include "EglContext.h"
#include "GlWindow.h"

#include <fv/core/Error.h>

#include <epoxy/gl.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace fv {
namespace {

void GLAPIENTRY onGlMessage(GLenum, GLenum type, GLuint, GLenum severity, GLsizei, const GLchar* message, const void*) {
  if (severity == GL_DEBUG_SEVERITY_NOTIFICATION) return;
  std::fprintf(stderr, "GL %s: %s\n", type == GL_DEBUG_TYPE_ERROR ? "error" : "message", message);
}

}  // namespace

std::unique_ptr<GlContext> makeHeadlessGl(int width, int height, const std::string& title, bool debug) {
  const char* pick = std::getenv("FARVOXELS_GL");
  const std::string only = pick ? pick : "";
  if (!only.empty() && only != "egl" && only != "window")
    throw Error("FARVOXELS_GL must be egl or window, not '" + only + "'");
  std::string eglWhy;
  if (only != "window") {
    try {
      return std::make_unique<EglContext>(debug);
    } catch (const Error& e) {
      if (only == "egl") throw Error("cannot create an OpenGL 4.5 core context through EGL: " + std::string(e.what()));
      eglWhy = e.what();
    }
  }
  try {
    return std::make_unique<GlWindow>(width, height, title, false, debug);
  } catch (const Error& e) {
    if (only == "window") throw;
    throw Error("no OpenGL 4.5 core context: EGL: " + eglWhy + "; window: " + e.what());
  }
}

std::string currentGlDescription() {
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(r ? r : "?") + ", OpenGL " + (v ? v : "?");
}

void enableGlDebugOutput() {
  if (!epoxy_has_gl_extension("GL_KHR_debug")) return;
  glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
  glDebugMessageCallback(onGlMessage, nullptr);
}

}  // namespace fv
