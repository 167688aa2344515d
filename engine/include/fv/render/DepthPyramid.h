#pragma once
// The farthest depth over 2^k-pixel squares of a finished frame's depth buffer
// (reversed Z: the smallest value), for asking whether a box would show at all:
// a box whose nearest point is behind the farthest depth over every pixel it
// covers cannot pass the renderer's GREATER depth test anywhere. Conservative: a
// box it calls hidden is hidden; one it calls visible may not be. On the CPU, so it
// costs one read-back per frame and no GPU pass (see ForestRenderer's cluster
// culling for where it is used).

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <vector>

namespace fv {

class DepthPyramid {
 public:
  // `depth`: width × height window depths, bottom row first (GL's order), reversed
  // Z in [0, 1] (0 at infinity, the cleared value). Taken as level 0 without a copy;
  // `depth` is left with the previous level 0's storage, for the next read-back.
  void build(std::vector<float>& depth, int width, int height);
  bool empty() const { return mLevels.empty(); }
  int width() const { return mWidth.empty() ? 0 : mWidth[0]; }
  int height() const { return mHeight.empty() ? 0 : mHeight[0]; }
  // True when no point of the box [lo, hi] (in the frame of `mvp`, which maps to
  // clip space with reversed Z, zero-to-one) can be in front of the frame's depth.
  // A box reaching the near plane, or behind the eye, is never hidden. `marginPx`
  // widens its rectangle on screen, and `depthSlack` (eye distance) brings its nearest
  // point nearer: for splats, which reach past their box and which a pixel averages
  // with its front one when that close behind.
  bool hidden(const glm::mat4& mvp, const glm::vec3& lo, const glm::vec3& hi, float marginPx = 0.0f,
              float depthSlack = 0.0f) const;
  // The farthest depth over pixels [x0, x1] × [y0, y1] (clamped to the frame; 1,
  // the nearest, for a rectangle off it), read from the level where the rectangle
  // spans at most 8 × 8 texels: never nearer than the true farthest depth there.
  float farthest(int x0, int y0, int x1, int y1) const;

 private:
  std::vector<std::vector<float>> mLevels;  // level 0 is the frame itself
  std::vector<int> mWidth, mHeight;
};

}  // namespace fv
