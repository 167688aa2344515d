#pragma once
// Draws one MeshModel with GL exactly as the engine draws leaf triangles (same
// shading, reversed-Z projection, camera-relative transform, two-sided unless asked), so the
// peers of fv-bench differ from farvoxels only in what they draw.

#include "MeshModel.h"

#include <fv/render/GlProgram.h>
#include <fv/render/RenderTarget.h>
#include <fv/render/Shading.h>
#include <fv/render/View.h>

namespace fv {

class GlMeshRenderer {
 public:
  // Needs a current GL 4.5 context; uploads the mesh.
  explicit GlMeshRenderer(const MeshModel& mesh);
  ~GlMeshRenderer();
  GlMeshRenderer(const GlMeshRenderer&) = delete;
  GlMeshRenderer& operator=(const GlMeshRenderer&) = delete;

  // Clears `target`, draws, waits for the GPU; returns the milliseconds it took.
  // `cullBackFaces` as RendererOptions::cullBackFaces.
  double draw(const View& view, RenderTarget& target, const Lighting& lighting = {}, bool cullBackFaces = false);

 private:
  GlProgram mProgram;
  GLuint mVao = 0, mBuffers[4] = {0, 0, 0, 0};
  glm::dvec3 mOrigin{0.0};
  std::size_t mIndexCount = 0;
  double mRadius = 1.0;
};

}  // namespace fv
