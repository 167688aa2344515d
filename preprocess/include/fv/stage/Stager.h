#pragma once
// Turns reader output into a staged soup: drops NaN/Inf and zero-area triangles and
// counts them by reason, fills missing normals with the face normal, keeps bounds.

#include <fv/stage/StagedSoup.h>
#include <fv/stage/TriangleSink.h>

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

namespace fv {

struct StageCounts {
  std::uint64_t vertices = 0;  // vertices of the input meshes
  std::uint64_t read = 0;  // triangles after triangulation, plus faces rejected outright
  std::uint64_t kept = 0;
  std::array<std::uint64_t, static_cast<int>(DropReason::Count)> dropped{};

  std::uint64_t droppedTotal() const;
  void add(const StageCounts& o);
};

// Zero-area test shared by staging and its tests. A triangle is collinear when twice
// its area is within what rounding its float coordinates can produce: moving each
// vertex by half an ulp of its largest coordinate M changes twice the area by up to
// about 1.7 L ulp(M) <= 3.5 eps M L for longest edge L; we drop below
// kRoundingAreaFactor * eps * M * L (and below 1e-10 L^2 at the origin). Slivers of
// aspect 1e4 at a few thousand ulps of width pass.
inline constexpr double kRoundingAreaFactor = 4.0;
DropReason classifyTriangle(const float a[3], const float b[3], const float c[3], bool* keep);

class Stager final : public TriangleSink {
 public:
  // Staged triangles go to `store` (a SoupWriter commits at finish()).
  explicit Stager(SoupStore& store);

  void beginInput(const std::string& name, const std::string& format);
  void endInput();

  void anchor(const glm::dvec3& p) override;
  glm::dvec3 origin() const override { return mOrigin; }
  void addTriangle(const StageVertex& a, const StageVertex& b, const StageVertex& c) override;
  void addRejectedFace(DropReason reason) override;
  void addInputVertices(std::uint64_t count) override;
  void warn(const std::string& message) override;
  std::uint64_t vertexCount() const { return mTotals.vertices; }
  // What the readers warned of, in order, each once: the first kMaxWarnings, then
  // a line saying how many more.
  static constexpr std::size_t kMaxWarnings = 20;
  std::vector<std::string> warnings() const;

  // Finishes the store (commits a soup file).
  void finish();

  const StageCounts& totals() const { return mTotals; }
  // {"inputs": [...], "triangles_read", "triangles_kept", "dropped": {...}, "bounds", "origin",
  //  "warnings": [...]}
  nlohmann::json summaryJson() const;
  glm::dvec3 boundsMin() const;
  glm::dvec3 boundsMax() const;

 private:
  struct Input {
    std::string name, format;
    StageCounts counts;
  };
  SoupStore& mStore;
  bool mAnchored = false;
  glm::dvec3 mOrigin{0.0};
  std::vector<Input> mInputs;
  StageCounts mTotals;
  std::vector<std::string> mWarnings;
  std::unordered_set<std::string> mWarned;
};

}  // namespace fv
