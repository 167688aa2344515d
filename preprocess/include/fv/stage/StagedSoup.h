#pragma once
// The staged triangle soup: what every input format becomes before construction.
// A flat file of fixed-size triangle records after a 128-byte header, written once,
// sequentially, and read back sequentially by the chunker. Positions are float,
// relative to a double-precision origin, so a model at 1e7 keeps its precision.

#include <fv/core/AtomicFile.h>

#include <glm/vec3.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <vector>

namespace fv {

inline constexpr char kSoupMagic[8] = {'F', 'V', 'S', 'O', 'U', 'P', '\r', '\n'};
inline constexpr std::uint32_t kSoupVersion = 1;

// One triangle, self-contained (no shared vertices): a soup.
struct StagedTriangle {
  float p[3][3];       // vertex positions relative to SoupHeader::origin
  std::uint32_t n[3];  // per-vertex unit normals, octahedral (fv/format/Octahedral.h)
  std::uint32_t c[3];  // per-vertex RGBA8 colours (fv/format/Color.h)
};
static_assert(sizeof(StagedTriangle) == 60);
static_assert(alignof(StagedTriangle) == 4);

struct SoupHeader {
  char magic[8];                // kSoupMagic
  std::uint32_t version;        // kSoupVersion
  std::uint32_t headerBytes;    // sizeof(SoupHeader): records start here
  std::uint32_t recordBytes;    // sizeof(StagedTriangle)
  std::uint32_t reserved0;      // zero
  std::uint64_t triangleCount;  // number of records that follow
  double origin[3];             // world position every record is relative to
  float boundsMin[3];           // tight bounds of all vertices, relative to origin
  float boundsMax[3];
  std::uint8_t reserved1[44];   // zero
  std::uint32_t headerCrc;      // crc32c of the bytes before this field
};
static_assert(sizeof(SoupHeader) == 128);

// Where staged triangles go: a file (SoupWriter) or memory (MemorySoup).
class SoupStore {
 public:
  virtual ~SoupStore() = default;
  virtual void setOrigin(const glm::dvec3& origin) = 0;
  virtual void add(const StagedTriangle& t) = 0;
  virtual void finish() = 0;
  std::uint64_t count() const { return mCount; }
  // Tight bounds relative to the origin; zero when empty.
  glm::vec3 boundsMin() const;
  glm::vec3 boundsMax() const;

 protected:
  void grow(const StagedTriangle& t);
  glm::vec3 mMin{std::numeric_limits<float>::max()}, mMax{std::numeric_limits<float>::lowest()};
  std::uint64_t mCount = 0;
};

// Writes a soup atomically: nothing appears at `path` until finish() succeeds.
class SoupWriter final : public SoupStore {
 public:
  explicit SoupWriter(const std::filesystem::path& path);
  void setOrigin(const glm::dvec3& origin) override;
  void add(const StagedTriangle& t) override;
  // Patches the header (count, bounds, checksum) and renames the file into place.
  void finish() override;
  std::uint64_t bytes() const { return mFile.size(); }

 private:
  AtomicFile mFile;
  glm::dvec3 mOrigin{0.0};
};

// Keeps a staged soup in memory (tests, tools, small models).
class MemorySoup final : public SoupStore {
 public:
  void setOrigin(const glm::dvec3& origin) override { mOrigin = origin; }
  void add(const StagedTriangle& t) override {
    grow(t);
    triangles.push_back(t);
  }
  void finish() override {}
  glm::dvec3 origin() const { return mOrigin; }

  std::vector<StagedTriangle> triangles;

 private:
  glm::dvec3 mOrigin{0.0};
};

// Streams the records of a soup file back, validating the header first.
class SoupReader {
 public:
  explicit SoupReader(const std::filesystem::path& path);
  ~SoupReader();
  SoupReader(const SoupReader&) = delete;
  SoupReader& operator=(const SoupReader&) = delete;

  const SoupHeader& header() const { return mHeader; }
  std::uint64_t count() const { return mHeader.triangleCount; }
  glm::dvec3 origin() const { return {mHeader.origin[0], mHeader.origin[1], mHeader.origin[2]}; }
  // Reads up to `max` records into `out`; returns how many (0 at the end).
  std::size_t read(StagedTriangle* out, std::size_t max);
  // Starts over from the first record.
  void rewind();

 private:
  std::filesystem::path mPath;
  int mFd = -1;
  SoupHeader mHeader{};
  std::uint64_t mNext = 0;
};

}  // namespace fv
