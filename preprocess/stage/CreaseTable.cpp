#include <fv/stage/CreaseTable.h>

#include <fv/core/Error.h>
#include <fv/format/Octahedral.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>

namespace fv {
namespace {

// A slot whose vertex creases holds a NaN sum, which no group's can be (its faces'
// weighted normals are finite, and finite additions give infinities at worst), and
// its block's index in place of the seed.
bool creases(const NormalGroup& slot) { return std::isnan(slot.sum.x); }

std::uint64_t blockStart(const NormalGroup& slot) { return std::uint64_t{slot.seed} * kNormalGroups; }

}  // namespace

void CreaseTable::add(std::uint64_t v, const glm::vec3& area) {
  if (std::isfinite(area.x + area.y + area.z) && area != glm::vec3(0.0f)) add(v, area, glm::normalize(area));
}

void CreaseTable::add(std::uint64_t v, const glm::vec3& area, const glm::vec3& unit) {
  if (mFinished) throw Error("internal: a face added to a finished crease table");
  if (!std::isfinite(area.x + area.y + area.z) || area == glm::vec3(0.0f)) return;
  NormalGroup& slot = mSlots[v];
  if (creases(slot)) {
    addToGroups(&mPool[blockStart(slot)], kNormalGroups, area, unit);
    return;
  }
  if (addToGroups(&slot, 1, area, unit)) return;
  // The face wants a group of its own: the vertex moves to a block of four.
  const std::uint64_t at = mPool.size();
  if (at / kNormalGroups >= std::numeric_limits<std::uint32_t>::max())
    throw Error("too many creased vertices for the normal table (2^32)");
  mPool.resize(at + kNormalGroups);
  mPool[at] = slot;
  slot.sum = glm::vec3(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  slot.seed = static_cast<std::uint32_t>(at / kNormalGroups);
  addToGroups(&mPool[at], kNormalGroups, area, unit);
}

void CreaseTable::finish() {
  if (mFinished) return;
  mFinished = true;
  for (std::uint64_t v = 0; v < mSlots.size(); ++v) {
    NormalGroup& slot = mSlots[v];
    if (creases(slot) || slot.sum == glm::vec3(0.0f)) continue;
    slot.seed = octEncode(slot.sum);
    const glm::vec3 unit = glm::normalize(slot.sum);
    // A sum grown to infinity (coordinates near float's limit) has no direction; its
    // encoding is +z, and a NaN here would read as the crease marker.
    slot.sum = std::isfinite(unit.x + unit.y + unit.z) ? unit : octDecode(slot.seed);
    if ((v & ((1u << 22) - 1)) == 0) mSlots.trim();
  }
}

std::uint32_t CreaseTable::normal(std::uint64_t v, const glm::vec3& area) const {
  return normal(v, area, glm::normalize(area));
}

std::uint32_t CreaseTable::normal(std::uint64_t v, const glm::vec3& area, const glm::vec3& unit) const {
  if (!mFinished) throw Error("internal: a normal asked of an unfinished crease table");
  const NormalGroup& slot = mSlots[v];
  if (creases(slot)) return groupNormal(&mPool[blockStart(slot)], kNormalGroups, area, unit);
  return oneGroupNormal(slot.sum, slot.seed, area, unit);
}

}  // namespace fv
