#include "EglContext.h"

#include <fv/core/Error.h>

#include <epoxy/gl.h>

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <vector>

namespace fv {
namespace {

bool hasExtension(const char* list, const std::string& name) {
  if (!list) return false;
  std::istringstream in(list);
  for (std::string e; in >> e;)
    if (e == name) return true;
  return false;
}

std::string eglErrorText() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(eglGetError()));
  return buf;
}

class EglSharedContext final : public SharedGlContext {
 public:
  EglSharedContext(EGLDisplay display, EGLContext context) : mDisplay(display), mContext(context) {}
  ~EglSharedContext() override { eglDestroyContext(mDisplay, mContext); }

 private:
  // The rendering API is per thread in EGL (OpenGL ES unless bound): bind it on the
  // worker too.
  void makeCurrent() override {
    eglBindAPI(EGL_OPENGL_API);
    eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, mContext);
  }
  void release() override { eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }

  EGLDisplay mDisplay;
  EGLContext mContext;
};

}  // namespace

EGLContext EglContext::createContext(EGLContext share) const {
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION_KHR, 4, EGL_CONTEXT_MINOR_VERSION_KHR, 5,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR,
                            EGL_CONTEXT_FLAGS_KHR,
                            EGL_CONTEXT_OPENGL_FORWARD_COMPATIBLE_BIT_KHR | (mDebug ? EGL_CONTEXT_OPENGL_DEBUG_BIT_KHR : 0),
                            EGL_NONE};
  return eglCreateContext(mDisplay, mConfig ? mConfig : EGL_NO_CONFIG_KHR, share, attribs);
}

EglContext::EglContext(bool debug) : mDebug(debug) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client) throw Error("no EGL with client extensions (libEGL missing or too old)");
  std::vector<EGLDisplay> candidates;
  if (hasExtension(client, "EGL_EXT_device_enumeration") && hasExtension(client, "EGL_EXT_platform_device")) {
    EGLint n = 0;
    if (eglQueryDevicesEXT(0, nullptr, &n) && n > 0) {
      std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(n));
      eglQueryDevicesEXT(n, devices.data(), &n);
      devices.resize(static_cast<std::size_t>(std::max<EGLint>(n, 0)));
      // A GPU before Mesa's software device, which every Mesa lists too.
      for (int software = 0; software < 2; ++software)
        for (EGLDeviceEXT d : devices)
          if (hasExtension(eglQueryDeviceStringEXT(d, EGL_EXTENSIONS), "EGL_MESA_device_software") == (software == 1))
            candidates.push_back(eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, d, nullptr));
    }
  }
  if (hasExtension(client, "EGL_MESA_platform_surfaceless"))
    candidates.push_back(eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr));
  std::string why = "no EGL device or surfaceless platform";
  for (EGLDisplay d : candidates) {
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, nullptr, nullptr)) {
      why = "no EGL display could be initialised (" + eglErrorText() + ")";
      continue;
    }
    mDisplay = d;
    const char* ext = eglQueryString(d, EGL_EXTENSIONS);
    mConfig = nullptr;
    if (!hasExtension(ext, "EGL_KHR_no_config_context")) {
      const EGLint want[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint count = 0;
      if (!eglChooseConfig(d, want, &mConfig, 1, &count) || count < 1) mConfig = nullptr;
    }
    if (!hasExtension(ext, "EGL_KHR_surfaceless_context") || !hasExtension(ext, "EGL_KHR_create_context")) {
      why = "its EGL display draws on no surface-less GL 4.5 context";
    } else if (!eglBindAPI(EGL_OPENGL_API)) {
      why = "its EGL has no OpenGL (" + eglErrorText() + ")";
    } else if ((mContext = createContext(EGL_NO_CONTEXT)) == EGL_NO_CONTEXT) {
      why = "no OpenGL 4.5 core context through EGL (" + eglErrorText() + ")";
    } else if (!eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, mContext)) {
      why = "the EGL context cannot be made current (" + eglErrorText() + ")";
      eglDestroyContext(d, mContext);
      mContext = EGL_NO_CONTEXT;
    } else {
      if (debug) enableGlDebugOutput();
      return;
    }
    eglTerminate(d);
    mDisplay = EGL_NO_DISPLAY;
  }
  throw Error(why);
}

EglContext::~EglContext() {
  mShared.reset();
  eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(mDisplay, mContext);
  eglTerminate(mDisplay);
}

std::string EglContext::glDescription() const { return currentGlDescription() + " (EGL)"; }

SharedGlContext* EglContext::sharedContext() {
  if (!mShared)
    if (EGLContext c = createContext(mContext); c != EGL_NO_CONTEXT) mShared = std::make_unique<EglSharedContext>(mDisplay, c);
  return mShared.get();
}

}  // namespace fv
