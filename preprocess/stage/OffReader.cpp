#include <fv/stage/OffReader.h>

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/BufferedReader.h>
#include <fv/stage/CreaseTable.h>
#include <fv/stage/MappedArray.h>
#include <fv/stage/PolygonTriangulator.h>
#include <fv/stage/TextNumber.h>
#include <fv/stage/WeldingSink.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fv {
namespace {

constexpr std::size_t kMaxLine = 16u << 20;
constexpr std::uint64_t kMaxCorners = 1u << 20;  // a longer polygon is taken for corruption

struct OffVertex {
  double p[3];
  std::uint32_t rgba;    // kNoColour: none
  std::uint32_t normal;  // octahedral, or kNoNormal
};
constexpr std::uint32_t kNoColour = 0x00FFFFFFu;  // RGB white at alpha 0: no file colour is that (alpha 0 is read as 255)

class OffParser {
 public:
  OffParser(BufferedReader& in, TriangleSink& sink, const OffReadOptions& options) : mIn(in), mSink(&sink), mOptions(options) {}

  void run() {
    if (mIn.size() == 0) throw errorAtByte(mIn.name(), 0, "empty file");
    mIn.setLoneCrEndsLine(true);
    if (const std::uint8_t* bom = mIn.peek(3); bom && std::memcmp(bom, "\xEF\xBB\xBF", 3) == 0) mIn.advance(3);
    header();
    readVertices();
    const std::uint64_t facesAt = mIn.offset(), facesLine = mIn.line();
    if (!mHasNormals && mFaceCount > 0) {
      // First the faces' normals into their vertices' groups, then the faces again.
      mGroups.emplace(mOptions.tempDir, mOptions.spillBytes);
      mGroups->resize(mVertexCount);
      readFaces(true);
      mGroups->finish();
      mIn.seek(facesAt, facesLine);
      if (mSoupCount.soup()) {
        // A soup (WeldingSink.h's SoupCount): welded by position instead, the faces
        // read twice more through it.
        mGroups.reset();
        throughWeldingSink(mSink, [&] {
          readFaces(false);
          mIn.seek(facesAt, facesLine);
        });
        return;
      }
    }
    readFaces(false);
  }

 private:
  [[noreturn]] void fail(std::uint64_t line, const std::string& what) const { throw errorAtLine(mIn.name(), line, what); }

  // The next line with something on it, comment cut off, split into mTokens; false
  // at the end. mLineNo is its number.
  bool nextLine() {
    for (;;) {
      mLineNo = mIn.line();
      if (!mIn.readLine(mText, kMaxLine)) return false;
      if (const auto hash = mText.find('#'); hash != std::string::npos) mText.resize(hash);
      mTokens.clear();
      const std::string_view s(mText);
      for (std::size_t i = 0; i < s.size();) {
        while (i < s.size() && isTextBlank(static_cast<unsigned char>(s[i]), true)) ++i;
        const std::size_t start = i;
        while (i < s.size() && !isTextBlank(static_cast<unsigned char>(s[i]), true)) ++i;
        if (i > start) mTokens.push_back(s.substr(start, i - start));
      }
      if (!mTokens.empty()) {
        mLastLine = mLineNo;
        return true;
      }
    }
  }

  double number(std::string_view t) const {
    double v = 0.0;
    if (!parseTextNumber(t, &v)) fail(mLineNo, "expected a number, found '" + shownToken(t) + "'");
    return v;
  }
  std::uint64_t count(std::string_view t, const char* what) const {
    const double v = number(t);
    if (!(v >= 0.0) || v != std::floor(v) || v > 9e15) fail(mLineNo, std::string("a ") + what + " of " + shownToken(t));
    return static_cast<std::uint64_t>(v);
  }

  void header() {
    if (!nextLine()) fail(mLineNo, "no header: not an OFF file");
    std::size_t next = 0;
    std::string_view word = mTokens[0];
    // ModelNet's files glue the vertex count to the keyword ("OFF490 518 0").
    if (const auto off = word.find("OFF"); off != std::string_view::npos && off + 3 < word.size() &&
                                           parseTextNumber(word.substr(off + 3), &mScratch)) {
      mTokens.insert(mTokens.begin() + 1, word.substr(off + 3));
      word = mTokens[0] = word.substr(0, off + 3);
    }
    if (const auto off = word.find("OFF"); off != std::string_view::npos && off + 3 == word.size()) {
      // [ST][C][N][4][n]OFF
      std::string_view prefix = word.substr(0, off);
      const auto take = [&](std::string_view p) {
        if (prefix.substr(0, p.size()) != p) return false;
        prefix.remove_prefix(p.size());
        return true;
      };
      mHasTexcoords = take("ST");
      mHasColours = take("C");
      mHasNormals = take("N");
      mHomogeneous = take("4");
      const bool dimension = take("n");
      if (!prefix.empty()) fail(mLineNo, "'" + shownToken(word) + "' is no OFF header keyword ([ST][C][N][4][n]OFF)");
      next = 1;
      if (next < mTokens.size() && mTokens[next] == "BINARY")
        fail(mLineNo, "binary OFF is not read: write it as text OFF, or as PLY");
      if (dimension) {
        if (next == mTokens.size() && !nextLine()) fail(mLineNo, "the file ends before its dimension");
        if (next == mTokens.size()) next = 0;
        const std::uint64_t n = count(mTokens[next++], "dimension");
        if (n < 1 || n > 16) fail(mLineNo, "a dimension of " + std::to_string(n) + " (1 to 16 are read)");
        mDimension = static_cast<int>(n);
      }
    } else if (mTokens.size() < 2 || !parseTextNumber(mTokens[0], &mScratch)) {
      fail(mLineNo, "'" + shownToken(word) + "' is no OFF header keyword ([ST][C][N][4][n]OFF)");
    }
    if (next == mTokens.size()) {
      if (!nextLine()) fail(mLineNo, "the file ends before its vertex and face counts");
      next = 0;
    }
    if (mTokens.size() < next + 2) fail(mLineNo, "expected the vertex, face and edge counts");
    mVertexCount = count(mTokens[next], "vertex count");
    mFaceCount = count(mTokens[next + 1], "face count");
    // A vertex takes at least 2 bytes ("0\n", of one dimension), a face 2 ("0\n"):
    // counts past what the file can hold are corruption, found before anything is
    // allocated.
    if (static_cast<double>(mVertexCount) * 2.0 + static_cast<double>(mFaceCount) * 2.0 > static_cast<double>(mIn.size()) + 1.0)
      fail(mLineNo, "OFF header promises " + std::to_string(mVertexCount) + " vertices and " + std::to_string(mFaceCount) +
                        " faces, more than a " + std::to_string(mIn.size()) + "-byte file can hold");
  }

  // A colour of 3 or 4 values from `first`: bytes when one is over 1.5 (MeshLab's;
  // the OBJ reader's rule), else from 0 to 1 (Geomview's); none for anything else (a
  // colour map's index, or nothing).
  std::optional<std::uint32_t> colour(std::size_t first) const {
    const std::size_t n = mTokens.size() - first;
    if (n != 3 && n != 4) return std::nullopt;
    double c[4] = {0, 0, 0, 1};
    bool bytes = false;
    for (std::size_t k = 0; k < n; ++k) {
      c[k] = number(mTokens[first + k]);
      bytes |= c[k] > 1.5;
    }
    if (bytes)
      for (double& v : c) v = v / 255.0;
    if (n == 3) c[3] = 1.0;
    const auto byte = [](double v) { return unitToByte(static_cast<float>(v)); };
    const std::uint8_t alpha = byte(c[3]);
    return packRgba(byte(c[0]), byte(c[1]), byte(c[2]), alpha == 0 ? 255 : alpha);  // drawn opaque
  }

  void readVertices() {
    mSink->addInputVertices(mVertexCount);
    mVertices.emplace(std::max<std::uint64_t>(mVertexCount, 1), mOptions.tempDir, mOptions.spillBytes);
    const std::size_t coords = static_cast<std::size_t>(mDimension + (mHomogeneous ? 1 : 0));
    const std::size_t need = coords + (mHasNormals ? 3 : 0);
    for (std::uint64_t i = 0; i < mVertexCount; ++i) {
      if (!nextLine())
        fail(mLastLine, "the file ends after " + std::to_string(i) + " of " + std::to_string(mVertexCount) + " vertices");
      if (mTokens.size() < need)
        fail(mLineNo, "vertex " + std::to_string(i) + " has " + std::to_string(mTokens.size()) + " values, its header asks for " +
                          std::to_string(need));
      OffVertex& v = (*mVertices)[i];
      double w = 1.0;
      if (mHomogeneous) w = number(mTokens[coords - 1]);
      for (int k = 0; k < 3; ++k) v.p[k] = k < mDimension ? number(mTokens[static_cast<std::size_t>(k)]) / w : 0.0;
      v.normal = kNoNormal;
      if (mHasNormals) {
        const glm::dvec3 n(number(mTokens[coords]), number(mTokens[coords + 1]), number(mTokens[coords + 2]));
        const double len2 = glm::dot(n, n);
        if (std::isfinite(len2) && len2 > 1e-30) v.normal = octEncode(glm::vec3(n));
      }
      v.rgba = kNoColour;
      if (mHasColours) {
        // A colour of three or four values, before any texture coordinates.
        const std::size_t left = mTokens.size() - need - (mHasTexcoords ? 2 : 0);
        if (left == 3 || left == 4) {
          mTokens.resize(need + left);
          if (const auto c = colour(need)) v.rgba = *c;
        }
      }
      if (((i + 1) & ((1u << 22) - 1)) == 0) mVertices->trim();
    }
  }

  // One pass over the faces: with `accumulate`, only their normals into the groups.
  void readFaces(bool accumulate) {
    for (std::uint64_t f = 0; f < mFaceCount; ++f) {
      if (!nextLine()) fail(mLastLine, "the file ends after " + std::to_string(f) + " of " + std::to_string(mFaceCount) + " faces");
      const std::uint64_t n = count(mTokens[0], "corner count");
      if (n > kMaxCorners) fail(mLineNo, "a face of " + std::to_string(n) + " corners");
      if (mTokens.size() < n + 1) fail(mLineNo, "face " + std::to_string(f) + ": fewer than " + std::to_string(n) + " indices");
      mCorners.resize(n);
      for (std::uint64_t k = 0; k < n; ++k) {
        const double idx = number(mTokens[k + 1]);
        if (!(idx >= 0.0 && idx < static_cast<double>(mVertexCount)) || idx != std::floor(idx))
          fail(mLineNo, "face " + std::to_string(f) + " refers to vertex " + shownToken(mTokens[k + 1]) + ", the file has " +
                            std::to_string(mVertexCount));
        mCorners[k] = static_cast<std::uint64_t>(idx);
      }
      if (n < 3) {
        if (!accumulate) mSink->addRejectedFace(DropReason::Degenerate);
        continue;
      }
      const std::optional<std::uint32_t> faceColour = colour(n + 1);
      mPositions.resize(n);
      for (std::uint64_t k = 0; k < n; ++k) {
        const OffVertex& v = (*mVertices)[mCorners[k]];
        mPositions[k] = {v.p[0], v.p[1], v.p[2]};
      }
      for (const auto& t : mTriangulator.triangulate(mPositions.data(), mPositions.size())) {
        const glm::dvec3 a = mPositions[t[0]];
        const glm::vec3 area(glm::cross(mPositions[t[1]] - a, mPositions[t[2]] - a));
        const float len2 = glm::dot(area, area);
        const bool flat = std::isfinite(len2) && len2 > 0.0f;
        const glm::vec3 unit = flat ? glm::normalize(area) : glm::vec3(0.0f);
        if (accumulate) {
          if (flat)
            for (const std::uint32_t k : t) {
              mSoupCount.add(!mGroups->used(mCorners[k]));
              mGroups->add(mCorners[k], area, unit);
            }
          continue;
        }
        StageVertex sv[3];
        for (int i = 0; i < 3; ++i) {
          const OffVertex& v = (*mVertices)[mCorners[t[i]]];
          stagePosition(*mSink, glm::dvec3(v.p[0], v.p[1], v.p[2]), sv[i].p);
          if (mHasNormals) sv[i].normal = v.normal;
          else if (flat && mGroups) sv[i].normal = mGroups->normal(mCorners[t[i]], area, unit);
          else sv[i].normal = kNoNormal;  // a soup's (welded), or a degenerate triangle's (dropped)
          sv[i].rgba = faceColour ? *faceColour : v.rgba != kNoColour ? v.rgba : kDefaultColor;
        }
        mSink->addTriangle(sv[0], sv[1], sv[2]);
      }
      if (((f + 1) & ((1u << 22) - 1)) == 0) {
        mVertices->trim();
        if (mGroups) mGroups->trim();
      }
    }
  }

  BufferedReader& mIn;
  TriangleSink* mSink;  // the stager, or a WeldingSink in front of it for a soup
  const OffReadOptions& mOptions;
  bool mHasTexcoords = false, mHasColours = false, mHasNormals = false, mHomogeneous = false;
  int mDimension = 3;
  std::uint64_t mVertexCount = 0, mFaceCount = 0;
  std::uint64_t mLineNo = 1, mLastLine = 1;  // the line read last, and the last with something on it
  SoupCount mSoupCount;
  double mScratch = 0.0;
  std::optional<MappedArray<OffVertex>> mVertices;
  std::optional<CreaseTable> mGroups;
  std::string mText;
  std::vector<std::string_view> mTokens;
  std::vector<std::uint64_t> mCorners;
  std::vector<glm::dvec3> mPositions;
  PolygonTriangulator mTriangulator;
};

}  // namespace

void readOff(const std::filesystem::path& path, TriangleSink& sink, const OffReadOptions& options) {
  BufferedReader in(path);
  OffParser(in, sink, options).run();
}

void readOffMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink, const OffReadOptions& options) {
  BufferedReader in(data, size, name);
  OffParser(in, sink, options).run();
}

}  // namespace fv
