#pragma once
// The textures a model's materials name (OBJ's map_Kd), read when first sampled and
// kept within a byte budget, the least recently used dropped first: a photogrammetry
// scan names dozens of 8K textures, 192 MB each as RGB, and its faces come grouped
// by material, so few are read twice (one read again and again, faces alternating
// among more than the budget holds, is said once). A texture that cannot be read
// is said once (TriangleSink::warn) and samples as nothing.

#include <fv/image/Image.h>
#include <fv/stage/TriangleSink.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace fv {

// How a coordinate outside [0, 1] reads: glTF's sampler modes, OBJ's -clamp.
enum class TextureWrap { Repeat, Clamp, Mirror };

// Where a model's texture file is: `name` beside `dir`; else with '\\' read as '/'
// and, as a glTF URI, %XX decoded; else by its file name alone beside `dir` (a path
// from the machine that wrote the model, C:\\scans\\t.jpg).
std::filesystem::path findTextureFile(const std::filesystem::path& dir, const std::string& name);

class TextureCache {
 public:
  explicit TextureCache(std::uint64_t budgetBytes = 1ull << 30) : mBudget(budgetBytes) {}
  // A texture's id for sample(); the same file, however spelt (./a.png, sub/../a.png),
  // gives the same id.
  int add(const std::filesystem::path& path);
  // An encoded image held by the model file (a GLB's), kept encoded until sampled;
  // `name` ("model.glb: texture 0") identifies it.
  int addEncoded(const std::string& name, const unsigned char* data, std::size_t size);
  // The texel colour at (u, v), bilinear (v up, as OBJ has it), outside [0, 1] as
  // `wrapU` and `wrapV` say; none when the texture cannot be read (`sink` hears
  // why, once).
  std::optional<std::uint32_t> sample(int id, double u, double v, TriangleSink& sink, TextureWrap wrapU = TextureWrap::Repeat,
                                      TextureWrap wrapV = TextureWrap::Repeat);

 private:
  struct Entry {
    std::filesystem::path path;
    std::vector<unsigned char> encoded;  // an embedded image's file bytes; empty: read `path`
    Rgb8Image image;
    bool failed = false;
    std::uint64_t lastUse = 0;
    int reads = 0;
  };
  const Rgb8Image* load(Entry& e, TriangleSink& sink);

  std::vector<Entry> mEntries;
  std::unordered_map<std::string, int> mByName;  // path or embedded name: id
  std::uint64_t mBudget, mResident = 0, mClock = 0;
  bool mThrashSaid = false;
};

}  // namespace fv
