#pragma once
// The very coarse BSP of paper §4 ("Parallel out-of-core construction"): splits a
// staged soup into chunks of at most chunkTris triangles, each of which becomes one
// tree of the forest. Triangles go whole to the chunk of their centroid (trees may
// overlap a little), so exact duplicates always meet in one chunk. Two streaming
// passes: a centroid histogram on a 64^3 grid, a kd split of the grid at count
// medians, then the distribution into chunk files. RAM: the histogram and buffers.

#include <fv/build/Aabb.h>
#include <fv/stage/StagedSoup.h>

#include <cstdint>
#include <filesystem>
#include <vector>

namespace fv {

struct ChunkFile {
  std::filesystem::path path;  // a staged soup (same origin as the input soup)
  std::uint64_t triangles = 0;
};

// A single chunk is the input soup itself; otherwise chunk-K.fvs files in `dir`.
std::vector<ChunkFile> splitIntoChunks(const std::filesystem::path& soup, std::uint64_t chunkTris,
                                       const std::filesystem::path& dir);

// Loads a chunk and removes exact duplicate triangles (same vertices, normals and
// colours, in any rotation); returns how many were removed.
std::uint64_t loadChunk(const ChunkFile& chunk, std::vector<StagedTriangle>& out, glm::dvec3* origin);

}  // namespace fv
