#pragma once
// An inner node's payload: voxel grid, visibility-aware samples, one fitted shader
// per non-empty voxel, voxels grouped by class and in Morton order within a class.

#include <fv/build/ChunkScene.h>
#include <fv/build/Sampler.h>
#include <fv/build/ShaderFit.h>
#include <fv/format/PayloadCodec.h>

#include <cstdint>
#include <vector>

namespace fv {

struct InnerOptions {
  glm::dvec3 toTree{0.0};  // makes a staged position tree-relative
  std::uint32_t voxels = 16384;
  SamplerOptions sampler;
  FitOptions fit;
};

struct InnerResult {
  InnerData data;
  double voxelSize = 0.0;
  std::uint64_t rays = 0, samples = 0, occluded = 0;
  std::uint64_t voxelsRemoved = 0;   // non-empty without occlusion, empty with (measureOcclusion)
  double samplingSeconds = 0.0, fittingSeconds = 0.0;
};

// `box` is the node's tight box (tree-relative); voxel positions are quantized in
// `recordBox`, the box stored in the node record.
InnerResult buildInner(const ChunkScene& scene, const std::vector<StagedTriangle>& triangles, const Aabb& box,
                       const Aabb& recordBox, const InnerOptions& options, std::uint64_t seed);

// The inverse of the position quantization, for tests and the CPU renderer.
glm::dvec3 dequantizeVoxel(const std::uint16_t q[3], const Aabb& recordBox);

}  // namespace fv
