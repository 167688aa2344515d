#include <fv/stage/PlyReader.h>

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/BufferedReader.h>
#include <fv/stage/CreaseTable.h>
#include <fv/stage/MappedArray.h>
#include <fv/stage/TextNumber.h>
#include <fv/stage/TextureCache.h>
#include <fv/stage/WeldingSink.h>

#include <glm/geometric.hpp>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <sstream>
#include <vector>

namespace fv {
namespace {

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Scalar> parseScalar(const std::string& s) {
  if (s == "char" || s == "int8") return Scalar::Int8;
  if (s == "uchar" || s == "uint8") return Scalar::UInt8;
  if (s == "short" || s == "int16") return Scalar::Int16;
  if (s == "ushort" || s == "uint16") return Scalar::UInt16;
  if (s == "int" || s == "int32") return Scalar::Int32;
  if (s == "uint" || s == "uint32") return Scalar::UInt32;
  if (s == "float" || s == "float32") return Scalar::Float32;
  if (s == "double" || s == "float64") return Scalar::Float64;
  return std::nullopt;
}

std::size_t scalarBytes(Scalar s) {
  switch (s) {
    case Scalar::Int8: case Scalar::UInt8: return 1;
    case Scalar::Int16: case Scalar::UInt16: return 2;
    case Scalar::Int32: case Scalar::UInt32: case Scalar::Float32: return 4;
    case Scalar::Float64: return 8;
  }
  return 0;
}

bool isInteger(Scalar s) { return s != Scalar::Float32 && s != Scalar::Float64; }

// Largest value of an integer type, for normalizing colours.
double integerMax(Scalar s) {
  switch (s) {
    case Scalar::Int8: return 127.0;
    case Scalar::UInt8: return 255.0;
    case Scalar::Int16: return 32767.0;
    case Scalar::UInt16: return 65535.0;
    case Scalar::Int32: return 2147483647.0;
    case Scalar::UInt32: return 4294967295.0;
    default: return 1.0;
  }
}

enum class Role { None, X, Y, Z, NX, NY, NZ, R, G, B, A, U, V, Indices };

struct Property {
  std::string name;
  bool isList = false;
  Scalar type = Scalar::Float32;  // item type for lists
  Scalar countType = Scalar::UInt8;
  Role role = Role::None;
  std::size_t offset = 0;  // within a fixed-size binary record
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  std::uint64_t headerLine = 0;
  bool fixed() const {
    for (const auto& p : props)
      if (p.isList) return false;
    return true;
  }
  std::size_t fixedBytes() const {
    std::size_t s = 0;
    for (const auto& p : props) s += scalarBytes(p.type);
    return s;
  }
  // The fewest bytes one record can take: what a count must be checked against.
  std::uint64_t minBytes(bool ascii) const {
    std::uint64_t s = 0;
    for (const auto& p : props) s += ascii ? 2 : scalarBytes(p.isList ? p.countType : p.type);
    return s;
  }
};

enum class Encoding { Ascii, BinaryLittle, BinaryBig };

Role vertexRole(const std::string& n) {
  if (n == "x") return Role::X;
  if (n == "y") return Role::Y;
  if (n == "z") return Role::Z;
  if (n == "nx") return Role::NX;
  if (n == "ny") return Role::NY;
  if (n == "nz") return Role::NZ;
  if (n == "red" || n == "r" || n == "diffuse_red") return Role::R;
  if (n == "green" || n == "g" || n == "diffuse_green") return Role::G;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return Role::B;
  if (n == "alpha" || n == "a" || n == "diffuse_alpha") return Role::A;
  // Texture coordinates, as MeshLab and others write them per vertex.
  if (n == "texture_u" || n == "s" || n == "u") return Role::U;
  if (n == "texture_v" || n == "t" || n == "v") return Role::V;
  return Role::None;
}

class PlyParser {
 public:
  // `modelDir`: where the file's textures are (none for a memory block).
  PlyParser(BufferedReader& in, TriangleSink& sink, const PlyReadOptions& options, std::filesystem::path modelDir = {})
      : mIn(in), mSink(&sink), mOptions(options), mModelDir(std::move(modelDir)) {}

  void run();

 private:
  [[noreturn]] void fail(const std::string& what) const {
    if (mEncoding == Encoding::Ascii || !mInData) throw errorAtLine(mIn.name(), mIn.line(), what);
    throw errorAtByte(mIn.name(), mIn.offset(), what);
  }
  [[noreturn]] void failAtLine(std::uint64_t line, const std::string& what) const {
    throw errorAtLine(mIn.name(), line, what);
  }
  // ASCII: records are read as tokens, as other readers do, so a record may run
  // over lines and a line may hold several records; but one that begins mid-line,
  // after another record, and runs on to a later line shows a header whose
  // properties are not what the lines hold (a value too many or too few on a line).
  // Read on, that was reported lines later as a face's error, or not at all.
  std::string_view asciiToken() {
    const std::string_view tok = mIn.nextToken();
    if (mRecordStartLine == 0) mRecordStartLine = mIn.line();
    return tok;
  }
  void endRecord(const Element& e, std::uint64_t i) {
    if (mEncoding != Encoding::Ascii) return;
    const std::uint64_t start = mRecordStartLine, end = mIn.line();
    if (start != 0 && start == mRecordEndLine && end != start)
      failAtLine(start, e.name + " " + std::to_string(i) + " begins mid-line, after the record before it, and runs on to line " +
                            std::to_string(end) + ": the lines do not hold what the header declares for '" + e.name + "'");
    if (start != 0) mRecordEndLine = end;
    mRecordStartLine = 0;
  }
  void parseHeader();
  void readVertices(const Element& e);
  void skipElement(const Element& e);
  // Pass over faces; with `accumulate` only their area-weighted normals are gathered
  // into the crease groups of their vertices.
  void readFaces(const Element& e, bool strips, bool accumulate);
  // `corner`: the polygon's corners' own colours (a texture's), or null.
  void emitPolygon(const std::uint64_t* idx, std::size_t n, std::uint32_t faceColor, const std::uint32_t* corner,
                   bool accumulate);
  void emitTriangle(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint32_t faceColor, bool accumulate,
                    const std::uint32_t* corner = nullptr);
  void checkTrailing();
  void trimMaybe();

  double readBinary(Scalar s);
  double readAscii(Scalar s);
  double readValue(Scalar s) { return mEncoding == Encoding::Ascii ? readAscii(s) : readBinary(s); }
  void skipValue(Scalar s);

  BufferedReader& mIn;
  TriangleSink* mSink;  // the stager, or a WeldingSink in front of it for a soup
  const PlyReadOptions& mOptions;
  std::filesystem::path mModelDir;
  // "comment TextureFile NAME" lines (MeshLab's), in order: a face's texnumber picks one.
  std::vector<int> mTextureIds;
  TextureCache mTextures;
  std::vector<double> mTexcoordScratch;
  std::vector<std::uint32_t> mCornerScratch;
  // Per-vertex texture coordinates, kept when a face's texnumber may pick among
  // several textures (with one, the vertex's colour is its texel at once).
  std::optional<MappedArray<std::array<float, 2>>> mVertexUv;
  bool mTexcoordsSaid = false;
  void warnTexcoords(const std::string& why) {
    if (mTexcoordsSaid) return;
    mTexcoordsSaid = true;
    mSink->warn(mIn.name() + ": " + why + ": those corners keep their colour");
  }
  Encoding mEncoding = Encoding::Ascii;
  bool mInData = false;
  std::vector<Element> mElements;
  std::optional<MappedArray<StageVertex>> mVertices;
  std::optional<CreaseTable> mCreases;  // only while normals are computed
  SoupCount mSoupCount;  // over the face element being summed
  bool mVerticesRead = false;
  bool mHaveNormals = false;
  std::uint64_t mFacesSinceTrim = 0;
  std::vector<std::uint64_t> mIndexScratch;
  // ASCII: the line the current record's first value is on (0 before it is read),
  // and the line the last record with values ended on.
  std::uint64_t mRecordStartLine = 0, mRecordEndLine = 0;
};

double PlyParser::readBinary(Scalar s) {
  const std::size_t n = scalarBytes(s);
  const std::uint8_t* p = mIn.peek(n);
  if (!p) fail("truncated: the file ends inside an element");
  std::uint8_t b[8];
  std::memcpy(b, p, n);
  mIn.advance(n);
  if (mEncoding == Encoding::BinaryBig)
    for (std::size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  switch (s) {
    case Scalar::Int8: return static_cast<std::int8_t>(b[0]);
    case Scalar::UInt8: return b[0];
    case Scalar::Int16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::UInt16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::Int32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::UInt32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::Float32: { float v; std::memcpy(&v, b, 4); return v; }
    case Scalar::Float64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0.0;
}

double PlyParser::readAscii(Scalar s) {
  const std::string_view tok = asciiToken();
  if (tok.empty()) fail("truncated: the file ends inside an element");
  double v = 0.0;
  if (isInteger(s)) {
    long long iv = 0;
    const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), iv);
    if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
      // Some writers print integers as "3.0"; accept an exact integral float.
      const auto rf = std::from_chars(tok.data(), tok.data() + tok.size(), v);
      if (rf.ec != std::errc() || rf.ptr != tok.data() + tok.size() || v != std::floor(v))
        fail("expected an integer, found '" + std::string(tok) + "'");
      return v;
    }
    return static_cast<double>(iv);
  }
  const char* first = tok.data();
  if (*first == '+') ++first;  // from_chars rejects a leading '+'
  const auto r = std::from_chars(first, tok.data() + tok.size(), v);
  if (r.ec == std::errc::result_out_of_range) {
    // Over- and underflow: keep the sign; overflow becomes infinity (dropped later).
    v = std::strtod(std::string(tok).c_str(), nullptr);
    return v;
  }
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
    const std::string t(tok);
    if (t == "nan" || t == "NaN" || t == "-nan" || t == "inf" || t == "-inf" || t == "Inf" || t == "-Inf")
      return std::strtod(t.c_str(), nullptr);
    fail("expected a number, found '" + t + "'");
  }
  return v;
}

void PlyParser::skipValue(Scalar s) {
  if (mEncoding == Encoding::Ascii) {
    if (asciiToken().empty()) fail("truncated: the file ends inside an element");
    return;
  }
  const std::size_t n = scalarBytes(s);
  if (!mIn.peek(n)) fail("truncated: the file ends inside an element");
  mIn.advance(n);
}

void PlyParser::parseHeader() {
  std::string line;
  if (mIn.size() == 0) throw errorAtByte(mIn.name(), 0, "empty file");
  // A first line too long to be "ply" (binary data named .ply) is no PLY either.
  bool magic = false;
  try {
    magic = mIn.readLine(line, 64) && line == "ply";
  } catch (const Error&) {
  }
  if (!magic) throw errorAtByte(mIn.name(), 0, "not a PLY file (no 'ply' magic line)");
  bool haveFormat = false;
  for (;;) {
    const std::uint64_t lineNo = mIn.line();
    if (!mIn.readLine(line)) failAtLine(lineNo, "truncated header: no end_header");
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "comment") {
      std::string key;
      ss >> key;
      if (key == "TextureFile" && !mModelDir.empty()) {
        std::string name;
        std::getline(ss, name);
        const std::size_t a = name.find_first_not_of(" \t"), b = name.find_last_not_of(" \t\r");
        if (a != std::string::npos) mTextureIds.push_back(mTextures.add(findTextureFile(mModelDir, name.substr(a, b - a + 1))));
      }
      continue;
    }
    if (word.empty() || word == "obj_info") continue;
    if (word == "end_header") break;
    if (word == "format") {
      std::string enc, version;
      ss >> enc >> version;
      if (enc == "ascii") mEncoding = Encoding::Ascii;
      else if (enc == "binary_little_endian") mEncoding = Encoding::BinaryLittle;
      else if (enc == "binary_big_endian") mEncoding = Encoding::BinaryBig;
      else failAtLine(lineNo, "unknown PLY format '" + enc + "'");
      if (version != "1.0") failAtLine(lineNo, "unsupported PLY version '" + version + "'");
      haveFormat = true;
    } else if (word == "element") {
      Element e;
      std::string count;
      ss >> e.name >> count;
      std::uint64_t c = 0;
      const auto r = std::from_chars(count.data(), count.data() + count.size(), c);
      if (e.name.empty() || r.ec != std::errc() || r.ptr != count.data() + count.size())
        failAtLine(lineNo, "bad element line '" + line + "'");
      e.count = c;
      e.headerLine = lineNo;
      mElements.push_back(std::move(e));
    } else if (word == "property") {
      if (mElements.empty()) failAtLine(lineNo, "property before any element");
      Property p;
      std::string type;
      ss >> type;
      if (type == "list") {
        std::string ct, it;
        ss >> ct >> it >> p.name;
        const auto c = parseScalar(ct), i = parseScalar(it);
        if (!c || !i || p.name.empty()) failAtLine(lineNo, "bad list property '" + line + "'");
        if (!isInteger(*c)) failAtLine(lineNo, "list count type must be an integer type");
        p.isList = true;
        p.countType = *c;
        p.type = *i;
      } else {
        const auto t = parseScalar(type);
        ss >> p.name;
        if (!t || p.name.empty()) failAtLine(lineNo, "bad property '" + line + "'");
        p.type = *t;
      }
      mElements.back().props.push_back(std::move(p));
    }
    // Anything else (e.g. Blender's "Created by ..." line) is ignored, like a comment:
    // real files carry such lines and the elements they describe read fine.
  }
  if (!haveFormat) throw errorInFile(mIn.name(), "PLY header has no format line");
  mInData = true;

  // Counts the file cannot possibly hold are rejected before anything is allocated.
  const bool ascii = mEncoding == Encoding::Ascii;
  long double need = 0;
  for (const auto& e : mElements) need += static_cast<long double>(e.count) * e.minBytes(ascii);
  if (need > static_cast<long double>(mIn.remaining()) + (ascii ? 1 : 0))
    fail("element counts need at least " +
         (need < 1e19L ? std::to_string(static_cast<unsigned long long>(need)) : std::string("10^19")) +
         " bytes of data, the file has " + std::to_string(mIn.remaining()));
}

void PlyParser::trimMaybe() {
  if (++mFacesSinceTrim < mOptions.facesPerTrim) return;
  mFacesSinceTrim = 0;
  if (mVertices) mVertices->trim();
  if (mCreases) mCreases->trim();
  if (mVertexUv) mVertexUv->trim();
}

void PlyParser::readVertices(const Element& e) {
  Element plan = e;
  bool hasXyz[3] = {false, false, false};
  bool hasNormal[3] = {false, false, false};
  bool hasColor = false;
  bool hasUv[2] = {false, false};
  std::size_t offset = 0;
  Scalar colorType = Scalar::UInt8;
  for (auto& p : plan.props) {
    p.role = p.isList ? Role::None : vertexRole(p.name);
    p.offset = offset;
    offset += scalarBytes(p.type);
    switch (p.role) {
      case Role::X: hasXyz[0] = true; break;
      case Role::Y: hasXyz[1] = true; break;
      case Role::Z: hasXyz[2] = true; break;
      case Role::NX: hasNormal[0] = true; break;
      case Role::NY: hasNormal[1] = true; break;
      case Role::NZ: hasNormal[2] = true; break;
      case Role::R: case Role::G: case Role::B: hasColor = true; colorType = p.type; break;
      case Role::U: hasUv[0] = true; break;
      case Role::V: hasUv[1] = true; break;
      default: break;
    }
  }
  if (!hasXyz[0] || !hasXyz[1] || !hasXyz[2]) failAtLine(e.headerLine, "vertex element lacks x, y or z");
  mHaveNormals = hasNormal[0] && hasNormal[1] && hasNormal[2];
  const bool hasTexcoords = hasUv[0] && hasUv[1];
  (void)colorType;

  mVertices.emplace(e.count, mOptions.tempDir, mOptions.spillBytes);
  if (hasTexcoords && mTextureIds.size() > 1) mVertexUv.emplace(e.count, mOptions.tempDir, mOptions.spillBytes);
  mSink->addInputVertices(e.count);
  const bool fixedBinary = mEncoding != Encoding::Ascii && plan.fixed();
  const std::size_t recordBytes = plan.fixedBytes();
  const bool swap = mEncoding == Encoding::BinaryBig;
  std::uint64_t sinceTrim = 0;
  bool anchored = false;
  glm::dvec3 origin(0.0);

  for (std::uint64_t i = 0; i < e.count; ++i) {
    double v[12] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 0, 0};  // x y z nx ny nz r g b a u v
    double colorScale[4] = {1, 1, 1, 1};
    if (fixedBinary) {
      const std::uint8_t* rec = mIn.peek(recordBytes);
      if (!rec) fail("truncated: vertex " + std::to_string(i) + " of " + std::to_string(e.count));
      for (const auto& p : plan.props) {
        if (p.role == Role::None) continue;
        std::uint8_t b[8];
        const std::size_t n = scalarBytes(p.type);
        std::memcpy(b, rec + p.offset, n);
        if (swap)
          for (std::size_t k = 0; k < n / 2; ++k) std::swap(b[k], b[n - 1 - k]);
        double x = 0.0;
        switch (p.type) {
          case Scalar::Int8: x = static_cast<std::int8_t>(b[0]); break;
          case Scalar::UInt8: x = b[0]; break;
          case Scalar::Int16: { std::int16_t t; std::memcpy(&t, b, 2); x = t; break; }
          case Scalar::UInt16: { std::uint16_t t; std::memcpy(&t, b, 2); x = t; break; }
          case Scalar::Int32: { std::int32_t t; std::memcpy(&t, b, 4); x = t; break; }
          case Scalar::UInt32: { std::uint32_t t; std::memcpy(&t, b, 4); x = t; break; }
          case Scalar::Float32: { float t; std::memcpy(&t, b, 4); x = t; break; }
          case Scalar::Float64: { double t; std::memcpy(&t, b, 8); x = t; break; }
        }
        const int slot = static_cast<int>(p.role) - static_cast<int>(Role::X);
        v[slot] = x;
        if (slot >= 6 && slot < 10) colorScale[slot - 6] = integerMax(p.type);
      }
      mIn.advance(recordBytes);
    } else {
      for (const auto& p : plan.props) {
        if (p.isList) {
          const double count = readValue(p.countType);
          if (count < 0 || count > mOptions.maxFaceVertices) fail("bad list length in vertex element");
          for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(count); ++k) skipValue(p.type);
          continue;
        }
        if (p.role == Role::None) {
          skipValue(p.type);
          continue;
        }
        const int slot = static_cast<int>(p.role) - static_cast<int>(Role::X);
        v[slot] = readValue(p.type);
        if (slot >= 6 && slot < 10) colorScale[slot - 6] = integerMax(p.type);
      }
    }
    endRecord(e, i);
    if (!anchored && std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2])) {
      mSink->anchor({v[0], v[1], v[2]});
      origin = mSink->origin();
      anchored = true;
    }
    StageVertex& sv = (*mVertices)[i];
    for (int k = 0; k < 3; ++k) sv.p[k] = static_cast<float>(v[k] - origin[k]);
    sv.normal = kNoNormal;
    if (mHaveNormals) {
      const glm::vec3 n(static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5]));
      const float len2 = glm::dot(n, n);
      if (std::isfinite(len2) && len2 > 1e-20f) sv.normal = octEncode(n);
    }
    if (hasColor) {
      sv.rgba = packRgba(unitToByte(static_cast<float>(v[6] / colorScale[0])),
                         unitToByte(static_cast<float>(v[7] / colorScale[1])),
                         unitToByte(static_cast<float>(v[8] / colorScale[2])),
                         unitToByte(static_cast<float>(v[9] / colorScale[3])));
    } else {
      sv.rgba = kDefaultColor;
    }
    // Per-vertex texture coordinates: with one texture, its texel is the vertex's
    // colour; with several, the face's texnumber picks (readFaces).
    if (hasTexcoords && mTextureIds.size() == 1)
      if (const auto texel = mTextures.sample(mTextureIds[0], v[10], v[11], *mSink)) sv.rgba = *texel;
    if (mVertexUv) (*mVertexUv)[i] = {static_cast<float>(v[10]), static_cast<float>(v[11])};
    if (++sinceTrim == (1u << 22)) {
      sinceTrim = 0;
      mVertices->trim();
    }
  }
  mVerticesRead = true;
}

void PlyParser::skipElement(const Element& e) {
  if (e.props.empty()) return;  // records of nothing take no bytes, however many
  if (mEncoding != Encoding::Ascii && e.fixed()) {
    const std::uint64_t bytes = e.count * e.fixedBytes();
    if (bytes > mIn.remaining()) fail("truncated: element '" + e.name + "' runs past the end of the file");
    mIn.seek(mIn.offset() + bytes, mIn.line());
    return;
  }
  for (std::uint64_t i = 0; i < e.count; ++i) {
    for (const auto& p : e.props) {
      if (!p.isList) {
        skipValue(p.type);
        continue;
      }
      const double count = readValue(p.countType);
      if (count < 0 || count > static_cast<double>(mIn.remaining()) + 1) fail("bad list length in element '" + e.name + "'");
      for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(count); ++k) skipValue(p.type);
    }
    endRecord(e, i);
  }
}

void PlyParser::emitTriangle(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint32_t faceColor,
                             bool accumulate, const std::uint32_t* corner) {
  const StageVertex& va = (*mVertices)[a];
  const StageVertex& vb = (*mVertices)[b];
  const StageVertex& vc = (*mVertices)[c];
  glm::vec3 area(0.0f), unit(0.0f);
  if (mCreases) {
    const glm::vec3 pa(va.p[0], va.p[1], va.p[2]), pb(vb.p[0], vb.p[1], vb.p[2]), pc(vc.p[0], vc.p[1], vc.p[2]);
    area = glm::cross(pb - pa, pc - pa);  // length = twice the area: area weighting
    if (!std::isfinite(area.x + area.y + area.z)) area = glm::vec3(0.0f);
    if (area != glm::vec3(0.0f)) unit = glm::normalize(area);
  }
  if (accumulate) {
    if (area == glm::vec3(0.0f)) return;
    for (const std::uint64_t v : {a, b, c}) {
      mSoupCount.add(!mCreases->used(v));
      mCreases->add(v, area, unit);
    }
    return;
  }
  if (faceColor == 0 && !corner && !mCreases) {
    mSink->addTriangle(va, vb, vc);
    return;
  }
  StageVertex ca = va, cb = vb, cc = vc;
  if (area != glm::vec3(0.0f)) {
    // The crease normal of each corner's group (a degenerate triangle keeps none:
    // the stager drops it).
    ca.normal = mCreases->normal(a, area, unit);
    cb.normal = mCreases->normal(b, area, unit);
    cc.normal = mCreases->normal(c, area, unit);
  }
  if (faceColor != 0) ca.rgba = cb.rgba = cc.rgba = faceColor;
  if (corner) {
    // A texture's texel where the corner has one (0: none).
    if (corner[0]) ca.rgba = corner[0];
    if (corner[1]) cb.rgba = corner[1];
    if (corner[2]) cc.rgba = corner[2];
  }
  mSink->addTriangle(ca, cb, cc);
}

void PlyParser::emitPolygon(const std::uint64_t* idx, std::size_t n, std::uint32_t faceColor, const std::uint32_t* corner,
                            bool accumulate) {
  if (n < 3) {
    if (!accumulate) mSink->addRejectedFace(DropReason::Degenerate);
    return;
  }
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const std::uint32_t three[3] = {corner ? corner[0] : 0u, corner ? corner[k] : 0u, corner ? corner[k + 1] : 0u};
    emitTriangle(idx[0], idx[k], idx[k + 1], faceColor, accumulate, corner ? three : nullptr);
  }
}

void PlyParser::readFaces(const Element& e, bool strips, bool accumulate) {
  const Property* indices = nullptr;
  for (const auto& p : e.props)
    if (p.isList && (p.name == "vertex_indices" || p.name == "vertex_index")) indices = &p;
  if (!indices)
    for (const auto& p : e.props)
      if (p.isList) indices = &p;
  if (!indices) failAtLine(e.headerLine, "element '" + e.name + "' has no vertex index list");
  if (!isInteger(indices->type)) failAtLine(e.headerLine, "vertex indices must be an integer type");
  if (e.count > 0 && !mVerticesRead) failAtLine(e.headerLine, "faces before vertices are not supported");
  const std::uint64_t vertexCount = mVertices ? mVertices->size() : 0;
  const std::uint64_t maxList = strips ? ~0ull : mOptions.maxFaceVertices;

  for (std::uint64_t f = 0; f < e.count; ++f) {
    double rgb[4] = {-1, -1, -1, -1};
    double scale[4] = {1, 1, 1, 1};
    double texnumber = 0;
    mIndexScratch.clear();
    mTexcoordScratch.clear();
    std::uint64_t listStart = 0;
    for (const auto& p : e.props) {
      if (&p == indices) {
        listStart = mIn.offset();
        const double count = readValue(p.countType);
        if (count < 0 || count > static_cast<double>(maxList))
          fail("face " + std::to_string(f) + " has " + countText(count) + " vertices");
        const auto n = static_cast<std::uint64_t>(count);
        if (n * scalarBytes(p.type) > mIn.remaining() + 1 && mEncoding != Encoding::Ascii)
          fail("truncated: face " + std::to_string(f) + " runs past the end of the file");
        for (std::uint64_t k = 0; k < n; ++k) {
          const double v = readValue(p.type);
          if (strips && v == -1.0) {
            mIndexScratch.push_back(~0ull);
            continue;
          }
          if (v < 0 || v >= static_cast<double>(vertexCount))
            fail("face " + std::to_string(f) + " refers to vertex " + countText(v) +
                 ", the file has " + std::to_string(vertexCount));
          mIndexScratch.push_back(static_cast<std::uint64_t>(v));
        }
        continue;
      }
      if (p.isList) {
        const double count = readValue(p.countType);
        if (count < 0 || count > static_cast<double>(mIn.remaining()) + 1) fail("bad list length in element '" + e.name + "'");
        // MeshLab's per-corner texture coordinates: u v for each corner.
        const bool texcoords = (p.name == "texcoord" || p.name == "texcoords") && !mTextureIds.empty() && !accumulate;
        for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(count); ++k) {
          if (texcoords) mTexcoordScratch.push_back(readValue(p.type));
          else skipValue(p.type);
        }
        continue;
      }
      if (p.name == "texnumber") {
        texnumber = readValue(p.type);
        continue;
      }
      const Role r = vertexRole(p.name);
      if (r == Role::R || r == Role::G || r == Role::B || r == Role::A) {
        const int slot = static_cast<int>(r) - static_cast<int>(Role::R);
        rgb[slot] = readValue(p.type);
        scale[slot] = integerMax(p.type);
      } else {
        skipValue(p.type);
      }
    }
    (void)listStart;
    endRecord(e, f);
    std::uint32_t faceColor = 0;
    if (rgb[0] >= 0 && rgb[1] >= 0 && rgb[2] >= 0) {
      faceColor = packRgba(unitToByte(static_cast<float>(rgb[0] / scale[0])),
                           unitToByte(static_cast<float>(rgb[1] / scale[1])),
                           unitToByte(static_cast<float>(rgb[2] / scale[2])),
                           rgb[3] >= 0 ? unitToByte(static_cast<float>(rgb[3] / scale[3])) : 255);
      if (faceColor == 0) faceColor = packRgba(0, 0, 0, 0) | 1u;  // 0 means "none" below
    }
    const std::uint32_t* corner = nullptr;
    const bool perCorner = !mTexcoordScratch.empty(), perVertex = mVertexUv.has_value() && !perCorner;
    int stripTexture = -1;
    if (!accumulate && (perCorner || perVertex)) {
      if (strips && perCorner) {
        warnTexcoords("texture coordinates on triangle strips are not read");
      } else if (strips && texnumber >= 0 && texnumber < static_cast<double>(mTextureIds.size())) {
        stripTexture = mTextureIds[static_cast<std::size_t>(texnumber)];  // per-vertex: each triangle's corners below
      } else if (perCorner && mTexcoordScratch.size() != 2 * mIndexScratch.size()) {
        warnTexcoords("face " + std::to_string(f) + " has " + std::to_string(mTexcoordScratch.size()) +
                      " texture coordinates for " + std::to_string(mIndexScratch.size()) + " corners");
      } else if (!(texnumber >= 0 && texnumber < static_cast<double>(mTextureIds.size()))) {
        char shown[32];
        std::snprintf(shown, sizeof shown, "%g", texnumber);
        warnTexcoords("face " + std::to_string(f) + " has texnumber " + shown + ", and the header names " +
                      std::to_string(mTextureIds.size()) + " TextureFile(s)");
      } else {
        const int texture = mTextureIds[static_cast<std::size_t>(texnumber)];
        mCornerScratch.assign(mIndexScratch.size(), 0u);
        for (std::size_t k = 0; k < mIndexScratch.size(); ++k) {
          const double u = perCorner ? mTexcoordScratch[2 * k] : (*mVertexUv)[mIndexScratch[k]][0];
          const double v = perCorner ? mTexcoordScratch[2 * k + 1] : (*mVertexUv)[mIndexScratch[k]][1];
          if (const auto texel = mTextures.sample(texture, u, v, *mSink)) mCornerScratch[k] = *texel;
        }
        corner = mCornerScratch.data();
      }
    }
    if (!strips) {
      emitPolygon(mIndexScratch.data(), mIndexScratch.size(), faceColor, corner, accumulate);
    } else {
      // A strip: -1 restarts it; every other triangle is flipped to keep the winding.
      std::size_t run = 0;
      for (std::size_t k = 0; k < mIndexScratch.size(); ++k) {
        if (mIndexScratch[k] == ~0ull) {
          run = 0;
          continue;
        }
        if (++run < 3) continue;
        const std::uint64_t a = mIndexScratch[k - 2], b = mIndexScratch[k - 1], c = mIndexScratch[k];
        if (a == b || b == c || a == c) {
          if (!accumulate) mSink->addRejectedFace(DropReason::Degenerate);  // strip stitching
          continue;
        }
        const std::uint64_t first = run % 2 == 1 ? a : b, second = run % 2 == 1 ? b : a;
        std::uint32_t three[3] = {0, 0, 0};
        if (stripTexture >= 0) {
          const std::uint64_t order[3] = {first, second, c};
          for (int j = 0; j < 3; ++j)
            if (const auto texel = mTextures.sample(stripTexture, (*mVertexUv)[order[j]][0], (*mVertexUv)[order[j]][1], *mSink))
              three[j] = *texel;
        }
        emitTriangle(first, second, c, faceColor, accumulate, stripTexture >= 0 ? three : nullptr);
      }
    }
    trimMaybe();
  }
}

void PlyParser::checkTrailing() {
  if (mEncoding == Encoding::Ascii) {
    const std::uint64_t line = mIn.line();
    const std::string_view tok = mIn.nextToken();
    if (!tok.empty()) failAtLine(line, "trailing data after the last element: '" + std::string(tok) + "'");
    return;
  }
  // Binary: a writer's final newline is tolerated, anything else is not.
  while (!mIn.atEnd()) {
    const std::uint8_t* p = mIn.peek(1);
    if (*p != '\n' && *p != '\r' && *p != ' ' && *p != '\t' && *p != 0)
      fail("trailing data after the last element (" + std::to_string(mIn.remaining()) + " bytes)");
    mIn.advance(1);
  }
}

void PlyParser::run() {
  parseHeader();
  for (const Element& e : mElements) {
    const bool isFace = e.name == "face";
    const bool isStrip = e.name == "tristrips";
    if (e.name == "vertex" && !mVerticesRead) {
      readVertices(e);
    } else if ((isFace || isStrip) && e.count > 0) {
      if (!mVerticesRead) failAtLine(e.headerLine, "faces before vertices are not supported");
      if (!mHaveNormals) {
        // Two passes: gather the faces' area-weighted normals into their vertices'
        // crease groups (CreaseNormals.h, as OBJ and OFF), then read the faces again.
        const std::uint64_t start = mIn.offset(), line = mIn.line(), recordEnd = mRecordEndLine;
        // Zeros already (GrowingTable.h): clearing them made a 100M-triangle file's
        // 600 MB of normal sums resident at once.
        mCreases.emplace(mOptions.tempDir, mOptions.spillBytes);
        mCreases->resize(mVertices->size());
        mSoupCount = {};
        readFaces(e, isStrip, true);
        if (mSoupCount.soup()) {
          // A soup (WeldingSink.h's SoupCount): welded by position instead, the
          // faces read twice more through it.
          mCreases.reset();
          throughWeldingSink(mSink, [&] {
            mIn.seek(start, line);
            mRecordEndLine = recordEnd;
            readFaces(e, isStrip, false);
          });
          continue;
        }
        mCreases->finish();
        mIn.seek(start, line);
        mRecordEndLine = recordEnd;
      }
      readFaces(e, isStrip, false);
      mCreases.reset();
    } else {
      skipElement(e);
    }
  }
  checkTrailing();
}

}  // namespace

void readPly(const std::filesystem::path& path, TriangleSink& sink, const PlyReadOptions& options) {
  BufferedReader in(path);
  PlyParser(in, sink, options, path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path()).run();
}

void readPlyMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const PlyReadOptions& options) {
  BufferedReader in(data, size, name);
  PlyParser(in, sink, options).run();
}

}  // namespace fv
