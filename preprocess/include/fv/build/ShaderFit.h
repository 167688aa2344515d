#pragma once
// Parametric shader compression (paper §4.2): per voxel, fit K1a (mean normal),
// K1b (PCA normal of hit positions) and K2 (six view-direction control points) to a
// random part of its samples, measure each on the held-out rest under random light
// directions,
//   e(k) = sum_i sum_j | c_i max(n_i . l_j, 0) - Shader_k(d_i, l_j) |^2,
// and keep the one with least error. Every fit stays finite and sane on degenerate
// sample sets: one sample, opposite normals, collinear or coplanar hits, everything
// seen from one direction.

#include <fv/build/Sampler.h>
#include <fv/format/VoxelShader.h>

#include <glm/vec3.hpp>

#include <cstdint>
#include <vector>

namespace fv {

struct VoxelFit {
  int cls = 0;           // 0 K1a, 1 K1b, 2 K2 (fv::PrimClass)
  K1Shader k1;           // for K1a / K1b
  K2Shader k2;           // for K2
  glm::dvec3 position;   // centroid of the hits
  double error[3] = {0, 0, 0};  // held-out error of each class, per sample and light
};

struct FitOptions {
  int lights = 6;
  // K1 is kept unless K2's error is below this fraction of it (K2 costs 3x the bytes).
  double k2Advantage = 0.98;
};

// Random light directions for one node (unit vectors), deterministic in `seed`.
std::vector<glm::vec3> fitLights(int count, std::uint64_t seed);

// Fits one voxel from `n` samples (n >= 1).
VoxelFit fitVoxel(const Sample* samples, std::size_t n, const std::vector<glm::vec3>& lights,
                  const FitOptions& options, std::uint64_t seed);

// The individual fits, for tests.
K1Shader fitK1a(const Sample* const* s, std::size_t n);
K1Shader fitK1b(const Sample* const* s, std::size_t n, const glm::vec3& fallbackNormal);
K2Shader fitK2(const Sample* const* s, std::size_t n);
// Held-out error of a shader on samples (sum over samples, lights and channels).
double shaderError(int cls, const K1Shader& k1, const K2Shader& k2, const Sample* const* s, std::size_t n,
                   const std::vector<glm::vec3>& lights);

}  // namespace fv
