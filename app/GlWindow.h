#pragma once
// The GLFW window and its GL 4.5 core context. Headless runs use a hidden window:
// GLFW needs a display either way (under Xvfb when there is no screen).

#include <fv/render/SharedGlContext.h>

#include <memory>
#include <string>

struct GLFWwindow;

namespace fv {

class GlWindow {
 public:
  // Throws fv::Error when there is no display or no GL 4.5 core context.
  GlWindow(int width, int height, const std::string& title, bool visible, bool debug = false);
  ~GlWindow();
  GlWindow(const GlWindow&) = delete;
  GlWindow& operator=(const GlWindow&) = delete;

  GLFWwindow* handle() const { return mWindow; }
  bool shouldClose() const;
  void swap();
  void framebufferSize(int* w, int* h) const;
  // "Mesa llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6"
  std::string glDescription() const;
  // A hidden context sharing this one's objects, for a worker thread (made on first
  // call; this window owns it). Null when the GL cannot make one.
  SharedGlContext* sharedContext();

 private:
  GLFWwindow* mWindow = nullptr;
  std::unique_ptr<SharedGlContext> mShared;
};

}  // namespace fv
