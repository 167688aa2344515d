#include <fv/stage/ObjReader.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/BufferedReader.h>
#include <fv/stage/CreaseTable.h>
#include <fv/stage/GrowingTable.h>
#include <fv/stage/MappedArray.h>
#include <fv/stage/PolygonTriangulator.h>
#include <fv/stage/TextNumber.h>
#include <fv/stage/TextureCache.h>
#include <fv/stage/WeldingSink.h>

#include <glm/geometric.hpp>
#include <glm/common.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace fv {
namespace {

constexpr std::size_t kMaxLine = 16u << 20;

// A vertex as read, in double: the origin is anchored with the first vertex a face
// uses (a stray vertex far away, unused, would otherwise take every used one's
// precision), which only emission knows.
struct ObjVertex {
  double p[3];
  std::uint32_t rgba;  // 0: no vertex colour (a real one has alpha 255)
};

struct ObjTexcoord {
  float uv[2];
};

struct Corner {
  std::uint64_t vertex = 0, normal = 0, texcoord = 0;
  bool hasNormal = false, hasTexcoord = false;
};

// What a face takes from its material: Kd (white when only a texture is given), and
// map_Kd's texture with its -s scale and -o offset of the texture coordinates.
struct ObjMaterial {
  std::uint32_t kd = packRgba(255, 255, 255);
  int texture = -1;
  float scale[2] = {1.0f, 1.0f}, offset[2] = {0.0f, 0.0f};
  TextureWrap wrap = TextureWrap::Repeat;  // -clamp on: Clamp
};

// NUL and DOS's end-of-file mark (^Z) too: files end in them, and Assimp read past.
bool isBlank(char c) { return isTextBlank(static_cast<unsigned char>(c), true); }

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && isBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && isBlank(s.back())) s.remove_suffix(1);
  return s;
}

// A line without its comment: from a '#' that begins a word (a file name may hold one).
std::string_view withoutComment(std::string_view s) {
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i] == '#' && (i == 0 || isBlank(s[i - 1]))) return s.substr(0, i);
  return s;
}

// The statements of OBJ that carry nothing a triangle soup keeps: texture
// coordinates, groups, smoothing, free-form geometry and its attributes, display
// and rendering attributes. Any other keyword is not OBJ.
bool ignoredStatement(std::string_view k) {
  static const std::string_view kIgnored[] = {
      "vp",   "o",    "g",     "s",     "mg",   "lod",     "usemap",   "maplib",    "shadow_obj", "trace_obj",
      "ctech", "stech", "cstype", "deg", "bmat", "step", "curv",    "curv2",    "surf",      "parm",       "trim",
      "hole", "scrv", "sp",   "end",   "con",   "bevel", "c_interp", "d_interp", "call",      "csh",        "res"};
  return std::find(std::begin(kIgnored), std::end(kIgnored), k) != std::end(kIgnored);
}

class ObjParser {
 public:
  ObjParser(BufferedReader& in, TriangleSink& sink, const ObjReadOptions& options, std::filesystem::path materialDir)
      : mIn(in), mSink(&sink), mOptions(options), mMaterialDir(std::move(materialDir)), mVertices(options.tempDir, options.spillBytes),
        mNormals(options.tempDir, options.spillBytes), mTexcoords(options.tempDir, options.spillBytes),
        mGroups(options.tempDir, options.spillBytes) {}

  void run() {
    if (mIn.size() == 0) throw errorAtByte(mIn.name(), 0, "empty file");
    pass(true);
    if (mFaces == 0 && mOthers == 0) throw errorInFile(mIn.name(), "no face, line or point: not a model");
    if (mDeferred > 0 && mSoupCount.soup()) {
      // A soup (WeldingSink.h's SoupCount, over the faces without normals): welded
      // by position instead, the deferred faces once to gather, once to emit.
      mSoup = true;
      throughWeldingSink(mSink, [&] {
        mIn.seek(0, 1);
        pass(false);
      });
    } else if (mDeferred > 0) {
      // The faces without normals, again, now that every face has added to the
      // groups (and those under a material that a later mtllib defined).
      mGroups.finish();
      mIn.seek(0, 1);
      pass(false);
    }
    mSink->addInputVertices(mVertices.size());
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw errorAtLine(mIn.name(), mLine, what); }

  // The next physical line; a lone CR ends a line too (old Mac files).
  bool nextLine(std::string& out) {
    if (mPiece < mPieces.size()) {
      out = std::move(mPieces[mPiece++]);
      ++mLineNo;
      return true;
    }
    if (!mIn.readLine(out, kMaxLine)) return false;
    ++mLineNo;
    if (const std::size_t cr = out.find('\r'); cr != std::string::npos) {
      mPieces.clear();
      mPiece = 0;
      for (std::size_t from = cr + 1;;) {
        const std::size_t next = out.find('\r', from);
        mPieces.push_back(out.substr(from, next == std::string::npos ? std::string::npos : next - from));
        if (next == std::string::npos) break;
        from = next + 1;
      }
      out.resize(cr);
    }
    return true;
  }

  // One statement: a line, with those a trailing backslash continues it onto.
  bool readStatement() {
    if (!nextLine(mText)) return false;
    mLine = mLineNo;
    if (mLine == 1 && mText.rfind("\xEF\xBB\xBF", 0) == 0) mText.erase(0, 3);  // a UTF-8 byte order mark
    while (!mText.empty() && mText.back() == '\\') {
      mText.pop_back();
      if (!nextLine(mPart)) break;
      if (mText.size() + mPart.size() > kMaxLine) fail("a statement longer than 16 MB");
      mText += ' ';
      mText += mPart;
    }
    mTokens.clear();
    std::string_view rest(mText);
    if (const std::size_t hash = rest.find('#'); hash != std::string_view::npos) rest = rest.substr(0, hash);
    while (!rest.empty()) {
      std::size_t i = 0;
      while (i < rest.size() && isBlank(rest[i])) ++i;
      std::size_t j = i;
      while (j < rest.size() && !isBlank(rest[j])) ++j;
      if (j > i) mTokens.push_back(rest.substr(i, j - i));
      rest.remove_prefix(j);
    }
    return true;
  }

  // The statement's text after its keyword (a material or file name may hold blanks).
  std::string_view argumentText() const {
    std::string_view s = trimmed(mText);
    if (const std::size_t hash = s.find('#'); hash != std::string_view::npos) s = trimmed(s.substr(0, hash));
    std::size_t i = 0;
    while (i < s.size() && !isBlank(s[i])) ++i;
    return trimmed(s.substr(i));
  }

  double number(std::string_view t) const {
    double v = 0.0;
    if (!parseTextNumber(t, &v)) fail("expected a number, found '" + shownToken(t) + "'");
    return v;
  }

  void pass(bool first) {
    std::uint64_t vertices = 0, normals = 0, texcoords = 0, usemtls = 0;  // so far, for relative indices and materials
    mLineNo = 0;
    mPieces.clear();
    mPiece = 0;
    mHasMaterial = false;
    mMaterialKnown = true;
    while (readStatement()) {
      if (mTokens.empty()) continue;
      const std::string_view key = mTokens[0];
      if (key == "v") {
        ++vertices;
        if (first) readVertex();
      } else if (key == "vn") {
        ++normals;
        if (first) readNormal();
      } else if (key == "vt") {
        ++texcoords;
        if (first) readTexcoord();
      } else if (key == "f") {
        readFace(vertices, normals, texcoords, first);
      } else if (key == "usemtl") {
        const auto it = mMaterials.find(std::string(argumentText()));
        mHasMaterial = it != mMaterials.end();
        if (mHasMaterial) mMaterial = it->second;
        // A material a later mtllib defines: its faces wait for the second pass,
        // when every mtllib has been read (faces emitted in the first pass would
        // keep the default grey where the others took its colour). One defined by
        // then keeps that definition in the second pass too, for the faces waiting
        // on their normals: a later mtllib may define it again, and the faces of one
        // usemtl came out in two colours.
        if (first) mUsed.push_back(mHasMaterial ? std::optional<ObjMaterial>(mMaterial) : std::nullopt);
        mMaterialKnown = usemtls < mUsed.size() && mUsed[usemtls].has_value();
        if (!first && mMaterialKnown) {
          mHasMaterial = true;
          mMaterial = *mUsed[usemtls];
        }
        ++usemtls;
      } else if (key == "mtllib") {
        if (first) loadMaterials(argumentText());
      } else if (key == "l" || key == "p") {
        // Lines and points are no triangles: each segment or point counts as dropped.
        const std::size_t n = mTokens.size() - 1, dropped = key == "l" ? (n > 1 ? n - 1 : 1) : std::max<std::size_t>(n, 1);
        if (first) {
          ++mOthers;
          for (std::size_t i = 0; i < dropped; ++i) mSink->addRejectedFace(DropReason::Degenerate);
        }
      } else if (!ignoredStatement(key)) {
        fail("not an OBJ statement: '" + shownToken(key) + "'");
      }
    }
  }

  void readVertex() {
    if (mTokens.size() < 4) fail("a vertex needs x, y and z");
    ObjVertex v{{number(mTokens[1]), number(mTokens[2]), number(mTokens[3])}, 0};
    if (mTokens.size() == 5) {
      // "v x y z w": a homogeneous point.
      const double w = number(mTokens[4]);
      if (w == 0.0) fail("a vertex with w 0");
      for (double& x : v.p) x /= w;
    } else if (mTokens.size() >= 7) {
      // "v x y z r g b": colours from 0 to 1, or bytes where a channel is over 1.5
      // (a float colour a little over 1 is clamped).
      float c[3] = {float(number(mTokens[4])), float(number(mTokens[5])), float(number(mTokens[6]))};
      if (c[0] > 1.5f || c[1] > 1.5f || c[2] > 1.5f)
        for (float& x : c) x /= 255.0f;
      v.rgba = packRgba(unitToByte(c[0]), unitToByte(c[1]), unitToByte(c[2]));
    }
    mVertices.push(v);
  }

  void readTexcoord() {
    if (mTokens.size() < 2) fail("a texture coordinate needs u");
    mTexcoords.push({{float(number(mTokens[1])), mTokens.size() > 2 ? float(number(mTokens[2])) : 0.0f}});
  }

  void readNormal() {
    if (mTokens.size() < 4) fail("a normal needs x, y and z");
    const glm::vec3 n(float(number(mTokens[1])), float(number(mTokens[2])), float(number(mTokens[3])));
    const float len2 = glm::dot(n, n);
    mNormals.push(std::isfinite(len2) && len2 > 1e-20f ? octEncode(n) : kNoNormal);
  }

  // An index as OBJ writes it (from 1; negative: back from the last defined) into the
  // `count` defined so far, from 0.
  std::uint64_t resolve(std::string_view t, std::uint64_t count, const char* what) const {
    long long i = 0;
    const std::string_view digits = !t.empty() && t[0] == '+' ? t.substr(1) : t;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), i);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size())
      fail(std::string("expected a ") + what + " index, found '" + shownToken(t) + "'");
    if (i > 0 && static_cast<std::uint64_t>(i) <= count) return static_cast<std::uint64_t>(i) - 1;
    if (i < 0 && static_cast<std::uint64_t>(-(i + 1)) < count) return count - static_cast<std::uint64_t>(-(i + 1)) - 1;
    if (i == 0) fail(std::string("a face refers to ") + what + " 0 (OBJ counts from 1)");
    fail(std::string("a face refers to ") + what + " " + std::to_string(i) + ", and " + std::to_string(count) +
         (count == 1 ? " is" : " are") + " defined before it");
  }

  void readFace(std::uint64_t vertices, std::uint64_t normals, std::uint64_t texcoords, bool first) {
    mCorners.clear();
    bool allNormals = true;
    for (std::size_t k = 1; k < mTokens.size(); ++k) {
      const std::string_view t = mTokens[k];
      const std::size_t slash = t.find('/');
      Corner c;
      c.vertex = resolve(t.substr(0, slash), vertices, "vertex");
      if (slash != std::string_view::npos) {
        const std::size_t second = t.find('/', slash + 1);
        const std::string_view middle = t.substr(slash + 1, second == std::string_view::npos ? std::string_view::npos : second - slash - 1);
        if (!middle.empty()) {
          c.texcoord = resolve(middle, texcoords, "texture coordinate");
          c.hasTexcoord = true;
        }
        if (second != std::string_view::npos && second + 1 < t.size()) {
          c.normal = resolve(t.substr(second + 1), normals, "normal");
          c.hasNormal = true;
        }
      }
      allNormals &= c.hasNormal;
      mCorners.push_back(c);
    }
    if (first) ++mFaces;
    if (mCorners.size() < 3) {
      if (first) mSink->addRejectedFace(DropReason::Degenerate);
      return;
    }
    triangulate();
    const bool deferred = !allNormals || !mMaterialKnown;
    if (first && !allNormals) accumulate();
    if (first && deferred) ++mDeferred;
    if (first != deferred) emit();
    if (++mFacesSinceTrim == mOptions.facesPerTrim) {
      mFacesSinceTrim = 0;
      mVertices.trim();
      mNormals.trim();
      mTexcoords.trim();
      mGroups.trim();
    }
  }

  glm::dvec3 position(const Corner& c) {
    const ObjVertex& v = mVertices[c.vertex];
    return {v.p[0], v.p[1], v.p[2]};
  }

  // The polygon's triangles, as corner indices, into mTriangles (PolygonTriangulator.h).
  void triangulate() {
    mPositions.resize(mCorners.size());
    for (std::size_t i = 0; i < mCorners.size(); ++i) mPositions[i] = position(mCorners[i]);
    mTriangles = &mTriangulator.triangulate(mPositions.data(), mPositions.size());
  }

  glm::vec3 area(const std::array<std::uint32_t, 3>& t) {
    const glm::dvec3 a = position(mCorners[t[0]]);
    return glm::vec3(glm::cross(position(mCorners[t[1]]) - a, position(mCorners[t[2]]) - a));
  }

  static bool flat(const glm::vec3& area) {
    const float len2 = glm::dot(area, area);
    return std::isfinite(len2) && len2 > 0.0f;
  }

  // The face's triangles into the normal groups of their corners.
  void accumulate() {
    for (const auto& t : *mTriangles) {
      const glm::vec3 a = area(t);
      if (!flat(a)) continue;
      const glm::vec3 unit = glm::normalize(a);
      mGroups.resize(mVertices.size());
      for (const std::uint32_t k : t) {
        const std::uint64_t vertex = mCorners[k].vertex;
        mSoupCount.add(!mGroups.used(vertex));
        mGroups.add(vertex, a, unit);
      }
    }
  }

  void emit() {
    for (const auto& t : *mTriangles) {
      const glm::vec3 a = area(t);
      const glm::vec3 unit = flat(a) ? glm::normalize(a) : glm::vec3(0.0f);
      StageVertex v[3];
      for (int i = 0; i < 3; ++i) {
        const Corner& c = mCorners[t[i]];
        const ObjVertex& o = mVertices[c.vertex];
        stagePosition(*mSink, glm::dvec3(o.p[0], o.p[1], o.p[2]), v[i].p);
        if (c.hasNormal) v[i].normal = mNormals[c.normal];
        else if (!flat(a) || mSoup) v[i].normal = kNoNormal;  // a degenerate triangle (dropped), or a soup's (welded)
        else v[i].normal = c.vertex < mGroups.size() ? mGroups.normal(c.vertex, a, unit) : octEncode(a);
        std::uint32_t material = mMaterial.kd;
        if (mHasMaterial && mMaterial.texture >= 0 && c.hasTexcoord) {
          const ObjTexcoord& tc = mTexcoords[c.texcoord];
          const double tu = double(tc.uv[0]) * mMaterial.scale[0] + mMaterial.offset[0];
          const double tv = double(tc.uv[1]) * mMaterial.scale[1] + mMaterial.offset[1];
          if (const auto texel = mTextures.sample(mMaterial.texture, tu, tv, *mSink, mMaterial.wrap, mMaterial.wrap))
            material = modulateRgba(*texel, mMaterial.kd);
        }
        v[i].rgba = mHasMaterial ? (o.rgba ? modulateRgba(o.rgba, material) : material) : (o.rgba ? o.rgba : kDefaultColor);
      }
      mSink->addTriangle(v[0], v[1], v[2]);
    }
  }

  // Kd of each material in the named files (found next to the OBJ file). One that
  // is not a regular file or does not read is skipped, as Assimp does: its materials
  // are the default grey.
  void loadMaterials(std::string_view names) {
    if (mMaterialDir.empty()) return;
    std::vector<std::string> files;
    std::error_code ec;
    if (std::filesystem::is_regular_file(mMaterialDir / std::string(names), ec)) {
      files.emplace_back(names);
    } else {
      for (std::size_t i = 0; i < names.size();) {
        while (i < names.size() && isBlank(names[i])) ++i;
        std::size_t j = i;
        while (j < names.size() && !isBlank(names[j])) ++j;
        if (j > i) files.emplace_back(names.substr(i, j - i));
        i = j;
      }
    }
    for (const std::string& file : files) {
      try {
        BufferedReader in(mMaterialDir / file);  // refuses a FIFO or a device without waiting on it
        const std::filesystem::path mtlDir = (mMaterialDir / file).parent_path();
        std::string line, current;
        while (in.readLine(line, 1u << 16)) {
          // A lone CR ends a line too.
          for (std::size_t from = 0; from <= line.size();) {
            const std::size_t cr = std::min(line.find('\r', from), line.size());
            const std::string_view s = trimmed(std::string_view(line).substr(from, cr - from));
            from = cr + 1;
            // Keywords in any case, as Assimp reads them (map_kd, KD).
            const auto keyword = [&](std::string_view k) {
              return s.size() > k.size() && isBlank(s[k.size()]) && startsWithIgnoringCase(s, k);
            };
            if (s.rfind("newmtl", 0) == 0 && (s.size() == 6 || isBlank(s[6]))) {
              current = std::string(trimmed(s.substr(6)));
            } else if (keyword("Kd") && !current.empty()) {
              float c[3] = {0, 0, 0};
              std::string_view rest = trimmed(withoutComment(s.substr(2)));
              int given = 0;
              for (float& x : c) {
                std::size_t j = 0;
                while (j < rest.size() && !isBlank(rest[j])) ++j;
                double d = 0.0;
                if (j > 0) ++given;
                x = parseTextNumber(rest.substr(0, j), &d) ? static_cast<float>(d) : 0.0f;
                rest = trimmed(rest.substr(j));
              }
              if (given == 1) c[1] = c[2] = c[0];  // "Kd r": g and b are r (the MTL spec)
              mMaterials[current].kd = packRgba(unitToByte(c[0]), unitToByte(c[1]), unitToByte(c[2]));
            } else if (keyword("map_Kd") && !current.empty()) {
              readTextureMap(trimmed(withoutComment(s.substr(6))), mtlDir, mMaterials[current]);
            }
          }
        }
      } catch (const Error&) {
      }
    }
  }

  // "map_Kd [-option values...] file": the options that move the texture
  // coordinates (-s, -o) are kept, the others skipped with their values; the file
  // is relative to the material file. One written with another machine's path
  // (C:\scans\t.jpg) is looked for by its name beside the material file.
  void readTextureMap(std::string_view text, const std::filesystem::path& mtlDir, ObjMaterial& m) {
    const auto token = [&] {
      std::size_t i = 0;
      while (i < text.size() && !isBlank(text[i])) ++i;
      const std::string_view t = text.substr(0, i);
      text = trimmed(text.substr(i));
      return t;
    };
    const auto isNumber = [&] {
      std::size_t i = 0;
      while (i < text.size() && !isBlank(text[i])) ++i;
      double d = 0.0;
      return i > 0 && parseTextNumber(text.substr(0, i), &d);
    };
    while (!text.empty() && text[0] == '-') {
      const std::string_view option = token();
      if (option == "-s" || option == "-o" || option == "-t") {
        float values[3] = {option == "-s" ? 1.0f : 0.0f, option == "-s" ? 1.0f : 0.0f, 0.0f};
        for (int k = 0; k < 3 && isNumber(); ++k) {
          double d = 0.0;
          parseTextNumber(token(), &d);
          values[k] = static_cast<float>(d);
        }
        float* into = option == "-s" ? m.scale : option == "-o" ? m.offset : nullptr;
        if (into) into[0] = values[0], into[1] = values[1];
      } else if (option == "-clamp") {
        m.wrap = token() == "on" ? TextureWrap::Clamp : TextureWrap::Repeat;
      } else {
        const int count = option == "-mm" ? 2 : 1;
        for (int k = 0; k < count && !text.empty(); ++k) token();
      }
    }
    if (text.empty()) return;
    m.texture = mTextures.add(findTextureFile(mtlDir, std::string(text)));
  }

  BufferedReader& mIn;
  TriangleSink* mSink;  // the stager, or a WeldingSink in front of it for a soup
  const ObjReadOptions& mOptions;
  std::filesystem::path mMaterialDir;
  GrowingTable<ObjVertex> mVertices;
  GrowingTable<std::uint32_t> mNormals;  // octahedral, or kNoNormal
  GrowingTable<ObjTexcoord> mTexcoords;
  CreaseTable mGroups;                   // only once a face without normals came
  std::unordered_map<std::string, ObjMaterial> mMaterials;
  TextureCache mTextures;
  std::vector<std::optional<ObjMaterial>> mUsed;  // per usemtl: its material as defined by then
  bool mHasMaterial = false, mMaterialKnown = true;
  ObjMaterial mMaterial;
  std::uint64_t mLine = 0, mLineNo = 0, mFaces = 0, mOthers = 0, mDeferred = 0, mFacesSinceTrim = 0;
  SoupCount mSoupCount;  // over the faces without normals
  bool mSoup = false;
  std::string mText, mPart;
  std::vector<std::string> mPieces;  // the rest of a line split at lone CRs
  std::size_t mPiece = 0;
  std::vector<std::string_view> mTokens;
  std::vector<Corner> mCorners;
  PolygonTriangulator mTriangulator;
  std::vector<glm::dvec3> mPositions;  // the face's corners'
  const std::vector<std::array<std::uint32_t, 3>>* mTriangles = nullptr;
};

}  // namespace

void readObj(const std::filesystem::path& path, TriangleSink& sink, const ObjReadOptions& options) {
  BufferedReader in(path);
  ObjParser(in, sink, options, path.parent_path().empty() ? "." : path.parent_path()).run();
}

void readObjMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const ObjReadOptions& options, const std::filesystem::path& materialDir) {
  BufferedReader in(data, size, name);
  ObjParser(in, sink, options, materialDir).run();
}

}  // namespace fv
