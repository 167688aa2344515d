#include <fv/render/DepthPyramid.h>

#include <algorithm>
#include <cmath>

namespace fv {

void DepthPyramid::build(std::vector<float>& depth, int width, int height) {
  // The levels' storage is kept from frame to frame: no allocation once the size is set.
  mWidth.assign(1, width);
  mHeight.assign(1, height);
  while (mWidth.back() > 1 || mHeight.back() > 1) {
    mWidth.push_back((mWidth.back() + 1) / 2);
    mHeight.push_back((mHeight.back() + 1) / 2);
  }
  mLevels.resize(mWidth.size());
  mLevels[0].swap(depth);
  mLevels[0].resize(std::size_t(width) * height);
  for (std::size_t l = 1; l < mLevels.size(); ++l) {
    const int w = mWidth[l - 1], h = mHeight[l - 1], nw = mWidth[l], nh = mHeight[l];
    const std::vector<float>& src = mLevels[l - 1];
    std::vector<float>& dst = mLevels[l];
    dst.resize(std::size_t(nw) * nh);
    for (int y = 0; y < nh; ++y) {
      const int y0 = 2 * y, y1 = std::min(2 * y + 1, h - 1);
      for (int x = 0; x < nw; ++x) {
        const int x0 = 2 * x, x1 = std::min(2 * x + 1, w - 1);
        dst[std::size_t(y) * nw + x] = std::min(std::min(src[std::size_t(y0) * w + x0], src[std::size_t(y0) * w + x1]),
                                                std::min(src[std::size_t(y1) * w + x0], src[std::size_t(y1) * w + x1]));
      }
    }
  }
}

float DepthPyramid::farthest(int x0, int y0, int x1, int y1) const {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, width() - 1);
  y1 = std::min(y1, height() - 1);
  if (x0 > x1 || y0 > y1) return 1.0f;  // off the frame: nothing of it can show
  // The level where the rectangle spans at most 8 texels a side. On the isosurface
  // 10M's framing view at 1 px, 2 texels a side found 40% fewer of the cut's hidden
  // triangles, the full-resolution level 7% more at 1.6x the test's cost.
  constexpr int kSpan = 7;
  std::size_t level = 0;
  while (level + 1 < mLevels.size() && ((x1 >> level) - (x0 >> level) > kSpan || (y1 >> level) - (y0 >> level) > kSpan)) ++level;
  const std::vector<float>& l = mLevels[level];
  const int w = mWidth[level];
  float f = 1.0f;
  for (int y = y0 >> level; y <= (y1 >> level); ++y)
    for (int x = x0 >> level; x <= (x1 >> level); ++x) f = std::min(f, l[std::size_t(y) * w + x]);
  return f;
}

bool DepthPyramid::hidden(const glm::mat4& mvp, const glm::vec3& lo, const glm::vec3& hi, float marginPx,
                          float depthSlack) const {
  if (empty()) return false;
  double minX = INFINITY, minY = INFINITY, maxX = -INFINITY, maxY = -INFINITY, nearest = 0.0;
  double closest = INFINITY, nearClip = 0.0;  // the corners' least w (eye distance) and that corner's z
  for (int k = 0; k < 8; ++k) {
    const double p[3] = {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z};
    double c[4];
    for (int r = 0; r < 4; ++r) c[r] = double(mvp[0][r]) * p[0] + double(mvp[1][r]) * p[1] + double(mvp[2][r]) * p[2] + mvp[3][r];
    // Behind the eye or past the near plane (depth above 1): clipped there, and
    // what is left may show anywhere. The depth is linear in the box's corners'
    // view distance, so its largest value over the box is at a corner.
    if (!(c[3] > 0.0) || c[2] > c[3]) return false;
    const double x = (c[0] / c[3] * 0.5 + 0.5) * width(), y = (c[1] / c[3] * 0.5 + 0.5) * height();
    minX = std::min(minX, x);
    maxX = std::max(maxX, x);
    minY = std::min(minY, y);
    maxY = std::max(maxY, y);
    nearest = std::max(nearest, c[2] / c[3]);
    if (c[3] < closest) {
      closest = c[3];
      nearClip = c[2];
    }
  }
  if (depthSlack > 0.0f) {
    // Reversed Z is z / w with z constant (the near plane) over a perspective view:
    // the nearest depth, brought depthSlack nearer, is z / (w - depthSlack).
    if (closest - depthSlack <= 0.0) return false;
    nearest = std::max(nearest, nearClip / (closest - depthSlack));
    if (nearest > 1.0) return false;
  }
  // The pixels whose centres (i + 0.5) the projection covers, widened by 1/16 px:
  // the GPU snaps vertices to 1/256 px, and its float matrix is not this double
  // arithmetic. (A whole pixel of margin, tried first, more than doubled a small
  // cluster's rectangle: on the isosurface 10M's framing view at 1 px it found 41%
  // of the cut's leaf triangles hidden, this 49%.)
  const double slack = 1.0 / 16.0 + marginPx;
  // (None covered: no fragment, so nothing of it can show.)
  const auto first = [&](double v) { return int(std::clamp(std::ceil(v - 0.5 - slack), -1e9, 1e9)); };
  const auto last = [&](double v) { return int(std::clamp(std::floor(v - 0.5 + slack), -1e9, 1e9)); };
  const float far = farthest(first(minX), first(minY), last(maxX), last(maxY));
  // Hidden only when clearly behind: relative slack for the float depth the GPU wrote.
  return nearest < double(far) * (1.0 - 1e-5);
}

}  // namespace fv
