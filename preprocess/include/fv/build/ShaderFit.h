#pragma once
// Parametric shader compression (paper §4.2): per voxel, fit K1a (mean normal),
// K1b (PCA normal of hit positions) and K2 (six view-direction control points) to a
// random part of its samples, refit each one's albedos to what those samples show
// under the renderer's shading (fitAlbedo), measure each on the held-out rest under
// random light directions,
//   e(k) = sum_i sum_j | c_i max(n_i . l_j, 0) - Shader_k(d_i, l_j) |^2,
// and keep the one with least error (K2 only where it wins clearly: FitOptions),
// refitted on all samples. Every fit stays finite and sane on degenerate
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
  // K1 is kept unless K2's error is below this fraction of it (K2 costs 3x the bytes),
  // and unless the voxel has at least k2MinSamples samples. Both measured on screen
  // (fv-bench, the three fv-gen classes): with fewer samples the held-out third is a
  // handful, so K2's six slots win the test by chance, and those voxels showed as
  // bright specks; requiring 32 samples and a 10% win gained 0.4-2 dB at 1-4 px on
  // the scan and the isosurface, and kept the assembly's gain from K2.
  double k2Advantage = 0.9;
  std::size_t k2MinSamples = 32;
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
// Refits a shader's albedos, its normals kept, to the colours the samples show under
// the renderer's shading (fv/render/Shading.h) at the given sun directions with the
// headlight along each sample's ray: halfway from the mean reflectance to the least-
// squares albedos (ShaderFit.cpp says why halfway).
void fitAlbedo(K1Shader* k, const Sample* const* s, std::size_t n, const std::vector<glm::vec3>& lights);
void fitAlbedo(K2Shader* k, const Sample* const* s, std::size_t n, const std::vector<glm::vec3>& lights);
// Held-out error of a shader on samples (sum over samples, lights and channels).
double shaderError(int cls, const K1Shader& k1, const K2Shader& k2, const Sample* const* s, std::size_t n,
                   const std::vector<glm::vec3>& lights);

}  // namespace fv
