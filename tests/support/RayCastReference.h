#pragma once
// Ground truth for image error: Embree ray casting of the original triangles, with
// the renderer's shading model (fv/render/Shading.h), supersampled on a regular
// s x s grid per pixel and box-filtered. Independent of everything the engine does:
// no BSP, no voxels, no quantization, no GL.

#include <fv/image/Image.h>
#include <fv/render/Shading.h>
#include <fv/render/View.h>
#include <fv/stage/StagedSoup.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace fv {

class RayCastReference {
 public:
  // Keeps its own copy of positions; `soup` must outlive the object (normals, colours).
  RayCastReference(const std::vector<StagedTriangle>& soup, const glm::dvec3& origin, int threads = 0);
  ~RayCastReference();
  RayCastReference(const RayCastReference&) = delete;
  RayCastReference& operator=(const RayCastReference&) = delete;

  // Which triangles a view shows: `seen[i]` is 1 where a sample hit triangle i (the
  // soup's order); `coveredSamples` counts the samples that hit any.
  struct Visible {
    std::vector<std::uint8_t> seen;
    std::uint64_t coveredSamples = 0;
    std::uint64_t triangles() const;  // how many were seen
  };

  // `supersample` rays per pixel side (4: the 4x4 reference; 1: one ray per pixel).
  // With `visible`, also what the samples hit.
  Image render(const View& view, const Lighting& lighting, int supersample, Visible* visible = nullptr) const;
  // Rays per second of the last render (primary rays only).
  double lastRaysPerSecond() const { return mLastRate; }

 private:
  struct Impl;
  std::unique_ptr<Impl> mImpl;
  mutable double mLastRate = 0.0;
};

}  // namespace fv
