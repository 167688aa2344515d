#pragma once
// One headless GL 4.5 context for a whole test program (makeHeadlessGl: EGL, else a
// hidden window under xvfb-run). Where neither can be had the GL tests skip,
// saying why, rather than fail.

#include <GlContext.h>

#include <fv/core/Error.h>

#include <memory>
#include <string>

namespace fv::test {

inline std::string& glTestWhy() {
  static std::string why;
  return why;
}

inline GlContext* glTestWindow() {
  static std::unique_ptr<GlContext> gl;
  static bool tried = false;
  if (!tried) {
    tried = true;
    try {
      gl = makeHeadlessGl(64, 64, "test");
    } catch (const Error& e) {
      glTestWhy() = e.what();
    }
  }
  return gl.get();
}

}  // namespace fv::test

#define FV_REQUIRE_GL() \
  if (!fv::test::glTestWindow()) GTEST_SKIP() << fv::test::glTestWhy()
