#include <fv/render/DepthPyramid.h>

#include <fv/render/ForestRenderer.h>

#include <gtest/gtest.h>

namespace {

// 64 × 48 frame looking down -z from the origin, near plane 1 (reversed Z: depth 1
// there, 1/d at distance d): a wall at distance 2 (depth 0.5) over x < 40, nothing
// (depth 0) beyond.
struct Scene {
  fv::DepthPyramid pyramid;
  glm::mat4 mvp;
  Scene() {
    std::vector<float> depth(64 * 48);
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) depth[y * 64 + x] = x < 40 ? 0.5f : 0.0f;
    pyramid.build(depth, 64, 48);
    mvp = glm::mat4(fv::reversedZProjection(90.0, 64.0 / 48.0, 1.0));
  }
  // A box of side `s` centred at (x, y, -d).
  bool hidden(float x, float y, float d, float s = 0.2f, float marginPx = 0.0f, float depthSlack = 0.0f) const {
    return pyramid.hidden(mvp, glm::vec3(x - s / 2, y - s / 2, -d - s / 2), glm::vec3(x + s / 2, y + s / 2, -d + s / 2),
                          marginPx, depthSlack);
  }
};

}  // namespace

TEST(DepthPyramid, EachLevelKeepsTheFarthestDepthOfItsSquare) {
  std::vector<float> depth(5 * 3, 0.9f);
  depth[2 * 5 + 4] = 0.1f;  // the last texel of an odd-sized frame
  fv::DepthPyramid p;
  p.build(depth, 5, 3);
  EXPECT_FLOAT_EQ(p.farthest(0, 0, 4, 2), 0.1f);
  EXPECT_FLOAT_EQ(p.farthest(0, 0, 3, 1), 0.9f);
  EXPECT_FLOAT_EQ(p.farthest(4, 2, 4, 2), 0.1f);
  EXPECT_FLOAT_EQ(p.farthest(-10, -10, 100, 100), 0.1f);  // clamped to the frame
  EXPECT_FLOAT_EQ(p.farthest(10, 10, 20, 20), 1.0f);      // off it: nothing shows there
}

TEST(DepthPyramid, OnlyABoxWhollyBehindWhatTheFrameHoldsIsHidden) {
  const Scene s;
  EXPECT_TRUE(s.hidden(0.0f, 0.0f, 4.0f)) << "behind the wall";
  EXPECT_FALSE(s.hidden(0.0f, 0.0f, 1.5f)) << "in front of it";
  EXPECT_FALSE(s.hidden(0.0f, 0.0f, 2.0f, 0.5f)) << "through it";
  EXPECT_FALSE(s.hidden(3.0f, 0.0f, 4.0f)) << "beside it, where the frame is empty";
  EXPECT_FALSE(s.hidden(1.45f, 0.0f, 4.0f, 0.5f)) << "over its edge";
  EXPECT_FALSE(s.hidden(0.0f, 0.0f, 1.0f, 0.4f)) << "across the near plane";
  EXPECT_FALSE(s.hidden(0.0f, 0.0f, -3.0f)) << "behind the eye";
  EXPECT_TRUE(s.hidden(0.0f, 40.0f, 4.0f)) << "off the frame";
}

// What draws past its box (a splat) asks with a margin: the box at x 0.8-1.0, 4
// away, spans pixels 36.7-38.2 (pixel x = 32 + 24 x / d); the wall ends at pixel 40.
TEST(DepthPyramid, AMarginWidensTheBoxOnScreen) {
  const Scene s;
  EXPECT_TRUE(s.hidden(0.9f, 0.0f, 4.0f, 0.2f, 0.0f));
  EXPECT_TRUE(s.hidden(0.9f, 0.0f, 4.0f, 0.2f, 2.0f)) << "reaches pixel 39, behind the wall";
  EXPECT_FALSE(s.hidden(0.9f, 0.0f, 4.0f, 0.2f, 3.0f)) << "reaches pixel 40, beside it";
}

// ... and a depth slack: the box 2.2-2.4 away, behind the wall at 2.
TEST(DepthPyramid, ADepthSlackBringsTheBoxNearer) {
  const Scene s;
  EXPECT_TRUE(s.hidden(0.0f, 0.0f, 2.3f, 0.2f, 0.0f, 0.0f));
  EXPECT_TRUE(s.hidden(0.0f, 0.0f, 2.3f, 0.2f, 0.0f, 0.15f)) << "2.05 away, still behind";
  EXPECT_FALSE(s.hidden(0.0f, 0.0f, 2.3f, 0.2f, 0.0f, 0.25f)) << "1.95 away, in front";
  EXPECT_FALSE(s.hidden(0.0f, 0.0f, 2.3f, 0.2f, 0.0f, 2.5f)) << "past the eye";
}

TEST(DepthPyramid, AnEmptyPyramidHidesNothing) {
  fv::DepthPyramid p;
  EXPECT_FALSE(p.hidden(glm::mat4(1.0f), glm::vec3(0.0f), glm::vec3(1.0f)));
}
