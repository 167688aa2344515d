#include <fv/stage/ObjReader.h>

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/BufferedReader.h>
#include <fv/stage/CreaseNormals.h>
#include <fv/stage/MappedArray.h>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace fv {
namespace {

constexpr std::size_t kMaxLine = 16u << 20;

// A table that grows by doubling (OBJ gives no counts up front). New entries are
// zero: MappedArray's memory is fresh anonymous or file pages.
template <class T>
class GrowingTable {
 public:
  explicit GrowingTable(const ObjReadOptions& o) : mOptions(o) {}
  std::uint64_t size() const { return mSize; }
  T& operator[](std::uint64_t i) { return (*mArray)[i]; }
  void resize(std::uint64_t n) {
    if (n > capacity()) {
      const std::uint64_t cap = std::max<std::uint64_t>({n, 4096, capacity() * 2});
      auto next = std::make_unique<MappedArray<T>>(cap, mOptions.tempDir, mOptions.spillBytes);
      if (mSize > 0) std::memcpy(static_cast<void*>(next->data()), mArray->data(), mSize * sizeof(T));
      mArray = std::move(next);
    }
    mSize = n;
  }
  void push(const T& v) {
    resize(mSize + 1);
    (*mArray)[mSize - 1] = v;
  }
  void trim() {
    if (mArray) mArray->trim();
  }

 private:
  std::uint64_t capacity() const { return mArray ? mArray->size() : 0; }
  const ObjReadOptions& mOptions;
  std::unique_ptr<MappedArray<T>> mArray;
  std::uint64_t mSize = 0;
};

struct Corner {
  std::uint64_t vertex = 0, normal = 0;
  bool hasNormal = false;
};

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && isBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && isBlank(s.back())) s.remove_suffix(1);
  return s;
}

class ObjParser {
 public:
  ObjParser(BufferedReader& in, TriangleSink& sink, const ObjReadOptions& options, std::filesystem::path materialDir)
      : mIn(in), mSink(sink), mOptions(options), mMaterialDir(std::move(materialDir)), mVertices(options),
        mNormals(options), mGroups(options) {}

  void run() {
    pass(true);
    if (mDeferred > 0) {
      // The faces without normals, again, now that every face has added to the groups.
      mIn.seek(0, 1);
      pass(false);
    }
    mSink.addInputVertices(mVertices.size());
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw errorAtLine(mIn.name(), mLine, what); }

  // One statement: a line, with those a trailing backslash continues it onto.
  bool readStatement() {
    mLine = mIn.line();
    if (!mIn.readLine(mText, kMaxLine)) return false;
    while (!mText.empty() && mText.back() == '\\') {
      mText.pop_back();
      if (!mIn.readLine(mPart, kMaxLine)) break;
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
    const char* first = t.data() + (!t.empty() && t[0] == '+' ? 1 : 0);  // from_chars takes no '+'
    double v = 0.0;
    const auto [end, ec] = std::from_chars(first, t.data() + t.size(), v);
    if (ec == std::errc() && end == t.data() + t.size()) return v;
    // Out of range (overflow becomes infinity, dropped later), nan and inf.
    const std::string s(t);
    char* stop = nullptr;
    v = std::strtod(s.c_str(), &stop);
    if (t.empty() || stop != s.c_str() + s.size()) fail("expected a number, found '" + s + "'");
    return v;
  }

  void pass(bool first) {
    std::uint64_t vertices = 0, normals = 0;  // defined so far, for relative indices
    mHasMaterial = false;
    while (readStatement()) {
      if (mTokens.empty()) continue;
      const std::string_view key = mTokens[0];
      if (key == "v") {
        ++vertices;
        if (first) readVertex();
      } else if (key == "vn") {
        ++normals;
        if (first) readNormal();
      } else if (key == "f") {
        readFace(vertices, normals, first);
      } else if (key == "usemtl") {
        const auto it = mMaterials.find(std::string(argumentText()));
        mHasMaterial = it != mMaterials.end();
        if (mHasMaterial) mMaterial = it->second;
      } else if (key == "mtllib") {
        if (first) loadMaterials(argumentText());
      } else if (key == "l" || key == "p") {
        if (first) mSink.addRejectedFace(DropReason::Degenerate);  // lines and points are no triangles
      }
      // Anything else (vt, o, g, s, curves) carries nothing a triangle soup keeps.
    }
  }

  void readVertex() {
    if (mTokens.size() < 4) fail("a vertex needs x, y and z");
    const glm::dvec3 p(number(mTokens[1]), number(mTokens[2]), number(mTokens[3]));
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) mSink.anchor(p);
    const glm::dvec3 rel = p - mSink.origin();
    StageVertex v;
    v.p[0] = static_cast<float>(rel.x);
    v.p[1] = static_cast<float>(rel.y);
    v.p[2] = static_cast<float>(rel.z);
    v.normal = kNoNormal;
    v.rgba = 0;  // no vertex colour (a real one has alpha 255)
    if (mTokens.size() >= 7) {
      // "v x y z r g b": colours from 0 to 1, or bytes where a channel is over 1.
      float c[3] = {float(number(mTokens[4])), float(number(mTokens[5])), float(number(mTokens[6]))};
      if (c[0] > 1.0f || c[1] > 1.0f || c[2] > 1.0f)
        for (float& x : c) x /= 255.0f;
      v.rgba = packRgba(unitToByte(c[0]), unitToByte(c[1]), unitToByte(c[2]));
    }
    mVertices.push(v);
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
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), i);
    if (t.empty() || ec != std::errc() || end != t.data() + t.size())
      fail(std::string("expected a ") + what + " index, found '" + std::string(t) + "'");
    if (i > 0 && static_cast<std::uint64_t>(i) <= count) return static_cast<std::uint64_t>(i) - 1;
    if (i < 0 && static_cast<std::uint64_t>(-(i + 1)) < count) return count - static_cast<std::uint64_t>(-(i + 1)) - 1;
    if (i == 0) fail(std::string("a face refers to ") + what + " 0 (OBJ counts from 1)");
    fail(std::string("a face refers to ") + what + " " + std::to_string(i) + ", and " + std::to_string(count) +
         (count == 1 ? " is" : " are") + " defined before it");
  }

  void readFace(std::uint64_t vertices, std::uint64_t normals, bool first) {
    mCorners.clear();
    bool allNormals = true;
    for (std::size_t k = 1; k < mTokens.size(); ++k) {
      const std::string_view t = mTokens[k];
      const std::size_t slash = t.find('/');
      Corner c;
      c.vertex = resolve(t.substr(0, slash), vertices, "vertex");
      if (slash != std::string_view::npos) {
        const std::size_t second = t.find('/', slash + 1);
        if (second != std::string_view::npos && second + 1 < t.size()) {
          c.normal = resolve(t.substr(second + 1), normals, "normal");
          c.hasNormal = true;
        }
      }
      allNormals &= c.hasNormal;
      mCorners.push_back(c);
    }
    if (mCorners.size() < 3) {
      if (first) mSink.addRejectedFace(DropReason::Degenerate);
      return;
    }
    if (allNormals) {
      if (first) emitFan(false);
    } else if (first) {
      ++mDeferred;
      emitFan(true);
    } else {
      emitFan(false);
    }
    if (first && ++mFacesSinceTrim == mOptions.facesPerTrim) {
      mFacesSinceTrim = 0;
      mVertices.trim();
      mNormals.trim();
      mGroups.trim();
    }
  }

  glm::vec3 position(std::uint64_t v) {
    const StageVertex& s = mVertices[v];
    return {s.p[0], s.p[1], s.p[2]};
  }

  // The face's triangles (a fan): into the normal groups (`accumulate`), or to the sink.
  void emitFan(bool accumulate) {
    for (std::size_t k = 1; k + 1 < mCorners.size(); ++k) {
      const Corner* c[3] = {&mCorners[0], &mCorners[k], &mCorners[k + 1]};
      const glm::vec3 area = glm::cross(position(c[1]->vertex) - position(c[0]->vertex),
                                        position(c[2]->vertex) - position(c[0]->vertex));
      const float len2 = glm::dot(area, area);
      const bool flat = std::isfinite(len2) && len2 > 0.0f;
      if (accumulate) {
        if (flat)
          for (const Corner* x : c) addToGroups(x->vertex, area);
        continue;
      }
      StageVertex v[3];
      for (int i = 0; i < 3; ++i) {
        v[i] = mVertices[c[i]->vertex];
        if (c[i]->hasNormal) v[i].normal = mNormals[c[i]->normal];
        else v[i].normal = groupNormal(c[i]->vertex, area, flat);
        const std::uint32_t own = v[i].rgba;
        v[i].rgba = mHasMaterial ? (own ? modulateRgba(own, mMaterial) : mMaterial) : (own ? own : kDefaultColor);
      }
      mSink.addTriangle(v[0], v[1], v[2]);
    }
  }

  void addToGroups(std::uint64_t vertex, const glm::vec3& area) {
    if (vertex >= mGroups.size()) mGroups.resize(mVertices.size());
    fv::addToGroups(mGroups[vertex], area);
  }

  std::uint32_t groupNormal(std::uint64_t vertex, const glm::vec3& area, bool flat) {
    if (!flat) return kNoNormal;  // a degenerate triangle, dropped by the stager
    return vertex < mGroups.size() ? fv::groupNormal(mGroups[vertex], area) : octEncode(area);
  }

  // Kd of each material in the named files (found next to the OBJ file); a file that
  // does not open is skipped, as Assimp does, and its materials are the default grey.
  void loadMaterials(std::string_view names) {
    if (mMaterialDir.empty()) return;
    std::vector<std::string> files;
    if (std::filesystem::is_regular_file(mMaterialDir / std::string(names))) files.emplace_back(names);
    else
      for (std::size_t i = 0; i < names.size();) {
        while (i < names.size() && isBlank(names[i])) ++i;
        std::size_t j = i;
        while (j < names.size() && !isBlank(names[j])) ++j;
        if (j > i) files.emplace_back(names.substr(i, j - i));
        i = j;
      }
    for (const std::string& file : files) {
      std::ifstream in(mMaterialDir / file);
      std::string line, current;
      while (in && std::getline(in, line)) {
        std::string_view s = trimmed(line);
        if (s.rfind("newmtl", 0) == 0 && (s.size() == 6 || isBlank(s[6]))) {
          current = std::string(trimmed(s.substr(6)));
        } else if (s.rfind("Kd", 0) == 0 && s.size() > 2 && isBlank(s[2]) && !current.empty()) {
          float c[3] = {0, 0, 0};
          std::string_view rest = trimmed(s.substr(2));
          for (float& x : c) {
            std::size_t j = 0;
            while (j < rest.size() && !isBlank(rest[j])) ++j;
            const auto r = std::from_chars(rest.data(), rest.data() + j, x);
            if (r.ec != std::errc()) x = 0.0f;
            rest = trimmed(rest.substr(j));
          }
          mMaterials[current] = packRgba(unitToByte(c[0]), unitToByte(c[1]), unitToByte(c[2]));
        }
      }
    }
  }

  BufferedReader& mIn;
  TriangleSink& mSink;
  const ObjReadOptions& mOptions;
  std::filesystem::path mMaterialDir;
  GrowingTable<StageVertex> mVertices;
  GrowingTable<std::uint32_t> mNormals;  // octahedral, or kNoNormal
  GrowingTable<NormalGroups> mGroups;    // only once a face without normals came
  std::unordered_map<std::string, std::uint32_t> mMaterials;
  bool mHasMaterial = false;
  std::uint32_t mMaterial = 0;
  std::uint64_t mLine = 0, mDeferred = 0, mFacesSinceTrim = 0;
  std::string mText, mPart;
  std::vector<std::string_view> mTokens;
  std::vector<Corner> mCorners;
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
