#include "GlWindow.h"

#include <fv/core/Error.h>

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>

namespace fv {
namespace {

// GLFW reports on the thread that failed (a worker's makeCurrent, too).
thread_local std::string gLastGlfwError;

void onGlfwError(int, const char* text) { gLastGlfwError = text ? text : ""; }

class GlfwSharedContext final : public SharedGlContext {
 public:
  explicit GlfwSharedContext(GLFWwindow* window) : mWindow(window) {}
  ~GlfwSharedContext() override { glfwDestroyWindow(mWindow); }

 private:
  void makeCurrent() override { glfwMakeContextCurrent(mWindow); }
  void release() override { glfwMakeContextCurrent(nullptr); }

  GLFWwindow* mWindow;
};

}  // namespace

GlWindow::GlWindow(int width, int height, const std::string& title, bool visible, bool debug) {
  glfwSetErrorCallback(onGlfwError);
  if (!glfwInit())
    throw Error("cannot open a window: " + (gLastGlfwError.empty() ? std::string("no display (set DISPLAY, or run under xvfb-run)") : gLastGlfwError));
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, debug ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
  mWindow = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!mWindow) {
    const std::string why = gLastGlfwError;
    glfwTerminate();
    throw Error("cannot create an OpenGL 4.5 core context: " + why);
  }
  glfwMakeContextCurrent(mWindow);
  glfwSwapInterval(0);
  if (debug) enableGlDebugOutput();
}

GlWindow::~GlWindow() {
  mShared.reset();
  if (mWindow) glfwDestroyWindow(mWindow);
  glfwTerminate();
}

bool GlWindow::shouldClose() const { return glfwWindowShouldClose(mWindow); }
void GlWindow::swap() { glfwSwapBuffers(mWindow); }
void GlWindow::framebufferSize(int* w, int* h) const { glfwGetFramebufferSize(mWindow, w, h); }

SharedGlContext* GlWindow::sharedContext() {
  if (!mShared) {
    // The hints of the main context still hold (version, profile); only hide it.
    glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
    if (GLFWwindow* w = glfwCreateWindow(1, 1, "farvoxels worker", nullptr, mWindow)) mShared = std::make_unique<GlfwSharedContext>(w);
  }
  return mShared.get();
}

std::string GlWindow::glDescription() const { return currentGlDescription(); }

}  // namespace fv
