#include "GlMeshRenderer.h"

#include <fv/core/ProcessStats.h>
#include <fv/render/ForestRenderer.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>

namespace fv {

GlMeshRenderer::GlMeshRenderer(const MeshModel& mesh) : mOrigin(mesh.origin), mIndexCount(mesh.indices.size()) {
  mProgram = GlProgram("mesh", {{GL_VERTEX_SHADER, {"common.glsl", "mesh.vert"}}, {GL_FRAGMENT_SHADER, {"common.glsl", "leaf.frag"}}});
  glCreateBuffers(4, mBuffers);
  auto store = [](GLuint b, const auto& v) {
    glNamedBufferStorage(b, static_cast<GLsizeiptr>(std::max<std::size_t>(4, v.size() * sizeof(v[0]))), v.empty() ? nullptr : v.data(), 0);
  };
  store(mBuffers[0], mesh.positions);
  store(mBuffers[1], mesh.normals);
  store(mBuffers[2], mesh.colors);
  store(mBuffers[3], mesh.indices);
  glCreateVertexArrays(1, &mVao);
  glVertexArrayAttribFormat(mVao, 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribFormat(mVao, 1, 2, GL_SHORT, GL_TRUE, 0);
  glVertexArrayAttribFormat(mVao, 2, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0);
  const GLsizei strides[3] = {12, 4, 4};
  for (GLuint a = 0; a < 3; ++a) {
    glEnableVertexArrayAttrib(mVao, a);
    glVertexArrayAttribBinding(mVao, a, a);
    glVertexArrayVertexBuffer(mVao, a, mBuffers[a], 0, strides[a]);
  }
  glVertexArrayElementBuffer(mVao, mBuffers[3]);
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  if (!mesh.positions.empty()) mRadius = std::max(1e-9, 0.5 * double(glm::length(hi - lo)));
}

GlMeshRenderer::~GlMeshRenderer() {
  glDeleteVertexArrays(1, &mVao);
  glDeleteBuffers(4, mBuffers);
}

double GlMeshRenderer::draw(const View& view, RenderTarget& target, const Lighting& l, bool cullBackFaces) {
  const double t0 = wallSeconds();
  target.bind();
  glViewport(0, 0, target.width(), target.height());
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  glCullFace(GL_BACK);
  if (cullBackFaces) glEnable(GL_CULL_FACE);
  else glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glClearColor(l.background.r, l.background.g, l.background.b, 1.0f);
  glClearDepth(0.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  // Camera-relative in double, as the engine does (ForestRenderer::treeFrame).
  const glm::dmat4 rotation = view.viewMatrix(false);
  const glm::dmat4 local = glm::translate(glm::dmat4(1.0), mOrigin - view.eye);
  const glm::dmat4 mvp = reversedZProjection(view.fovYDeg, view.aspect(), std::max(mRadius * 1e-6, 1e-9)) * rotation * local;
  mProgram.use();
  mProgram.set("uMvp", glm::mat4(mvp));
  mProgram.set("uEyeLocal", glm::vec3(view.eye - mOrigin));
  mProgram.set("uSunLocal", l.sunDirection);
  mProgram.set("uLight", glm::vec3(l.ambient, l.sun, l.headlight));
  mProgram.set("uClassColors", 0);
  glBindVertexArray(mVao);
  if (mIndexCount) glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mIndexCount), GL_UNSIGNED_INT, nullptr);
  glDisable(GL_CULL_FACE);
  target.resolve();
  glFinish();
  return (wallSeconds() - t0) * 1000.0;
}

}  // namespace fv
