#pragma once
// One hidden GL 4.5 window for a whole test program (GL tests run under xvfb-run;
// without a DISPLAY they skip rather than fail).

#include <GlWindow.h>

#include <cstdlib>
#include <memory>

namespace fv::test {

inline GlWindow* glTestWindow() {
  static std::unique_ptr<GlWindow> w;
  static bool tried = false;
  if (!tried) {
    tried = true;
    if (std::getenv("DISPLAY")) w = std::make_unique<GlWindow>(64, 64, "test", false);
  }
  return w.get();
}

}  // namespace fv::test

#define FV_REQUIRE_GL() \
  if (!fv::test::glTestWindow()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)"
