#include "EglContext.h"

#include <fv/core/Error.h>

#include <epoxy/gl.h>

#include <dlfcn.h>

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <utility>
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
    // Without a context the worker's GL calls make no buffer, and its arena says so;
    // this says why.
    if (!eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, mContext))
      std::fprintf(stderr, "EGL: the worker's shared context cannot be made current (%s)\n", eglErrorText().c_str());
  }
  // The thread's EGL state goes with its context: the worker may end after this.
  void release() override {
    eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglReleaseThread();
  }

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
  // libepoxy aborts the process when its first EGL call finds no libEGL: ask first,
  // so that a machine without one falls back to a window.
  if (!dlopen("libEGL.so.1", RTLD_LAZY | RTLD_LOCAL)) throw Error("no libEGL.so.1");
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client) throw Error("no EGL with client extensions (libEGL missing or too old)");
  std::vector<std::pair<EGLDisplay, std::string>> candidates;  // and what to call it in an error
  if (hasExtension(client, "EGL_EXT_device_enumeration") && hasExtension(client, "EGL_EXT_platform_device")) {
    EGLint n = 0;
    if (eglQueryDevicesEXT(0, nullptr, &n) && n > 0) {
      std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(n));
      eglQueryDevicesEXT(n, devices.data(), &n);
      devices.resize(static_cast<std::size_t>(std::max<EGLint>(n, 0)));
      // A GPU before Mesa's software device, which every Mesa lists too.
      for (int software = 0; software < 2; ++software)
        for (std::size_t i = 0; i < devices.size(); ++i)
          if (hasExtension(eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS), "EGL_MESA_device_software") == (software == 1))
            candidates.emplace_back(eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr),
                                    "device " + std::to_string(i) + (software ? " (software)" : ""));
    }
  }
  if (hasExtension(client, "EGL_MESA_platform_surfaceless"))
    candidates.emplace_back(eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), "surfaceless");
  if (candidates.empty()) throw Error("no EGL device or surfaceless platform");
  std::string whys;  // every candidate's reason, not only the last one's
  for (const auto& [d, name] : candidates) {
    std::string why;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, nullptr, nullptr)) {
      whys += (whys.empty() ? "" : "; ") + name + ": cannot be initialised (" + eglErrorText() + ")";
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
      why = "no EGL_KHR_surfaceless_context or EGL_KHR_create_context";
    } else if (!eglBindAPI(EGL_OPENGL_API)) {
      why = "no OpenGL API (" + eglErrorText() + ")";
    } else if ((mContext = createContext(EGL_NO_CONTEXT)) == EGL_NO_CONTEXT) {
      why = "no OpenGL 4.5 core context (" + eglErrorText() + ")";
    } else if (!eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, mContext)) {
      why = "its context cannot be made current (" + eglErrorText() + ")";
      eglDestroyContext(d, mContext);
      mContext = EGL_NO_CONTEXT;
    } else {
      if (debug) enableGlDebugOutput();
      return;
    }
    whys += (whys.empty() ? "" : "; ") + name + ": " + why;
    mDisplay = EGL_NO_DISPLAY;
  }
  throw Error(whys);
}

// The display stays initialised: EGL hands out one display per device, and
// terminating it would take every other context on it along.
EglContext::~EglContext() {
  mShared.reset();
  eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(mDisplay, mContext);
}

std::string EglContext::glDescription() const { return currentGlDescription() + " (EGL)"; }

SharedGlContext* EglContext::sharedContext() {
  if (!mShared)
    if (EGLContext c = createContext(mContext); c != EGL_NO_CONTEXT) mShared = std::make_unique<EglSharedContext>(mDisplay, c);
  return mShared.get();
}

}  // namespace fv
