#pragma once
// Image error against a reference: PSNR over RGB, SSIM on luminance (Wang et al.
// 2004: 8x8 windows with stride 4, K1 = 0.01, K2 = 0.03, dynamic range 1), and
// coverage error — the fraction of pixels covered (alpha > 0.5) in one image and not
// the other. Images must have the same size; values are in [0, 1].

#include <fv/image/Image.h>

namespace fv {

struct ImageError {
  double mse = 0.0;
  double psnr = 0.0;           // dB; capped at 100 for identical images
  double ssim = 1.0;
  double coverageError = 0.0;  // fraction of all pixels
};

// One pixel's squared error, the mean over RGB (what PSNR averages over the image).
double pixelSquaredError(const glm::vec4& a, const glm::vec4& reference);
double psnr(const Image& a, const Image& reference);
double ssimLuminance(const Image& a, const Image& reference);
double coverageError(const Image& a, const Image& reference);
ImageError compareImages(const Image& a, const Image& reference);

}  // namespace fv
