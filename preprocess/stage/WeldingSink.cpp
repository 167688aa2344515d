#include <fv/stage/WeldingSink.h>

#include <fv/core/Error.h>
#include <fv/format/Color.h>
#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace fv {
namespace {

constexpr std::size_t kFirstSlots = 1u << 10;  // 16 KB: a small file costs little

std::uint32_t keyOf(float v) {
  v += 0.0f;  // -0 as 0
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

std::uint64_t hashOf(const std::uint32_t k[3]) {
  std::uint64_t h = k[0] * 0x9E3779B97F4A7C15ull ^ k[1] * 0xC2B2AE3D27D4EB4Full ^ k[2] * 0x165667B19E3779F9ull;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  return h ^ (h >> 29);
}

bool finite(const float p[3]) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// The face's normal times twice its area, from the staged positions (in double: a
// sliver's direction survives); zero when it has none a normal can be made of.
glm::vec3 areaOf(const StageVertex& a, const StageVertex& b, const StageVertex& c) {
  if (!finite(a.p) || !finite(b.p) || !finite(c.p)) return glm::vec3(0.0f);
  const glm::dvec3 pa(a.p[0], a.p[1], a.p[2]);
  const glm::dvec3 e1 = glm::dvec3(b.p[0], b.p[1], b.p[2]) - pa, e2 = glm::dvec3(c.p[0], c.p[1], c.p[2]) - pa;
  const glm::vec3 area(glm::cross(e1, e2));
  const float len2 = glm::dot(area, area);
  return std::isfinite(len2) && len2 > 0.0f ? area : glm::vec3(0.0f);
}

// Whether a group's colour (0: none) is near enough a corner's to be taken for it.
bool nearColour(std::uint32_t group, std::uint32_t corner) {
  if (group == 0) return false;
  for (int c = 0; c < 4; ++c)
    if (std::abs(int(rgbaChannel(group, c)) - int(rgbaChannel(corner, c))) > kColourWeld) return false;
  return true;
}

}  // namespace

WeldingSink::WeldingSink(TriangleSink& out) : mOut(out), mSlots(kFirstSlots, Slot{{0, 0, 0}, kEmpty}) {}

std::uint64_t WeldingSink::bytes() const {
  return mSlots.size() * sizeof(Slot) + mChunks.size() * ((sizeof(NormalGroup) + sizeof(std::uint32_t)) << kChunkBits);
}

WeldingSink::Slot* WeldingSink::find(const float p[3], bool insert) {
  const std::uint32_t key[3] = {keyOf(p[0]), keyOf(p[1]), keyOf(p[2])};
  const std::size_t mask = mSlots.size() - 1;
  for (std::size_t i = hashOf(key) & mask;; i = (i + 1) & mask) {
    Slot& s = mSlots[i];
    if (s.groups == kEmpty) {
      if (!insert) return nullptr;
      std::memcpy(s.key, key, sizeof key);
      s.groups = allocate(1);
      ++mPositions;
      return &s;
    }
    if (std::memcmp(s.key, key, sizeof key) == 0) return &s;
  }
}

// Twice the slots, when 70% are taken: linear probing stays short.
void WeldingSink::grow() {
  std::vector<Slot> old(mSlots.size() * 2, Slot{{0, 0, 0}, kEmpty});
  old.swap(mSlots);
  const std::size_t mask = mSlots.size() - 1;
  for (const Slot& s : old) {
    if (s.groups == kEmpty) continue;
    std::size_t i = hashOf(s.key) & mask;
    while (mSlots[i].groups != kEmpty) i = (i + 1) & mask;
    mSlots[i] = s;
  }
}

// `count` (1 or 4) consecutive zeroed groups, within one chunk.
std::uint32_t WeldingSink::allocate(int count) {
  constexpr std::uint64_t chunk = 1ull << kChunkBits;
  if (mGroupsUsed % chunk + count > chunk) mGroupsUsed += chunk - mGroupsUsed % chunk;
  if (mGroupsUsed + count >= kWide) throw Error("too many distinct vertex positions to weld (2^31 normal groups)");
  if (mGroupsUsed + count > mChunks.size() * chunk) {
    mChunks.push_back(std::make_unique<NormalGroup[]>(chunk));
    mColours.push_back(std::make_unique<std::uint32_t[]>(chunk));  // zeros: no colour yet
  }
  const auto at = static_cast<std::uint32_t>(mGroupsUsed);
  mGroupsUsed += count;
  return at;
}

void WeldingSink::gather(const float p[3], const glm::vec3& area, std::uint32_t rgba) {
  if ((mPositions + 1) * 10 > mSlots.size() * 7) grow();
  Slot* s = find(p, true);
  const glm::vec3 unit = glm::normalize(area);
  if (!(s->groups & kWide) && !addToGroups(group(s->groups), 1, area, unit)) {
    // A crease here: the vertex's group moves to four (the one left behind is not reused).
    const std::uint32_t wide = allocate(kNormalGroups);
    *group(wide) = *group(s->groups);
    colour(wide) = colour(s->groups);
    s->groups = wide | kWide;
  }
  const std::uint32_t first = s->groups & ~kWide;
  const int count = s->groups & kWide ? kNormalGroups : 1;
  if (count == kNormalGroups) addToGroups(group(first), kNormalGroups, area, unit);
  // The group it joined or began (the one it gets in the second pass) takes the
  // colour of the first face to come.
  if (const int i = groupOf(group(first), count, unit); i >= 0 && colour(first + i) == 0) colour(first + i) = rgba;
}

void WeldingSink::addTriangle(const StageVertex& a, const StageVertex& b, const StageVertex& c) {
  const glm::vec3 area = areaOf(a, b, c);
  const StageVertex* v[3] = {&a, &b, &c};
  if (!mSecondPass) {
    if (area == glm::vec3(0.0f)) return;
    // Weighted by the face's angle at the corner, not its area (Thürmer and
    // Wüthrich): a quad strip split into triangles one way weighs one side of each
    // vertex twice by area, which tilts a cylinder's normals by a third of a facet.
    const glm::vec3 unit = glm::normalize(area);
    for (int k = 0; k < 3; ++k) {
      if (v[k]->normal != kNoNormal) continue;  // the file's own: kept, and not counted
      const glm::vec3 p(v[k]->p[0], v[k]->p[1], v[k]->p[2]);
      const glm::vec3 e1 = glm::vec3(v[(k + 1) % 3]->p[0], v[(k + 1) % 3]->p[1], v[(k + 1) % 3]->p[2]) - p;
      const glm::vec3 e2 = glm::vec3(v[(k + 2) % 3]->p[0], v[(k + 2) % 3]->p[1], v[(k + 2) % 3]->p[2]) - p;
      const float angle = std::atan2(glm::length(glm::cross(e1, e2)), glm::dot(e1, e2));
      // A corner of no angle in float (a sliver's sharpest) still counts, a little.
      gather(v[k]->p, unit * std::max(angle, 1e-6f), v[k]->rgba);
    }
    return;
  }
  StageVertex out[3] = {a, b, c};
  if (area != glm::vec3(0.0f)) {
    const glm::vec3 unit = glm::normalize(area);
    for (StageVertex& corner : out)
      if (corner.normal == kNoNormal)
        if (const Slot* s = find(corner.p, false)) {
          const std::uint32_t first = s->groups & ~kWide;
          const int count = s->groups & kWide ? kNormalGroups : 1;
          const int i = groupOf(group(first), count, unit);
          corner.normal = groupNormalAt(group(first), i, area, unit);
          if (i >= 0 && nearColour(colour(first + i), corner.rgba)) corner.rgba = colour(first + i);
        }
  }
  mOut.addTriangle(out[0], out[1], out[2]);
}

}  // namespace fv
