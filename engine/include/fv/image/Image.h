#pragma once
// Linear RGBA float images, and their PNG (8-bit, via stb) and OpenEXR (half) files.
// Pixels are row-major from the top-left; alpha is coverage (0 where nothing was hit).

#include <glm/vec4.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <filesystem>
#include <string>
#include <vector>

namespace fv {

struct Image {
  int width = 0, height = 0;
  std::vector<glm::vec4> pixels;

  Image() = default;
  Image(int w, int h, glm::vec4 fill = glm::vec4(0.0f)) : width(w), height(h), pixels(std::size_t(w) * h, fill) {}
  glm::vec4& at(int x, int y) { return pixels[std::size_t(y) * width + x]; }
  const glm::vec4& at(int x, int y) const { return pixels[std::size_t(y) * width + x]; }
};

// Each throws fv::Error with the path on failure; writes are atomic. PNG is opaque RGB
// (alpha dropped), EXR keeps RGBA.
void writePng(const std::filesystem::path& path, const Image& image);
void writeExr(const std::filesystem::path& path, const Image& image);
Image readPng(const std::filesystem::path& path);
// The decoder's pixel buffer, held as it came: copied, an 8K texture's peak was twice
// its 192 MB.
class PixelBuffer {
 public:
  PixelBuffer() = default;
  PixelBuffer(unsigned char* data, std::size_t size, void (*release)(void*)) : mData(data, release), mSize(size) {}
  bool empty() const { return mSize == 0; }
  std::size_t size() const { return mSize; }
  const unsigned char& operator[](std::size_t i) const { return mData.get()[i]; }

 private:
  std::unique_ptr<unsigned char, void (*)(void*)> mData{nullptr, &std::free};
  std::size_t mSize = 0;
};

// 8-bit RGB, as model textures are read: a quarter of Image's bytes, and an 8K
// texture is 192 MB of it.
struct Rgb8Image {
  int width = 0, height = 0;
  PixelBuffer rgb;  // row-major from the top-left
};
// Any format stb_image reads (PNG, JPEG, TGA, BMP, PSD, GIF, HDR, PNM), of a
// regular file; throws fv::Error with the path and the reason, also for an image
// over `maxBytes` as RGB or one whose header claims more pixels than its bytes can
// hold (checked before anything is allocated).
Rgb8Image readRgb8(const std::filesystem::path& path, std::uint64_t maxBytes = 1ull << 30);
// The same from an encoded file in memory (a GLB's embedded texture); `name` is
// what errors say.
Rgb8Image readRgb8Memory(const unsigned char* data, std::size_t size, const std::string& name,
                         std::uint64_t maxBytes = 1ull << 30);
// Box-filters a supersampled image down by an integer factor.
Image downsample(const Image& image, int factor);

}  // namespace fv
