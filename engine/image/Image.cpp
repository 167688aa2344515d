#include <fv/image/Image.h>

#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/ReadFile.h>

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <stb_image.h>
#include <stb_image_write.h>


#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace fv {
namespace {

std::uint8_t toByte(float v) { return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); }

void appendBytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}

}  // namespace

void writePng(const std::filesystem::path& path, const Image& image) {
  // Opaque RGB: pixels are already composited over the background; alpha (coverage)
  // is kept only in EXR.
  std::vector<std::uint8_t> bytes(std::size_t(image.width) * image.height * 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) bytes[i * 3 + c] = toByte(image.pixels[i][c]);
  std::string png;
  if (!stbi_write_png_to_func(appendBytes, &png, image.width, image.height, 3, bytes.data(), image.width * 3))
    throw errorInFile(path.string(), "PNG encoding failed");
  writeFileAtomically(path, png);
}

namespace {
// An EXR file in memory, so that it reaches the disk as the PNGs do: through
// writeFileAtomically (a temporary unique to the process, fsync, rename).
class MemoryOStream : public Imf::OStream {
 public:
  MemoryOStream() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    if (mAt + std::size_t(n) > mBytes.size()) mBytes.resize(mAt + std::size_t(n));
    std::copy(c, c + n, mBytes.begin() + static_cast<std::ptrdiff_t>(mAt));
    mAt += std::size_t(n);
  }
  std::uint64_t tellp() override { return mAt; }
  void seekp(std::uint64_t pos) override { mAt = static_cast<std::size_t>(pos); }
  const std::string& bytes() const { return mBytes; }

 private:
  std::string mBytes;
  std::size_t mAt = 0;
};
}  // namespace

void writeExr(const std::filesystem::path& path, const Image& image) {
  std::vector<Imf::Rgba> px(image.pixels.size());
  for (std::size_t i = 0; i < px.size(); ++i)
    px[i] = Imf::Rgba(image.pixels[i].r, image.pixels[i].g, image.pixels[i].b, image.pixels[i].a);
  MemoryOStream out;
  try {
    Imf::RgbaOutputFile file(out, Imf::Header(image.width, image.height), Imf::WRITE_RGBA);
    file.setFrameBuffer(px.data(), 1, static_cast<std::size_t>(image.width));
    file.writePixels(image.height);
  } catch (const std::exception& e) {
    throw errorInFile(path.string(), std::string("EXR encoding failed: ") + e.what());
  }
  writeFileAtomically(path, out.bytes());
}

Image readPng(const std::filesystem::path& path) {
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 4);
  if (!data) throw errorInFile(path.string(), std::string("cannot read PNG: ") + stbi_failure_reason());
  Image img(w, h);
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    img.pixels[i] = glm::vec4(data[i * 4], data[i * 4 + 1], data[i * 4 + 2], data[i * 4 + 3]) / 255.0f;
  stbi_image_free(data);
  return img;
}

namespace {
Rgb8Image takeRgb8(unsigned char* data, int w, int h) {
  Rgb8Image img;
  img.width = w;
  img.height = h;
  img.rgb = PixelBuffer(data, std::size_t(w) * std::size_t(h) * 3, &stbi_image_free);
  return img;
}

// What a header may claim before anything is allocated for it: stb reserves
// width x height x 3 bytes as the header says, and fills what the data lacks (a
// 57-byte BMP claiming 20000 x 20000 pixels took 2.4 GB). `head` is the file's
// `bytes` bytes. Any image over maxBytes as RGB is refused; an uncompressed one
// (BMP without RLE, PNM, TGA of types 1-3) must hold at least a bit a pixel.
// Compressed formats may be far smaller than their pixels (a flat RLE TGA is 32
// pixels a byte): the cap bounds them.
void checkClaim(const std::string& name, int w, int h, const unsigned char* head, std::size_t bytes, std::uint64_t maxBytes) {
  const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
  if (pixels * 3 > maxBytes)
    throw errorInFile(name, "an image of " + std::to_string(w) + " x " + std::to_string(h) + " pixels, over the " +
                                std::to_string(maxBytes >> 20) + " MB an image may take");
  const auto starts = [&](std::string_view magic) {
    return bytes >= magic.size() && std::memcmp(head, magic.data(), magic.size()) == 0;
  };
  const std::uint32_t bmpCompression = bytes >= 34 ? head[30] | head[31] << 8 | head[32] << 16 | std::uint32_t(head[33]) << 24 : 0;
  const bool bmp = starts("BM") && bmpCompression != 1 && bmpCompression != 2;  // all but RLE8 and RLE4
  const bool pnm = bytes >= 2 && head[0] == 'P' && head[1] >= '1' && head[1] <= '6';
  // TGA has no magic: what is none of stb's other formats and says type 1-3.
  const bool other = starts("\x89PNG") || starts("\xFF\xD8") || starts("BM") || starts("GIF8") || starts("8BPS") ||
                     starts("#?") || starts("PIC") || starts("\x53\x80\xF6\x34") || pnm;
  const bool tga = !other && bytes >= 3 && head[2] >= 1 && head[2] <= 3;
  if ((bmp || pnm || tga) && bytes < pixels / 8)
    throw errorInFile(name, "its header claims " + std::to_string(w) + " x " + std::to_string(h) + " pixels, more than its " +
                                std::to_string(bytes) + " bytes can hold");
}
}  // namespace

Rgb8Image readRgb8(const std::filesystem::path& path, std::uint64_t maxBytes) {
  // A regular file only (a FIFO named as a texture waited forever), read whole, then
  // decoded as an embedded image is: one way through stb.
  const std::string bytes = readSmallFile(path, maxBytes);
  return readRgb8Memory(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), path.string(), maxBytes);
}

Rgb8Image readRgb8Memory(const unsigned char* bytes, std::size_t size, const std::string& name, std::uint64_t maxBytes) {
  int w = 0, h = 0, n = 0;
  if (size > static_cast<std::size_t>(INT32_MAX)) throw errorInFile(name, "an embedded image over 2 GB");
  if (!stbi_info_from_memory(bytes, static_cast<int>(size), &w, &h, &n))
    throw errorInFile(name, std::string("cannot read the image: ") + stbi_failure_reason());
  checkClaim(name, w, h, bytes, size, maxBytes);
  unsigned char* data = stbi_load_from_memory(bytes, static_cast<int>(size), &w, &h, &n, 3);
  if (!data) throw errorInFile(name, std::string("cannot read the image: ") + stbi_failure_reason());
  return takeRgb8(data, w, h);
}

Image downsample(const Image& image, int factor) {
  Image out(image.width / factor, image.height / factor);
  const float inv = 1.0f / float(factor * factor);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      glm::vec4 s(0.0f);
      for (int j = 0; j < factor; ++j)
        for (int i = 0; i < factor; ++i) s += image.at(x * factor + i, y * factor + j);
      out.at(x, y) = s * inv;
    }
  return out;
}

}  // namespace fv
