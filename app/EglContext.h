#pragma once
// A headless GL 4.5 core context through EGL, current on the constructing thread
// with no surface (EGL_KHR_surfaceless_context): no X server, no window. The
// display is an EGL device (EGL_EXT_platform_device), a hardware one before Mesa's
// software one (llvmpipe), else Mesa's surfaceless platform. This is what lets a
// bench run on a GPU server with no display, and on the CI machine without Xvfb.

#include "GlContext.h"

#include <epoxy/egl.h>

#include <memory>

namespace fv {

class EglContext final : public GlContext {
 public:
  // Throws fv::Error when EGL has no display or no GL 4.5 core context to give.
  explicit EglContext(bool debug = false);
  ~EglContext() override;
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  std::string glDescription() const override;
  SharedGlContext* sharedContext() override;

 private:
  EGLContext createContext(EGLContext share) const;

  EGLDisplay mDisplay = EGL_NO_DISPLAY;
  EGLConfig mConfig = nullptr;  // null: EGL_KHR_no_config_context
  EGLContext mContext = EGL_NO_CONTEXT;
  bool mDebug = false;
  std::unique_ptr<SharedGlContext> mShared;
};

}  // namespace fv
