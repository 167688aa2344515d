#pragma once
// One dense store per component type: components packed in an array (iteration is
// a walk over memory), with a sparse slot table from entity index to position.
// Removal swaps the last component into the hole. Not thread-safe.

#include <fv/scene/Entity.h>

#include <cstdint>
#include <vector>

namespace fv {

template <class T>
class ComponentStore {
 public:
  static constexpr std::uint32_t kNone = ~0u;

  T& add(Entity e, T value = T{}) {
    if (e.index() >= mSlot.size()) mSlot.resize(e.index() + 1, kNone);
    if (mSlot[e.index()] != kNone) {
      mData[mSlot[e.index()]] = std::move(value);
      mOwner[mSlot[e.index()]] = e;
      return mData[mSlot[e.index()]];
    }
    mSlot[e.index()] = static_cast<std::uint32_t>(mData.size());
    mData.push_back(std::move(value));
    mOwner.push_back(e);
    return mData.back();
  }
  void remove(Entity e) {
    if (!has(e)) return;
    const std::uint32_t at = mSlot[e.index()], last = static_cast<std::uint32_t>(mData.size() - 1);
    if (at != last) {
      mData[at] = std::move(mData[last]);
      mOwner[at] = mOwner[last];
      mSlot[mOwner[at].index()] = at;
    }
    mData.pop_back();
    mOwner.pop_back();
    mSlot[e.index()] = kNone;
  }
  bool has(Entity e) const {
    return e.index() < mSlot.size() && mSlot[e.index()] != kNone && mOwner[mSlot[e.index()]] == e;
  }
  T* get(Entity e) { return has(e) ? &mData[mSlot[e.index()]] : nullptr; }
  const T* get(Entity e) const { return has(e) ? &mData[mSlot[e.index()]] : nullptr; }

  std::size_t size() const { return mData.size(); }
  // Dense iteration: component i belongs to entity(i).
  T& at(std::size_t i) { return mData[i]; }
  const T& at(std::size_t i) const { return mData[i]; }
  Entity entity(std::size_t i) const { return mOwner[i]; }

 private:
  std::vector<T> mData;
  std::vector<Entity> mOwner;
  std::vector<std::uint32_t> mSlot;
};

}  // namespace fv
