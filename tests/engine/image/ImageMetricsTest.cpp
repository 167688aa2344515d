// The image metrics on images whose errors are known in closed form.

#include <fv/core/Error.h>
#include <fv/image/ImageMetrics.h>

#include <gtest/gtest.h>

#include <cmath>

namespace {

fv::Image gray(int w, int h, float v, float alpha = 1.0f) { return fv::Image(w, h, glm::vec4(v, v, v, alpha)); }

}  // namespace

TEST(ImageMetrics, IdenticalImagesAreExact) {
  fv::Image a(32, 24);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) a.at(x, y) = glm::vec4(x / 31.0f, y / 23.0f, 0.5f, 1.0f);
  const fv::ImageError e = fv::compareImages(a, a);
  EXPECT_EQ(e.mse, 0.0);
  EXPECT_EQ(e.psnr, 100.0);  // the cap
  EXPECT_NEAR(e.ssim, 1.0, 1e-12);
  EXPECT_EQ(e.coverageError, 0.0);
}

TEST(ImageMetrics, PsnrOfAConstantOffsetIsTwentyDecibels) {
  // Every channel off by 0.1: MSE 0.01, PSNR = 10 log10(1 / 0.01) = 20 dB.
  EXPECT_NEAR(fv::psnr(gray(16, 16, 0.6f), gray(16, 16, 0.5f)), 20.0, 1e-4);
  // Half the pixels off by 1 in one of three channels: MSE 1/6, PSNR 10 log10(6).
  fv::Image a = gray(16, 16, 0.0f), b = gray(16, 16, 0.0f);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x) a.at(x, y).r = 1.0f;
  EXPECT_NEAR(fv::psnr(a, b), 10.0 * std::log10(6.0), 1e-4);
}

TEST(ImageMetrics, PixelSquaredErrorIsTheMeanOverRgbOfClampedDifferences) {
  EXPECT_NEAR(fv::pixelSquaredError(glm::vec4(0.6f, 0.5f, 0.5f, 1.0f), glm::vec4(0.5f, 0.5f, 0.5f, 0.0f)), 0.01 / 3.0, 1e-7);
  // Out of [0, 1] counts as its bound (as in PSNR); alpha does not count.
  EXPECT_NEAR(fv::pixelSquaredError(glm::vec4(2.0f, -1.0f, 0.0f, 0.0f), glm::vec4(0.0f, 1.0f, 0.0f, 1.0f)), 2.0 / 3.0, 1e-7);
  // Summed over an image it is the MSE compareImages reports.
  fv::Image a = gray(8, 8, 0.2f), b = gray(8, 8, 0.25f);
  a.at(3, 4) = glm::vec4(1.0f, 0.0f, 0.5f, 1.0f);
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) sum += fv::pixelSquaredError(a.pixels[i], b.pixels[i]);
  EXPECT_NEAR(sum / 64.0, fv::compareImages(a, b).mse, 1e-12);
}

TEST(ImageMetrics, SsimOfFlatImagesIsTheLuminanceTerm) {
  // Flat windows: variance and covariance vanish, so SSIM is
  // (2 mx my + C1) / (mx^2 + my^2 + C1) with C1 = (0.01)^2.
  const double c1 = 1e-4, mx = 0.5, my = 0.6;
  EXPECT_NEAR(fv::ssimLuminance(gray(32, 32, 0.5f), gray(32, 32, 0.6f)), (2 * mx * my + c1) / (mx * mx + my * my + c1), 1e-5);
}

TEST(ImageMetrics, SsimSeesStructureThatPsnrDoesNot) {
  // A checkerboard against its inverse: anticorrelated structure, SSIM near -1.
  fv::Image a(32, 32), b(32, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const float v = ((x + y) & 1) ? 0.8f : 0.2f;
      a.at(x, y) = glm::vec4(v, v, v, 1.0f);
      b.at(x, y) = glm::vec4(1.0f - v, 1.0f - v, 1.0f - v, 1.0f);
    }
  EXPECT_LT(fv::ssimLuminance(a, b), -0.9);
  EXPECT_NEAR(fv::ssimLuminance(a, b), fv::ssimLuminance(b, a), 1e-12);
  // Light noise keeps SSIM high; the same MSE as a structural change, or less.
  fv::Image n = a;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) n.at(x, y) += glm::vec4(((x * 7 + y * 13) % 5 - 2) * 0.01f);
  EXPECT_GT(fv::ssimLuminance(n, a), 0.95);
}

TEST(ImageMetrics, CoverageErrorCountsPixelsCoveredInOnlyOne) {
  fv::Image a = gray(10, 10, 0.5f, 1.0f), b = gray(10, 10, 0.5f, 1.0f);
  for (int x = 0; x < 10; ++x) a.at(x, 0).a = 0.0f;  // 10 uncovered in a
  for (int x = 0; x < 5; ++x) b.at(x, 9).a = 0.0f;   // 5 uncovered in b
  b.at(0, 0).a = 0.0f;                               // uncovered in both: no error
  EXPECT_NEAR(fv::coverageError(a, b), 14.0 / 100.0, 1e-12);
}

TEST(ImageMetrics, DifferentSizesAreAnError) {
  EXPECT_THROW(fv::compareImages(gray(10, 10, 0.5f), gray(10, 11, 0.5f)), fv::Error);
}
