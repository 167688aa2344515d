#include <fv/stage/TextureCache.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/format/Color.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

namespace fv {

std::filesystem::path findTextureFile(const std::filesystem::path& dir, const std::string& name) {
  std::error_code ec;
  const std::filesystem::path given = dir / name;
  if (std::filesystem::exists(given, ec)) return given;
  std::string slashed = name;
  std::replace(slashed.begin(), slashed.end(), '\\', '/');
  const std::string decoded = percentDecoded(slashed);
  for (const std::string& n : {slashed, decoded})
    if (std::filesystem::exists(dir / n, ec)) return dir / n;
  for (const std::string& n : {slashed, decoded}) {
    const std::filesystem::path leaf = std::filesystem::path(n).filename();
    if (!leaf.empty() && std::filesystem::exists(dir / leaf, ec)) return dir / leaf;
  }
  return given;  // not there: its warning names it as the model does
}

int TextureCache::add(const std::filesystem::path& path) {
  const std::filesystem::path key = path.lexically_normal();
  const auto [it, added] = mByName.try_emplace(key.string(), static_cast<int>(mEntries.size()));
  if (added) mEntries.push_back({key, {}, {}, false, 0, 0});
  return it->second;
}

int TextureCache::addEncoded(const std::string& name, const unsigned char* data, std::size_t size) {
  const auto [it, added] = mByName.try_emplace("\x01" + name, static_cast<int>(mEntries.size()));  // apart from paths
  if (added) mEntries.push_back({name, std::vector<unsigned char>(data, data + size), {}, size == 0, 0, 0});
  return it->second;
}

const Rgb8Image* TextureCache::load(Entry& e, TriangleSink& sink) {
  e.lastUse = ++mClock;
  if (e.failed) return nullptr;
  if (!e.image.rgb.empty()) return &e.image;
  if (++e.reads == 8 && !mThrashSaid) {
    mThrashSaid = true;
    sink.warn(e.path.string() + ": read 8 times: the model's textures are over the " + std::to_string(mBudget >> 20) +
              " MB kept and its faces alternate among them, which is slow");
  }
  try {
    e.image = e.encoded.empty() ? readRgb8(e.path, mBudget)
                                : readRgb8Memory(e.encoded.data(), e.encoded.size(), e.path.string(), mBudget);
  } catch (const Error& err) {
    e.failed = true;
    sink.warn(std::string(err.what()) + " (a texture: its faces take their material's colour)");
    return nullptr;
  }
  mResident += e.image.rgb.size();
  // Over the budget: drop the least recently used others (the one just read stays,
  // however large).
  while (mResident > mBudget) {
    Entry* oldest = nullptr;
    for (Entry& o : mEntries)
      if (&o != &e && !o.image.rgb.empty() && (!oldest || o.lastUse < oldest->lastUse)) oldest = &o;
    if (!oldest) break;
    mResident -= oldest->image.rgb.size();
    oldest->image = Rgb8Image{};
  }
  return &e.image;
}

std::optional<std::uint32_t> TextureCache::sample(int id, double u, double v, TriangleSink& sink, TextureWrap wrapU,
                                                  TextureWrap wrapV) {
  if (id < 0 || static_cast<std::size_t>(id) >= mEntries.size()) return std::nullopt;
  const Rgb8Image* img = load(mEntries[static_cast<std::size_t>(id)], sink);
  if (!img || img->width <= 0 || img->height <= 0) return std::nullopt;
  if (!std::isfinite(u) || !std::isfinite(v)) return std::nullopt;
  // Texel centres at half-integers; rows from the top, v from the bottom. Repeat
  // takes the fraction (so u = 1 blends the first and last columns, as GL_REPEAT
  // does); clamp stops at the edge texels; mirror folds every other period.
  const auto place = [](double t, TextureWrap w) {
    if (w == TextureWrap::Repeat) return t - std::floor(t);
    if (w == TextureWrap::Clamp) return std::clamp(t, 0.0, 1.0);
    const double period = t - 2.0 * std::floor(t / 2.0);  // [0, 2)
    return period <= 1.0 ? period : 2.0 - period;
  };
  const double x = place(u, wrapU) * img->width - 0.5, y = (1.0 - place(v, wrapV)) * img->height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double tx = x - fx, ty = y - fy;
  const auto index = [](long long i, int n, TextureWrap w) {
    if (w == TextureWrap::Repeat) return static_cast<std::size_t>(((i % n) + n) % n);
    return static_cast<std::size_t>(std::clamp<long long>(i, 0, n - 1));  // clamp and mirror: edge texels at the border
  };
  const std::size_t x0 = index(static_cast<long long>(fx), img->width, wrapU), x1 = index(static_cast<long long>(fx) + 1, img->width, wrapU);
  const std::size_t y0 = index(static_cast<long long>(fy), img->height, wrapV), y1 = index(static_cast<long long>(fy) + 1, img->height, wrapV);
  const auto at = [&](std::size_t px, std::size_t py, int c) {
    return static_cast<double>(img->rgb[(py * static_cast<std::size_t>(img->width) + px) * 3 + static_cast<std::size_t>(c)]);
  };
  std::uint8_t rgb[3];
  for (int c = 0; c < 3; ++c) {
    const double top = at(x0, y0, c) * (1.0 - tx) + at(x1, y0, c) * tx;
    const double bottom = at(x0, y1, c) * (1.0 - tx) + at(x1, y1, c) * tx;
    rgb[c] = static_cast<std::uint8_t>(std::lround(top * (1.0 - ty) + bottom * ty));
  }
  return packRgba(rgb[0], rgb[1], rgb[2]);
}

}  // namespace fv
