#include <fv/stage/StlReader.h>

#include <fv/core/Error.h>
#include <fv/core/Text.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>
#include <fv/stage/BufferedReader.h>
#include <fv/stage/LittleEndian.h>
#include <fv/stage/TextNumber.h>
#include <fv/stage/WeldingSink.h>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string_view>
#include <vector>

namespace fv {
namespace {

constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kPreambleBytes = 84;  // header and triangle count
constexpr std::size_t kRecordBytes = 50;    // normal, three vertices, attribute word
// What is looked at to tell ASCII from binary.
constexpr std::size_t kSniffBytes = 512;


bool isSpace(std::uint8_t c) { return isTextBlank(c, false); }

// NUL and DOS's end-of-file mark (^Z) pad some ASCII files' ends; Assimp read past.
bool isPad(std::uint8_t c) { return isTextBlank(c, true) && !isSpace(c); }

constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

bool hasUtf8Bom(const std::uint8_t* p, std::size_t n) {
  return n >= 3 && std::memcmp(p, kUtf8Bom.data(), 3) == 0;
}

// "solid" first (after a UTF-8 byte order mark and blanks), in any case; a name may
// follow at once ("solidworks part" was written so, and Assimp read it).
bool beginsWithSolid(const std::uint8_t* p, std::size_t n) {
  std::size_t i = hasUtf8Bom(p, n) ? 3 : 0;
  while (i < n && isSpace(p[i])) ++i;
  return startsWithIgnoringCase(std::string_view(reinterpret_cast<const char*>(p + i), n - i), "solid");
}

// Where text stops, or npos: after its first line (a name may hold anything), no
// control byte but white space, and NULs or ^Zs only as padding at the end. A
// binary STL's first records (its floats) have control bytes or NULs between other
// bytes.
std::size_t firstNonText(const std::uint8_t* p, std::size_t n) {
  std::size_t i = 0;
  while (i < n && i < kHeaderBytes && p[i] != '\n' && p[i] != '\r') ++i;
  bool padding = false;
  for (; i < n; ++i) {
    if (isPad(p[i])) {
      padding = true;
    } else if (padding || (p[i] < 0x20 && !isSpace(p[i]))) {
      return i;
    }
  }
  return std::string_view::npos;
}

std::uint8_t fiveBitsToByte(unsigned c) { return static_cast<std::uint8_t>((c * 255u + 15u) / 31u); }

// A file normal further than 60 degrees from its facet's winding is not the facet's.
constexpr double kAgreeCos = 0.5;

// Emits one facet: positions in double (ASCII keeps its digits), made relative to
// the sink's origin, anchored by the first finite vertex. The file's normal where it
// agrees with the winding (within 60 degrees); else none, for the stager's, by the winding: the renderer
// lights the face it sees by its winding, and some writers' normals all point the
// other way (the trueSpace spider Debian ships with Assimp came out black).
// Welding (`fileNormals` false), no corner has one: WeldingSink gives them theirs.
void emitFacet(TriangleSink& sink, const glm::dvec3* v, std::size_t corners, const glm::dvec3& fileNormal,
               std::uint32_t rgba, bool fileNormals) {
  if (corners < 3) {
    sink.addRejectedFace(DropReason::Degenerate);
    return;
  }
  std::uint32_t normal = kNoNormal;
  glm::dvec3 unit(0.0);
  const double len2 = glm::dot(fileNormal, fileNormal);
  if (fileNormals && std::isfinite(len2) && len2 > 1e-30) {
    unit = fileNormal / std::sqrt(len2);
    normal = octEncode(glm::vec3(unit));
  }
  for (std::size_t k = 0; k < corners; ++k)
    if (std::isfinite(v[k].x) && std::isfinite(v[k].y) && std::isfinite(v[k].z)) {
      sink.anchor(v[k]);
      break;
    }
  const glm::dvec3 origin = sink.origin();
  const auto stage = [&](const glm::dvec3& p, std::uint32_t n) {
    const glm::dvec3 r = p - origin;
    return StageVertex{{static_cast<float>(r.x), static_cast<float>(r.y), static_cast<float>(r.z)}, n, rgba};
  };
  for (std::size_t k = 1; k + 1 < corners; ++k) {
    const glm::dvec3 wound = glm::cross(v[k] - v[0], v[k + 1] - v[0]);
    const bool agrees = normal != kNoNormal && glm::dot(wound, unit) >= kAgreeCos * glm::length(wound);
    const std::uint32_t n = agrees ? normal : kNoNormal;
    sink.addTriangle(stage(v[0], n), stage(v[k], n), stage(v[k + 1], n));
  }
}

void readBinary(BufferedReader& in, TriangleSink& sink, std::uint64_t count, bool fileNormals) {
  const std::uint8_t* head = in.peek(kPreambleBytes);
  // Materialise Magics: "COLOR=" and four bytes in the header give the default colour
  // and turn the attribute word's meaning around.
  bool materialise = false;
  std::uint32_t objectColour = kDefaultColor;
  const std::string_view header(reinterpret_cast<const char*>(head), kHeaderBytes);
  if (const auto at = header.find("COLOR="); at != std::string_view::npos && at + 10 <= kHeaderBytes) {
    materialise = true;
    const auto* c = head + at + 6;
    objectColour = packRgba(c[0], c[1], c[2], 255);
  }
  in.advance(kPreambleBytes);
  sink.addInputVertices(3 * count);
  constexpr std::uint64_t kBatch = BufferedReader::kMaxPeek / kRecordBytes;
  glm::dvec3 v[3];
  for (std::uint64_t done = 0; done < count;) {
    const std::uint64_t n = std::min(kBatch, count - done);
    const std::uint8_t* p = in.peek(n * kRecordBytes);
    if (!p) throw errorAtByte(in.name(), in.offset(), "read failed: the file shrank while being read");
    for (std::uint64_t i = 0; i < n; ++i, p += kRecordBytes) {
      const glm::dvec3 normal(loadLeFloat(p), loadLeFloat(p + 4), loadLeFloat(p + 8));
      for (int k = 0; k < 3; ++k) v[k] = glm::dvec3(loadLeFloat(p + 12 + 12 * k), loadLeFloat(p + 16 + 12 * k), loadLeFloat(p + 20 + 12 * k));
      const unsigned attr = unsigned(p[48]) | unsigned(p[49]) << 8;
      const unsigned lo = attr & 31u, mid = (attr >> 5) & 31u, hi = (attr >> 10) & 31u;
      std::uint32_t rgba = kDefaultColor;
      if (materialise)
        rgba = (attr & 0x8000u) ? objectColour : packRgba(fiveBitsToByte(lo), fiveBitsToByte(mid), fiveBitsToByte(hi));
      else if (attr & 0x8000u)
        rgba = packRgba(fiveBitsToByte(hi), fiveBitsToByte(mid), fiveBitsToByte(lo));
      emitFacet(sink, v, 3, normal, rgba, fileNormals);
    }
    in.advance(n * kRecordBytes);
    done += n;
  }
}

class AsciiParser {
 public:
  AsciiParser(BufferedReader& in, TriangleSink& sink, bool fileNormals) : mIn(in), mSink(sink), mFileNormals(fileNormals) {}

  void run() {
    mIn.setPaddingIsBlank(true);
    if (const std::uint8_t* bom = mIn.peek(3); bom && hasUtf8Bom(bom, 3)) mIn.advance(3);
    std::string_view t = token();
    if (!isSolid(t)) fail("expected 'solid', found '" + shownToken(t) + "'");
    std::uint64_t facets = 0;
    bool inName = !skipName();
    for (;;) {
      t = token();
      if (t.empty()) break;  // no endsolid: what was read is the model
      if (equalsIgnoringCase(t, "facet")) {
        readFacet();
        ++facets;
        inName = false;
      } else if (equalsIgnoringCase(t, "endsolid")) {
        // Its name, then another solid, a facet outside any (a file of solids run
        // together), or the end; anything else (a second endsolid, a trailer) Assimp
        // read past, and so do we.
        skipName();
        for (t = token(); !t.empty() && !isSolid(t) && !equalsIgnoringCase(t, "facet"); t = token()) {
        }
        if (t.empty()) break;
        if (equalsIgnoringCase(t, "facet")) {
          readFacet();
          ++facets;
          inName = false;
        } else {
          inName = !skipName();
        }
      } else if (!inName) {
        fail("expected 'facet' or 'endsolid', found '" + shownToken(t) + "'");
      }
    }
    if (facets == 0) throw errorAtLine(mIn.name(), mLastLine, "no facet: not a model");
    mSink.addInputVertices(mVertices);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw errorAtLine(mIn.name(), mIn.line(), what); }
  // At the end of the file: the line of the last token (a final line end has moved
  // the reader's count on).
  [[noreturn]] void failAtEnd(const std::string& expected) const {
    throw errorAtLine(mIn.name(), mLastLine, "the file ends inside a facet (expected " + expected + "): truncated?");
  }
  std::string_view token() {
    const std::string_view t = mIn.nextToken();
    if (!t.empty()) mLastLine = mIn.line();
    return t;
  }

  void expect(std::string_view word) {
    const std::string_view t = token();
    if (t.empty()) failAtEnd("'" + std::string(word) + "'");
    if (!equalsIgnoringCase(t, word)) fail("expected '" + std::string(word) + "', found '" + shownToken(t) + "'");
  }

  double number() {
    const std::string_view t = token();
    if (t.empty()) failAtEnd("a number");
    double v = 0.0;
    if (!parseTextNumber(t, &v)) fail("expected a number, found '" + shownToken(t) + "'");
    return v;
  }

  glm::dvec3 point() {
    const double x = number(), y = number();
    return {x, y, number()};
  }

  void readFacet() {
    expect("normal");
    const glm::dvec3 normal = point();
    expect("outer");
    expect("loop");
    mCorners.clear();
    for (;;) {
      const std::string_view t = token();
      if (t.empty()) failAtEnd("'vertex' or 'endloop'");
      if (equalsIgnoringCase(t, "endloop")) break;
      if (!equalsIgnoringCase(t, "vertex")) fail("expected 'vertex' or 'endloop', found '" + shownToken(t) + "'");
      if (mCorners.size() == kMaxCorners) fail("a facet of more than " + std::to_string(kMaxCorners) + " vertices");
      mCorners.push_back(point());
    }
    expect("endfacet");
    mVertices += mCorners.size();
    emitFacet(mSink, mCorners.data(), mCorners.size(), normal, kDefaultColor, mFileNormals);
  }

  // STL facets are triangles; polygons are fanned, up to this many corners.
  static constexpr std::size_t kMaxCorners = 1u << 16;

  // "solid", or a name run into it ("solidworks part").
  static bool isSolid(std::string_view t) { return startsWithIgnoringCase(t, "solid"); }

  // The rest of a solid's (or endsolid's) line, its name, which may hold any word
  // ("solid facet test"); false when no line end is near (a file on one line), and
  // then the name runs to the first keyword.
  bool skipName() {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(mIn.remaining(), BufferedReader::kMaxPeek));
    const std::uint8_t* p = n > 0 ? mIn.peek(n) : nullptr;
    if (!p) return false;
    const auto* lf = static_cast<const std::uint8_t*>(std::memchr(p, '\n', n));
    const auto* cr = static_cast<const std::uint8_t*>(std::memchr(p, '\r', n));
    if (lf && (!cr || cr + 1 >= lf)) {
      std::string rest;
      mIn.readLine(rest, n);  // through the line end, counted
      return true;
    }
    if (cr) {
      mIn.advance(static_cast<std::size_t>(cr - p));  // a lone CR: the tokens count no lines there
      return true;
    }
    return false;
  }
  BufferedReader& mIn;
  TriangleSink& mSink;
  std::vector<glm::dvec3> mCorners;
  std::uint64_t mVertices = 0;
  std::uint64_t mLastLine = 1;
  bool mFileNormals;
};

void read(BufferedReader& in, TriangleSink& sink, bool fileNormals) {
  const std::uint64_t size = in.size();
  if (size == 0) throw errorAtByte(in.name(), 0, "empty file");
  const std::uint8_t* head = in.peek(static_cast<std::size_t>(std::min<std::uint64_t>(size, kSniffBytes)));
  if (!head) throw errorAtByte(in.name(), 0, "read failed: the file shrank while being read");
  const std::uint64_t count = size >= kPreambleBytes ? loadLe32(head + kHeaderBytes) : 0;
  const std::uint64_t binaryBytes = kPreambleBytes + kRecordBytes * count;
  if (size >= kPreambleBytes && binaryBytes == size) {
    if (count == 0) throw errorAtByte(in.name(), kHeaderBytes, "binary STL header counts 0 triangles: not a model");
    return readBinary(in, sink, count, fileNormals);
  }
  const std::size_t sniffed = static_cast<std::size_t>(std::min<std::uint64_t>(size, kSniffBytes));
  const std::size_t nonText = firstNonText(head, sniffed);
  const bool solid = beginsWithSolid(head, sniffed);
  if (solid && nonText == std::string_view::npos) {
    AsciiParser(in, sink, fileNormals).run();
    return;
  }
  if (sniffed >= 2 && ((head[0] == 0xFF && head[1] == 0xFE) || (head[0] == 0xFE && head[1] == 0xFF)))
    throw errorAtByte(in.name(), 0, "UTF-16 text, not an STL file: save it as ASCII (or UTF-8)");
  if (size < kPreambleBytes || nonText == std::string_view::npos)
    throw errorAtByte(in.name(), 0,
                      "not an STL file: neither ASCII (beginning with 'solid') nor binary (an 84-byte header, then 50 bytes a triangle)");
  // Binary only when its size is what its count says, as Assimp had it: any file of
  // 84 bytes or more has some count there (an executable's is 64).
  const std::string notAscii =
      solid ? ", and not ASCII either (it begins with 'solid', but byte " + std::to_string(nonText) + " is not text)" : "";
  if (count == 0)
    throw errorAtByte(in.name(), kHeaderBytes,
                      "binary STL header counts 0 triangles, but " + std::to_string(size - kPreambleBytes) + " bytes follow it" +
                          notAscii);
  const std::string counted = "binary STL header counts " + std::to_string(count) + (count == 1 ? " triangle (" : " triangles (") +
                              std::to_string(binaryBytes) + " bytes), the file has " + std::to_string(size);
  throw errorAtByte(in.name(), kHeaderBytes,
                    counted + (!notAscii.empty() ? notAscii : binaryBytes > size ? ": truncated?" : ": not an STL file, or a wrong count"));
}

}  // namespace

void readStl(const std::filesystem::path& path, TriangleSink& sink, const StlReadOptions& options) {
  if (options.facetNormals) {
    BufferedReader in(path);
    return read(in, sink, true);
  }
  TriangleSink* out = &sink;
  throughWeldingSink(out, [&] {
    BufferedReader in(path);
    read(in, *out, false);
  });
}

void readStlMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink,
                   const StlReadOptions& options) {
  if (options.facetNormals) {
    BufferedReader in(data, size, name);
    return read(in, sink, true);
  }
  TriangleSink* out = &sink;
  throughWeldingSink(out, [&] {
    BufferedReader in(data, size, name);
    read(in, *out, false);
  });
}

}  // namespace fv
