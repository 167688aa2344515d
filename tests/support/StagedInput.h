#pragma once
// A model file staged into memory, as the readers' tests look at it.

#include <fv/core/Error.h>
#include <fv/image/Image.h>
#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fv::test {

struct Staged {
  MemorySoup soup;
  StageCounts counts;
  std::vector<std::string> warnings;
};

// Reads `path` as fv-build would (its format by content and extension).
inline Staged stage(const std::filesystem::path& path) {
  Staged s;
  Stager stager(s.soup);
  stageInput(path, stager);
  s.counts = stager.totals();
  s.warnings = stager.warnings();
  return s;
}

// What `read` (called with the stager) stages, as input `name` of `format`: the
// readers' memory entry points.
template <class Read>
Staged stageWith(const std::string& name, const std::string& format, Read&& read) {
  Staged s;
  Stager stager(s.soup);
  stager.beginInput(name, format);
  read(stager);
  stager.endInput();
  s.counts = stager.totals();
  s.warnings = stager.warnings();
  return s;
}

// The message of the fv::Error `f` throws, or "" when it throws none.
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Base64, for data URIs (glTF's embedded buffers).
inline std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
  }
  return out;
}

// The readers' texture tests' image: 2 x 2 texels, red top left, green top right,
// blue bottom left, white bottom right.
inline Image fourTexels() {
  Image tex(2, 2);
  tex.at(0, 0) = {1, 0, 0, 1};
  tex.at(1, 0) = {0, 1, 0, 1};
  tex.at(0, 1) = {0, 0, 1, 1};
  tex.at(1, 1) = {1, 1, 1, 1};
  return tex;
}

}  // namespace fv::test
