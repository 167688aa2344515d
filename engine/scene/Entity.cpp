#include <fv/scene/Entity.h>

#include <fv/core/Error.h>

namespace fv {

Entity EntityRegistry::create() {
  if (mGeneration.empty()) mGeneration.push_back(0);  // index 0 stays the null entity
  std::uint32_t index;
  if (!mFree.empty()) {
    index = mFree.back();
    mFree.pop_back();
  } else {
    index = static_cast<std::uint32_t>(mGeneration.size());
    if (index > Entity::kIndexMask) throw Error("too many entities");
    mGeneration.push_back(0);
  }
  ++mAlive;
  return Entity{(std::uint32_t(mGeneration[index]) << Entity::kIndexBits) | index};
}

void EntityRegistry::destroy(Entity e) {
  if (!alive(e)) return;
  mGeneration[e.index()] = static_cast<std::uint16_t>((mGeneration[e.index()] + 1) & 0x3FF);
  mFree.push_back(e.index());
  --mAlive;
}

bool EntityRegistry::alive(Entity e) const {
  return e.id != 0 && e.index() < mGeneration.size() && mGeneration[e.index()] == e.generation();
}

}  // namespace fv
