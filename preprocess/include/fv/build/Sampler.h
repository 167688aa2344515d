#pragma once
// Visibility-aware sampling of one inner node (paper §4.2, Fig. 4). Viewpoints lie
// on the surface S at distance d_min = r_vox / tan(theta_max / 2) from the node box
// B; rays go from them toward B against the whole chunk. A hit inside B is a sample
// of its voxel (reflectance, viewer-facing normal, ray direction, position); a hit
// before B means the ray was occluded and is dropped, so voxels nobody outside S can
// see, and the inside of closed objects, get no samples and vanish.
//
// For speed the rays from one viewpoint form a small jittered image of B (their
// directions differ by well under a degree) and are traced 16 at a time: the
// paper's random rays, grouped by origin.

#include <fv/build/Aabb.h>
#include <fv/build/ChunkScene.h>
#include <fv/build/VoxelGrid.h>

#include <cstdint>
#include <vector>

namespace fv {

struct Sample {
  std::uint32_t voxel;   // linear cell index in the node's VoxelGrid
  float p[3];            // hit position (tree-relative)
  float o[3];            // shading normal turned toward the viewer
  float d[3];            // ray direction (unit, eye toward voxel)
  float c[3];            // reflectance, 0..1
  std::uint32_t front;   // 1 if the geometric face points to the viewer
};

struct SamplerOptions {
  std::uint32_t rays = 262144;
  double thetaMaxDeg = 0.5;
  bool occlusion = true;          // false: only geometry inside B counts (the paper's comparison)
  bool measureOcclusion = false;  // also trace occluded rays from B's entry, to count removed voxels
};

struct SamplingStats {
  std::uint64_t rays = 0, samples = 0, occluded = 0, misses = 0;
  std::vector<std::uint32_t> unoccludedVoxels;  // with measureOcclusion: cells hit ignoring occluders
};

// d_min for a grid (distance of S from B).
double minViewDistance(const VoxelGrid& grid, double thetaMaxDeg);

// `toTree` makes a staged position tree-relative (the frame of box and grid).
void sampleNode(const ChunkScene& scene, const std::vector<StagedTriangle>& triangles, const glm::dvec3& toTree,
                const Aabb& box, const VoxelGrid& grid, const SamplerOptions& options, std::uint64_t seed,
                std::vector<Sample>& out, SamplingStats& stats);

}  // namespace fv
