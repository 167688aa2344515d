#include <fv/image/ImageMetrics.h>

#include <fv/core/Error.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fv {
namespace {

void checkSizes(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.pixels.size() != b.pixels.size())
    throw Error("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) + " vs " +
                std::to_string(b.width) + "x" + std::to_string(b.height));
}

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

double mseOf(const Image& a, const Image& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) s += pixelSquaredError(a.pixels[i], b.pixels[i]);
  return a.pixels.empty() ? 0.0 : s / double(a.pixels.size());
}

std::vector<double> luminance(const Image& img) {
  std::vector<double> y(img.pixels.size());
  for (std::size_t i = 0; i < y.size(); ++i) {
    const auto& p = img.pixels[i];
    y[i] = 0.2126 * clamp01(p.r) + 0.7152 * clamp01(p.g) + 0.0722 * clamp01(p.b);
  }
  return y;
}

}  // namespace

double pixelSquaredError(const glm::vec4& a, const glm::vec4& reference) {
  double s = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double d = clamp01(a[c]) - clamp01(reference[c]);
    s += d * d;
  }
  return s / 3.0;
}

double psnr(const Image& a, const Image& b) {
  checkSizes(a, b);
  const double m = mseOf(a, b);
  return m <= 1e-10 ? 100.0 : 10.0 * std::log10(1.0 / m);
}

double ssimLuminance(const Image& a, const Image& b) {
  checkSizes(a, b);
  const std::vector<double> x = luminance(a), y = luminance(b);
  const int w = a.width, h = a.height, win = 8, stride = 4;
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  if (w < win || h < win) {
    // Tiny images: one window over everything.
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
    mx /= double(x.size());
    my /= double(y.size());
    double vx = 0, vy = 0, cxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      vx += (x[i] - mx) * (x[i] - mx);
      vy += (y[i] - my) * (y[i] - my);
      cxy += (x[i] - mx) * (y[i] - my);
    }
    const double n = double(std::max<std::size_t>(1, x.size() - 1));
    vx /= n, vy /= n, cxy /= n;
    return ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
  }
  double sum = 0.0;
  int count = 0;
  for (int y0 = 0; y0 + win <= h; y0 += stride)
    for (int x0 = 0; x0 + win <= w; x0 += stride) {
      double mx = 0, my = 0;
      for (int j = 0; j < win; ++j)
        for (int i = 0; i < win; ++i) {
          const std::size_t k = std::size_t(y0 + j) * w + (x0 + i);
          mx += x[k];
          my += y[k];
        }
      const double n = win * win;
      mx /= n;
      my /= n;
      double vx = 0, vy = 0, cxy = 0;
      for (int j = 0; j < win; ++j)
        for (int i = 0; i < win; ++i) {
          const std::size_t k = std::size_t(y0 + j) * w + (x0 + i);
          vx += (x[k] - mx) * (x[k] - mx);
          vy += (y[k] - my) * (y[k] - my);
          cxy += (x[k] - mx) * (y[k] - my);
        }
      vx /= n - 1;
      vy /= n - 1;
      cxy /= n - 1;
      sum += ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++count;
    }
  return count ? sum / count : 1.0;
}

double coverageError(const Image& a, const Image& b) {
  checkSizes(a, b);
  std::size_t diff = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) diff += (a.pixels[i].a > 0.5f) != (b.pixels[i].a > 0.5f);
  return a.pixels.empty() ? 0.0 : double(diff) / double(a.pixels.size());
}

ImageError compareImages(const Image& a, const Image& reference) {
  ImageError e;
  e.mse = mseOf(a, reference);
  e.psnr = psnr(a, reference);
  e.ssim = ssimLuminance(a, reference);
  e.coverageError = coverageError(a, reference);
  return e;
}

}  // namespace fv
