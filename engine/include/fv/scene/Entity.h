#pragma once
// Entities are generational ids (Filament's utils::Entity, without its global
// manager: each Scene owns its registry). 0 is the null entity. The low 22 bits
// index a slot, the high 10 bits count how often the slot was reused, so a stale id
// of a destroyed entity never aliases a new one (until 1024 reuses of one slot).

#include <cstdint>
#include <vector>

namespace fv {

struct Entity {
  std::uint32_t id = 0;
  static constexpr std::uint32_t kIndexBits = 22;
  static constexpr std::uint32_t kIndexMask = (1u << kIndexBits) - 1;
  std::uint32_t index() const { return id & kIndexMask; }
  std::uint32_t generation() const { return id >> kIndexBits; }
  explicit operator bool() const { return id != 0; }
  bool operator==(const Entity& o) const { return id == o.id; }
  bool operator!=(const Entity& o) const { return id != o.id; }
};

// Not thread-safe: a scene is edited from one thread.
class EntityRegistry {
 public:
  Entity create();
  void destroy(Entity e);
  bool alive(Entity e) const;
  std::size_t count() const { return mAlive; }

 private:
  std::vector<std::uint16_t> mGeneration;  // per slot; slot 0 is never used (null)
  std::vector<std::uint32_t> mFree;
  std::size_t mAlive = 0;
};

}  // namespace fv
