// PNG and OpenEXR frames as the headless mode writes them: readable, and never seen
// half-written (both go through writeFileAtomically).

#include "../../support/TestUtil.h"

#include <fv/core/Error.h>
#include <fv/image/Image.h>

#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <gtest/gtest.h>

#include <filesystem>

namespace {

fv::Image gradient(int w, int h) {
  fv::Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at(x, y) = glm::vec4(x / float(w), y / float(h), 0.25f, (x + y) % 2 ? 1.0f : 0.0f);
  return img;
}

}  // namespace

TEST(ImageFiles, ExrRoundTripsThroughOpenExrAndLeavesNoTemporary) {
  fv::test::ScratchDir d;
  const fv::Image img = gradient(37, 21);
  fv::writeExr(d / "f.exr", img);
  Imf::RgbaInputFile in((d / "f.exr").c_str());
  const Imath::Box2i win = in.dataWindow();
  const int w = win.max.x - win.min.x + 1, h = win.max.y - win.min.y + 1;
  ASSERT_EQ(w, 37);
  ASSERT_EQ(h, 21);
  Imf::Array2D<Imf::Rgba> px(h, w);
  in.setFrameBuffer(&px[0][0], 1, static_cast<std::size_t>(w));
  in.readPixels(win.min.y, win.max.y);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::vec4 want = img.at(x, y);
      EXPECT_NEAR(float(px[y][x].r), want.r, 1e-3f);
      EXPECT_NEAR(float(px[y][x].g), want.g, 1e-3f);
      EXPECT_NEAR(float(px[y][x].a), want.a, 1e-3f);
    }
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(d.path())) {
    ++files;
    EXPECT_EQ(e.path().filename(), "f.exr");
  }
  EXPECT_EQ(files, 1);
  // A path that cannot be written is an error, and leaves nothing.
  EXPECT_THROW(fv::writeExr(d / "no-such-dir" / "f.exr", img), fv::Error);
}
