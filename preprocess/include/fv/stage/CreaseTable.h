#pragma once
// Crease normals (CreaseNormals.h) for a mesh read by vertex index, held compactly,
// since a scan may have hundreds of millions of vertices: a vertex's slot holds one
// group (16 bytes, where all four took 64), and a vertex where the surface creases
// moves to four groups in a pool (16 + 64 bytes). Both tables grow as a reader learns
// of vertices and spill to a temporary file as MappedArray does.
//
// A reader adds every face (its first pass), calls finish(), and then asks for each
// corner's normal (its second). finish() turns each slot of one group into its
// normalized sum and encoded normal, so that the second pass, which asks three times
// a triangle, decodes and encodes nothing there (half of a 10M-triangle PLY's
// staging time before).

#include <fv/stage/CreaseNormals.h>
#include <fv/stage/GrowingTable.h>

#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>

namespace fv {

class CreaseTable {
 public:
  CreaseTable(const std::filesystem::path& tempDir, std::uint64_t spillBytes)
      : mSlots(tempDir, spillBytes), mPool(tempDir, spillBytes) {}

  // Room for vertices [0, count); new ones have no faces. Never shrinks.
  void resize(std::uint64_t count) {
    if (count > mSlots.size()) mSlots.resize(count);
  }
  std::uint64_t size() const { return mSlots.size(); }
  // Whether a face has been added at vertex `v` (< size()).
  bool used(std::uint64_t v) const { return mSlots[v].sum != glm::vec3(0.0f); }
  // Adds a face at vertex `v` (< size()), before finish(); `area` is its normal
  // times its weight there, `unit` normalize(area). A non-finite or zero one is not
  // added.
  void add(std::uint64_t v, const glm::vec3& area, const glm::vec3& unit);
  void add(std::uint64_t v, const glm::vec3& area);
  // Ends the adding (a pass over the table).
  void finish();
  // Vertex `v`'s normal for a face (octahedral), after finish(): its group's, or the
  // face's own.
  std::uint32_t normal(std::uint64_t v, const glm::vec3& area, const glm::vec3& unit) const;
  std::uint32_t normal(std::uint64_t v, const glm::vec3& area) const;

  void trim() {
    mSlots.trim();
    mPool.trim();
  }
  // Vertices that crease (more than one group), and the bytes both tables reserve.
  std::uint64_t creased() const { return mPool.size() / kNormalGroups; }
  std::uint64_t bytes() const { return mSlots.bytes() + mPool.bytes(); }

 private:
  // One group (finished: its normalized sum and encoded normal), or a marker and the
  // vertex's block in mPool.
  GrowingTable<NormalGroup> mSlots;
  GrowingTable<NormalGroup> mPool;  // kNormalGroups a creased vertex
  bool mFinished = false;
};

}  // namespace fv
