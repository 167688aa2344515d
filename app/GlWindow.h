#pragma once
// The GLFW window and its GL 4.5 core context. GLFW needs a display (Xvfb when
// there is no screen); headless runs use a hidden one only where EGL gives no
// context (makeHeadlessGl).

#include "GlContext.h"

#include <memory>
#include <string>

struct GLFWwindow;

namespace fv {

class GlWindow final : public GlContext {
 public:
  // Throws fv::Error when there is no display or no GL 4.5 core context.
  GlWindow(int width, int height, const std::string& title, bool visible, bool debug = false);
  ~GlWindow() override;
  GlWindow(const GlWindow&) = delete;
  GlWindow& operator=(const GlWindow&) = delete;

  GLFWwindow* handle() const { return mWindow; }
  bool shouldClose() const;
  void swap();
  void framebufferSize(int* w, int* h) const;
  std::string glDescription() const override;
  // A hidden window's context (GlContext::sharedContext).
  SharedGlContext* sharedContext() override;

 private:
  GLFWwindow* mWindow = nullptr;
  std::unique_ptr<SharedGlContext> mShared;
};

}  // namespace fv
