#include <fv/render/ForestRenderer.h>

#include <fv/core/Error.h>
#include <fv/core/ProcessStats.h>
#include <fv/render/ClusterRuns.h>
#include <fv/render/SplatRasterizer.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstring>

namespace fv {

glm::dmat4 reversedZProjection(double fovYDeg, double aspect, double n) {
  const double f = 1.0 / std::tan(fovYDeg * 0.5 * 3.14159265358979323846 / 180.0);
  glm::dmat4 p(0.0);
  p[0][0] = f / aspect;
  p[1][1] = f;
  p[2][3] = -1.0;
  p[3][2] = n;
  return p;
}

namespace {

// Attributes 0..count-1, each read from the binding of the same number.
void enableAttribs(GLuint vao, GLuint count) {
  for (GLuint a = 0; a < count; ++a) {
    glEnableVertexArrayAttrib(vao, a);
    glVertexArrayAttribBinding(vao, a, a);
  }
}


// Unit cube corners and its 12 triangles, then its 12 edges.
const float kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
const std::uint8_t kCubeTris[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                    2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
const std::uint8_t kCubeEdges[24] = {0, 1, 2, 3, 4, 5, 6, 7, 0, 2, 1, 3, 4, 6, 5, 7, 0, 4, 1, 5, 2, 6, 3, 7};

}  // namespace

ForestRenderer::ForestRenderer(NodeStore& store, const RendererOptions& options) : mStore(store), mOptions(options) {
  mArena = std::make_unique<GpuArena>(options.gpuBudgetBytes, options.pageContext);
  mGpu = std::make_unique<LruCache<GpuNode>>(options.gpuBudgetBytes);
  mK1 = GlProgram("k1", {{GL_VERTEX_SHADER, {"common.glsl", "voxel_eval.glsl", "splat_common.glsl", "k1.vert"}},
                         {GL_FRAGMENT_SHADER, {"common.glsl", "splat.frag"}}});
  mK2 = GlProgram("k2", {{GL_VERTEX_SHADER, {"common.glsl", "voxel_eval.glsl", "splat_common.glsl", "k2.vert"}},
                         {GL_FRAGMENT_SHADER, {"common.glsl", "splat.frag"}}});
  mLeaf = GlProgram("leaf", {{GL_VERTEX_SHADER, {"common.glsl", "leaf.vert"}}, {GL_FRAGMENT_SHADER, {"common.glsl", "leaf.frag"}}});
  mBox = GlProgram("box", {{GL_VERTEX_SHADER, {"common.glsl", "box.vert"}}, {GL_FRAGMENT_SHADER, {"common.glsl", "box.frag"}}});

  // Attribute formats are fixed per class; per node only the buffer offsets change.
  glCreateVertexArrays(1, &mVaoK1);
  glVertexArrayAttribFormat(mVaoK1, 0, 3, GL_UNSIGNED_SHORT, GL_TRUE, 0);
  glVertexArrayAttribFormat(mVaoK1, 1, 2, GL_SHORT, GL_TRUE, 0);
  glVertexArrayAttribFormat(mVaoK1, 2, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0);
  glVertexArrayAttribFormat(mVaoK1, 3, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0);
  enableAttribs(mVaoK1, 4);
  glCreateVertexArrays(1, &mVaoK2);
  glVertexArrayAttribFormat(mVaoK2, 0, 3, GL_UNSIGNED_SHORT, GL_TRUE, 0);
  for (GLuint k = 0; k < 6; ++k) {
    glVertexArrayAttribFormat(mVaoK2, 1 + k, 2, GL_SHORT, GL_TRUE, 0);
    glVertexArrayAttribFormat(mVaoK2, 7 + k, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0);
  }
  enableAttribs(mVaoK2, 13);
  glCreateVertexArrays(1, &mVaoLeaf);
  glVertexArrayAttribIFormat(mVaoLeaf, 0, 2, GL_UNSIGNED_INT, 0);
  glVertexArrayAttribFormat(mVaoLeaf, 1, 2, GL_SHORT, GL_TRUE, 0);
  glVertexArrayAttribFormat(mVaoLeaf, 2, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0);
  enableAttribs(mVaoLeaf, 3);
  // The box: 8 corners, then 36 triangle indices and 24 edge indices.
  glCreateBuffers(1, &mBoxBuffer);
  std::vector<std::uint8_t> boxData(sizeof kCube + sizeof kCubeTris + sizeof kCubeEdges);
  std::memcpy(boxData.data(), kCube, sizeof kCube);
  std::memcpy(boxData.data() + sizeof kCube, kCubeTris, sizeof kCubeTris);
  std::memcpy(boxData.data() + sizeof kCube + sizeof kCubeTris, kCubeEdges, sizeof kCubeEdges);
  glNamedBufferStorage(mBoxBuffer, static_cast<GLsizeiptr>(boxData.size()), boxData.data(), 0);
  glCreateVertexArrays(1, &mVaoBox);
  glVertexArrayAttribFormat(mVaoBox, 0, 3, GL_FLOAT, GL_FALSE, 0);
  glEnableVertexArrayAttrib(mVaoBox, 0);
  glVertexArrayAttribBinding(mVaoBox, 0, 0);
  glVertexArrayVertexBuffer(mVaoBox, 0, mBoxBuffer, 0, 12);
  glVertexArrayElementBuffer(mVaoBox, mBoxBuffer);

  mSplats = std::make_unique<SplatRasterizer>();
}

ForestRenderer::~ForestRenderer() {
  mSplats.reset();
  mGpu->clear();
  if (!mFreeQueries.empty()) glDeleteQueries(static_cast<GLsizei>(mFreeQueries.size()), mFreeQueries.data());
  GLuint vaos[4] = {mVaoK1, mVaoK2, mVaoLeaf, mVaoBox};
  glDeleteVertexArrays(4, vaos);
  glDeleteBuffers(1, &mBoxBuffer);
}

std::uint64_t ForestRenderer::gpuAllocatedBytes() const { return mArena->allocatedBytes(); }

void ForestRenderer::beginFrame(RenderTarget& target, const FrameCamera& camera, const std::vector<RenderInstance>& instances,
                                double nearPlane) {
  mTarget = &target;
  mCamera = camera;
  ++mFrameNumber;
  mClusterDraws.clear();
  if (mFrameNumber % 64 == 0)  // nodes not drawn for a while: their test is stale anyway
    std::erase_if(mClusterStates, [&](const auto& e) { return e.second.frame + 2 < mFrameNumber; });
  mInstances = &instances;
  mLastTreeFrames.swap(mTreeFrames);
  mTreeFrames.clear();
  mBoxesToShow.clear();
  mFrame = RendererFrameStats{};
  mUploadLeft = mOptions.uploadBytesPerFrame;
  mFlushedWork = mDrawnWork;  // the last frame ended with glFinish
  // Against what the arena was asked for, not its capacity: that is rounded down to
  // whole page sizes, or capped where the GL refused a page, and a budget above it
  // would make a new arena (and an empty GPU cache) every frame.
  // A budget lowered to under half of what the arena's pages hold makes a smaller one
  // too: evicting alone keeps every page (on llvmpipe, process memory).
  const bool grow = mOptions.gpuBudgetBytes > mArena->requestedBytes();
  const bool shrink = mArena->allocatedBytes() > 2 * mOptions.gpuBudgetBytes;
  if (grow || shrink) {
    // A new arena of the budget's size: the GPU cache starts afresh.
    mGpu->clear();
    mArena.reset();
    try {
      mArena = std::make_unique<GpuArena>(mOptions.gpuBudgetBytes, mOptions.pageContext);
    } catch (...) {
      mArena = std::make_unique<GpuArena>(mOptions.gpuBudgetBytes);  // never left without one
      throw;
    }
  }
  mGpu->setBudget(std::min(mOptions.gpuBudgetBytes, mArena->capacity()));
  mGpu->beginFrame();
  mGpu->takeStats();
  mProjection = reversedZProjection(camera.view.fovYDeg, camera.view.aspect(), nearPlane);
  mNearPlane = nearPlane;

  target.bind();
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDisable(GL_CULL_FACE);  // two-sided: thin sheets are seen from both sides (but drawLeaf)
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);  // what drawLeaf and queryBox flip for mirrored instances
  glDisable(GL_BLEND);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glEnable(GL_PRIMITIVE_RESTART_FIXED_INDEX);
  const glm::vec3 bg = mOptions.lighting.background;
  glClearColor(bg.r, bg.g, bg.b, 1.0f);
  glClearDepth(0.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const Lighting& l = mOptions.lighting;
  // What is the same for every draw of the frame is set once here, not per node.
  const glm::vec3 light(l.ambient, l.sun, l.headlight);
  const int classes = mOptions.classColors ? 1 : 0;
  for (auto [p, tint] : {std::pair<GlProgram*, glm::vec3>{&mLeaf, kClassTintTriangles}, {&mK1, kClassTintK1}, {&mK2, kClassTintK2}}) {
    p->set("uLight", light);
    p->set("uClassColors", classes);
    p->set("uClassTint", tint);
  }
  mK1.set("uSplatScale", mOptions.splatScale);
  mK2.set("uSplatScale", mOptions.splatScale);
  mSplats->beginFrame(target, nearPlane, mOptions.splatScale, light, mOptions.classColors, mOptions.fillHoles,
                     mOptions.splatVoxelsPerInvocation);
}

RendererFrameStats ForestRenderer::endFrame() {
  flush();
  cullClusters();
  if (mOptions.showBoxes && !mBoxesToShow.empty()) {
    mBox.use();
    glBindVertexArray(mVaoBox);
    glDepthMask(GL_FALSE);
    for (const auto& [instance, item] : mBoxesToShow) {
      const RenderInstance& inst = (*mInstances)[instance];
      const NodeRecord& r = inst.forest->trees()[item.tree].nodes[item.node];
      const TreeFrame& f = treeFrame(instance, inst, item.tree);
      mBox.set("uMvp", f.mvp);
      mBox.set("uBoxLo", glm::vec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]));
      mBox.set("uBoxExt", glm::vec3(r.boundsMax[0] - r.boundsMin[0], r.boundsMax[1] - r.boundsMin[1], r.boundsMax[2] - r.boundsMin[2]));
      const bool leaf = r.flags & kNodeLeaf;
      mBox.set("uColor", leaf ? glm::vec4(0.3f, 0.9f, 0.4f, 1.0f) : glm::vec4(0.3f, 0.6f, 1.0f, 1.0f));
      glDrawElements(GL_LINES, 24, GL_UNSIGNED_BYTE, reinterpret_cast<const void*>(sizeof kCube + sizeof kCubeTris));
    }
    glDepthMask(GL_TRUE);
  }
  mFrame.gpu = mGpu->takeStats();
  return mFrame;
}

std::uint32_t ForestRenderer::instanceIndex(const RenderInstance& inst) const {
  return static_cast<std::uint32_t>(&inst - mInstances->data());
}

const ForestRenderer::TreeFrame& ForestRenderer::treeFrame(std::uint32_t instance, const RenderInstance& inst,
                                                            std::uint32_t tree) {
  const std::uint64_t key = (std::uint64_t(instance) << 32) | tree;
  auto it = mTreeFrames.find(key);
  if (it != mTreeFrames.end()) return it->second;
  // Camera-relative in double: the translation left after subtracting the eye is
  // small wherever the camera is near the data, so float keeps full precision at 1e7.
  const IndexHeader& h = inst.forest->trees()[tree].header;
  const glm::dmat4 local = inst.world * glm::translate(glm::dmat4(1.0), glm::dvec3(h.origin[0], h.origin[1], h.origin[2]));
  const View& v = mCamera.view;
  const glm::dmat4 rotation = v.viewMatrix(false);
  const glm::dmat4 modelView = rotation * glm::translate(glm::dmat4(1.0), -v.eye) * local;
  TreeFrame f;
  f.modelView = glm::mat4(modelView);
  f.mvp = glm::mat4(mProjection * modelView);
  const glm::dmat4 inv = glm::inverse(local);
  f.eyeLocal = glm::vec3(inv * glm::dvec4(v.eye, 1.0));
  f.sunLocal = glm::vec3(glm::normalize(glm::inverse(glm::dmat3(inst.world)) * glm::dvec3(mOptions.lighting.sunDirection)));
  const double det = glm::determinant(glm::dmat3(inst.world));
  f.pixelScale = static_cast<float>(mCamera.focalPx * std::cbrt(std::fabs(det)));
  f.mirrored = det < 0.0;
  f.cullBackFaces = mOptions.cullBackFaces || inst.settings.cullBackFaces;
  f.quantStep = static_cast<float>(h.quantStep);
  f.splatTransform = mSplats->addTransform(
      SplatTransform{f.mvp, f.modelView, glm::vec4(f.eyeLocal, f.pixelScale), glm::vec4(f.sunLocal, 0.0f)});
  return mTreeFrames.emplace(key, f).first->second;
}

std::shared_ptr<GpuNode> ForestRenderer::upload(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, bool force) {
  const std::uint64_t key = nodeKey(inst.forest->id(), tree, node);
  if (auto g = mGpu->get(key)) return g;
  std::shared_ptr<NodeData> d = mStore.get(*inst.forest, tree, node);
  if (!d) return nullptr;
  const std::uint64_t bytes = std::max<std::uint64_t>(d->payload.size(), 4);
  // The first upload of a frame goes whatever its size (a node larger than the
  // per-frame budget would otherwise wait forever, and with it a whole tree).
  if (bytes > mUploadLeft && !force && mUploadLeft < mOptions.uploadBytesPerFrame) {
    ++mFrame.refusedUploads;
    ++mFrame.deferredUploads;
    return nullptr;
  }
  const std::uint64_t charged = (bytes + GpuArena::kAlignment - 1) / GpuArena::kAlignment * GpuArena::kAlignment;
  if (charged > mArena->pageBytes() || charged > mGpu->budget()) {
    // It can never fit: refused before evicting anything for it (the loop below
    // would empty the whole cache first, every frame). The refiner draws its parent.
    ++mFrame.refusedUploads;
    return nullptr;
  }
  // Room in the budget: only nodes neither this frame nor the last has used may go
  // (LruCache.h), else the refiner draws its parent. A node the frame draws for sure
  // (`force`) may push out used ones too, but not one still queued for drawing.
  if (!mGpu->makeRoom(charged, force)) {
    ++mFrame.refusedUploads;
    ++mFrame.noRoomUploads;
    return nullptr;
  }
  auto g = std::make_shared<GpuNode>();
  // Room in the arena: evict least recently used nodes until a block fits. A node
  // the frame draws for sure (`force`) may wait for a new page; any other waits for a
  // later frame while the page is being made (the refiner draws its parent).
  while (!mArena->allocate(bytes, &g->block, force))
    if (mArena->growing() || !mGpu->evictOldest(force)) {
      ++mFrame.refusedUploads;
      if (mArena->growing()) ++mFrame.deferredUploads;
      return nullptr;  // everything left is still queued for drawing, or the node is too big
    }
  g->arena = mArena.get();
  mArena->upload(g->block, d->payload.data(), d->payload.size());
  g->leaf = inst.forest->trees()[tree].nodes[node].flags & kNodeLeaf;
  g->leafView = d->leaf;
  std::copy(std::begin(d->clusters), std::end(d->clusters), std::begin(g->clusters));
  g->voxelClusters = d->voxelClusters;
  g->innerView = d->inner;
  mUploadLeft -= std::min(mUploadLeft, bytes);
  ++mFrame.uploads;
  mFrame.uploadedBytes += d->payload.size();
  if (!mGpu->put(key, g, charged)) return nullptr;  // larger than the whole GPU budget
  return g;
}

bool ForestRenderer::resident(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) {
  // A root's RAM copy is kept in use every frame, whether or not the GPU holds it:
  // it is what a frame falls back to when the GPU cache starts afresh (a budget
  // changed while running makes a new arena), and the RAM cache never evicts what
  // the last two frames used to make room (LruCache.h).
  if (node == 0) mStore.ram().touch(nodeKey(inst.forest->id(), tree, node), true);
  return upload(inst, tree, node, false) != nullptr;
}

bool ForestRenderer::available(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) {
  return mGpu->contains(nodeKey(inst.forest->id(), tree, node)) || mStore.contains(*inst.forest, tree, node);
}

void ForestRenderer::request(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, float priority) {
  mStore.request(inst.forest, tree, node, priority);
}

void ForestRenderer::setCommon(GlProgram& p, const TreeFrame& f, const NodeRecord& r) {
  p.set("uMvp", f.mvp);
  p.set("uModelView", f.modelView);
  p.set("uEyeLocal", f.eyeLocal);
  p.set("uSunLocal", f.sunLocal);
  p.set("uBoxLo", glm::vec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]));
  p.set("uBoxExt", glm::vec3(r.boundsMax[0] - r.boundsMin[0], r.boundsMax[1] - r.boundsMin[1], r.boundsMax[2] - r.boundsMin[2]));
  p.set("uVoxelSize", r.voxelSize);
  p.set("uPixelScale", f.pixelScale);
}

void ForestRenderer::drawVoxelsWithPoints(const TreeFrame& f, const NodeRecord& r, const GpuNode& g) {
  const GLuint buffer = mArena->buffer(g.block.page);
  const GLintptr base = static_cast<GLintptr>(g.block.offset);
  for (int c = 0; c < 2; ++c) {
    const VoxelStreams& s = g.innerView.cls[c];
    if (!s.count) continue;
    mK1.use();
    setCommon(mK1, f, r);
    glVertexArrayVertexBuffer(mVaoK1, 0, buffer, base + static_cast<GLintptr>(s.positionsOffset), 6);
    glVertexArrayVertexBuffer(mVaoK1, 1, buffer, base + static_cast<GLintptr>(s.normalsOffset), 4);
    glVertexArrayVertexBuffer(mVaoK1, 2, buffer, base + static_cast<GLintptr>(s.frontOffset), 4);
    glVertexArrayVertexBuffer(mVaoK1, 3, buffer, base + static_cast<GLintptr>(s.backOffset), 4);
    glBindVertexArray(mVaoK1);
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(s.count));
    mDrawnWork += s.count;
  }
  const VoxelStreams& s = g.innerView.cls[2];
  if (!s.count) return;
  mK2.use();
  setCommon(mK2, f, r);
  glVertexArrayVertexBuffer(mVaoK2, 0, buffer, base + static_cast<GLintptr>(s.positionsOffset), 6);
  for (GLuint k = 0; k < 6; ++k) {
    glVertexArrayVertexBuffer(mVaoK2, 1 + k, buffer, base + static_cast<GLintptr>(s.normalsOffset + 4 * k), 24);
    glVertexArrayVertexBuffer(mVaoK2, 7 + k, buffer, base + static_cast<GLintptr>(s.frontOffset + 4 * k), 24);
  }
  glBindVertexArray(mVaoK2);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(s.count));
  mDrawnWork += s.count;
}

std::uint64_t ForestRenderer::primitives(const NodeRecord& r, const GpuNode& g, int level) {
  if (!g.leaf) return std::uint64_t(r.count[0]) + r.count[1] + r.count[2];
  return level ? g.leafView.lodTriangles(level - 1) : r.count[int(PrimClass::Triangle)];
}

int ForestRenderer::leafLevel(const TreeFrame& f, const DrawItem& item, const GpuNode& g) const {
  const LeafView& v = g.leafView;
  if (mOptions.leafLodError <= 0.0f || item.tolerancePx <= 0.0f) return 0;
  // In grid steps: the tolerance, the share of it a level may deviate by, and the
  // mean edge its triangles may have (RendererOptions::leafLodEdge says why). (At
  // an edge of 1 tolerance the isosurface 10M's framing view drew 2.51M triangles,
  // at 1.5 1.79M, without this bound 1.7M.)
  const float tolerance = item.tolerancePx / (f.quantStep * item.pxPerUnit);
  const float allowed = mOptions.leafLodError * tolerance, edge = mOptions.leafLodEdge * tolerance;
  int level = 0;
  for (std::uint32_t l = 0; l < v.lodCount; ++l)
    if (v.lodError[l] <= allowed && v.lodEdge[l] <= edge) level = static_cast<int>(l) + 1;
  return level;
}

void ForestRenderer::drawLeaf(const TreeFrame& f, const GpuNode& g, const std::uint8_t* select, int level) {
  const LeafView& v = g.leafView;
  if (!v.indexCount) return;
  const std::uint32_t firstIndex = v.levelFirstIndex(level), count = v.level(level).indexCount;
  const std::size_t base = static_cast<std::size_t>(g.block.offset);
  const std::size_t indexBytes = v.index32 ? 4 : 2;
  mRangeCounts.clear();
  mRangeOffsets.clear();
  std::uint64_t indices = count;  // what is drawn, for queryBatch
  if (select) {
    indices = 0;
    // Runs of selected clusters, each one range: a run's clusters are contiguous in
    // the index stream (a strip cut inside shares two indices with its neighbour).
    const std::vector<LeafCluster>& k = *g.clusters[level];
    forEachSelectedRun(
        select, k.size(), [](std::size_t, std::size_t) { return true; },
        [&](std::size_t first, std::size_t last) {
          mRangeCounts.push_back(static_cast<GLsizei>(k[last].firstIndex + k[last].indexCount - k[first].firstIndex));
          indices += mRangeCounts.back();
          mRangeOffsets.push_back(reinterpret_cast<const void*>(base + v.indicesOffset + k[first].firstIndex * indexBytes));
        });
    if (mRangeCounts.empty()) return;
  }
  mLeaf.use();
  mLeaf.set("uMvp", f.mvp);
  mLeaf.set("uEyeLocal", f.eyeLocal);
  mLeaf.set("uSunLocal", f.sunLocal);
  mLeaf.set("uQuantStep", f.quantStep);
  const GLuint buffer = mArena->buffer(g.block.page);
  glVertexArrayVertexBuffer(mVaoLeaf, 0, buffer, static_cast<GLintptr>(base + v.positionsOffset), 8);
  glVertexArrayVertexBuffer(mVaoLeaf, 1, buffer, static_cast<GLintptr>(base + v.normalsOffset), 4);
  glVertexArrayVertexBuffer(mVaoLeaf, 2, buffer, static_cast<GLintptr>(base + v.colorsOffset), 4);
  glVertexArrayElementBuffer(mVaoLeaf, buffer);
  glBindVertexArray(mVaoLeaf);
  if (f.mirrored) glFrontFace(GL_CW);
  if (f.cullBackFaces) glEnable(GL_CULL_FACE);  // only here (and for boxes queried beyond the near plane)
  const GLenum mode = v.strip && !level ? GL_TRIANGLE_STRIP : GL_TRIANGLES, type = v.index32 ? GL_UNSIGNED_INT : GL_UNSIGNED_SHORT;
  mDrawnWork += mode == GL_TRIANGLES ? indices / 3 : indices;  // a strip: about one a triangle
  if (!select)
    glDrawElements(mode, static_cast<GLsizei>(count), type, reinterpret_cast<const void*>(base + v.indicesOffset + firstIndex * indexBytes));
  else if (mRangeCounts.size() == 1) glDrawElements(mode, mRangeCounts[0], type, mRangeOffsets[0]);
  else glMultiDrawElements(mode, mRangeCounts.data(), type, mRangeOffsets.data(), static_cast<GLsizei>(mRangeCounts.size()));
  if (f.mirrored) glFrontFace(GL_CCW);
  if (f.cullBackFaces) glDisable(GL_CULL_FACE);
}

const std::uint8_t* ForestRenderer::selectClusters(std::uint32_t instance, const RenderInstance& inst,
                                                   const DrawItem& item, const TreeFrame& f,
                                                   const std::shared_ptr<GpuNode>& g, int level) {
  const std::size_t n = g->clusterCount(level);
  if (!mOptions.clusterCulling || n < 2 || mTarget->samples() > 1) return nullptr;
  ClusterState& s = mClusterStates[ClusterKey{nodeKey(inst.forest->id(), item.tree, item.node), instance}];
  if (s.frame == mFrameNumber) return nullptr;  // drawn already this frame (the refiner draws a node once): whole
  // What last frame's test of the node hid stays out.
  bool partial = s.frame + 1 == mFrameNumber && s.visible.size() == n && s.level == level;
  s.frame = mFrameNumber;  // tested at the frame's end
  s.level = level;
  ClusterDraw& d = mClusterDraws.emplace_back(
      ClusterDraw{g, g->clusters[level], g->voxelClusters, instance, item.tree, item.node, g->leaf, level, partial, &f, &s});
  // A node new to the cut, hidden last frame or at another level: what last frame's
  // depth hides of it may stay out as well (the end-of-frame test draws what shows
  // after all). On the isosurface's framing orbit a tenth to a fifth of the triangles
  // drawn were such nodes' drawn whole, most of them behind the front layer.
  if (!partial) partial = d.partial = predictClusters(d);
  if (!partial) {
    ++mFrame.wholeNodes;
    mFrame.wholePrimitives += primitives(inst.forest->trees()[item.tree].nodes[item.node], *g, level);
  }
  return partial ? s.visible.data() : nullptr;
}

ForestRenderer::ClusterSpace ForestRenderer::clusterSpace(const NodeRecord& r, const TreeFrame& f) const {
  // A splat reaches past its voxel's position: by its radius (half the splat
  // diameter, a multiple of the voxel side), on screen by up to half a pixel more (a
  // splat under a pixel across still takes the pixel its centre is in), and a pixel
  // more where the resolve fills holes from neighbours. In depth the colour pass
  // averages the splats within a voxel side (along the view) of a pixel's front one
  // (splat.comp). So a cluster this test hides was drawn for nothing (but where a
  // hole fill next to it averages what is within 2% of its nearest neighbour).
  const glm::vec3 boxLo(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]);
  return {&f, boxLo, (glm::vec3(r.boundsMax[0], r.boundsMax[1], r.boundsMax[2]) - boxLo) / 65535.0f,
          glm::vec3(r.voxelSize * 0.5f * mOptions.splatScale), mOptions.fillHoles ? 1.5f : 0.5f,
          r.voxelSize * instanceScale(f)};
}

bool ForestRenderer::clusterShows(const ClusterDraw& d, std::size_t c, const ClusterSpace& s) const {
  const TreeFrame& f = *s.frame;
  if (d.leaf) {
    const LeafCluster& k = (*d.clusters)[c];
    return !mPyramid.hidden(f.mvp, glm::vec3(k.lo[0], k.lo[1], k.lo[2]) * f.quantStep,
                            glm::vec3(k.hi[0], k.hi[1], k.hi[2]) * f.quantStep);
  }
  const VoxelCluster& k = (*d.voxelClusters)[c];
  const glm::vec3 lo = s.boxLo + glm::vec3(k.lo[0], k.lo[1], k.lo[2]) * s.boxStep - s.pad;
  const glm::vec3 hi = s.boxLo + glm::vec3(k.hi[0], k.hi[1], k.hi[2]) * s.boxStep + s.pad;
  return !mPyramid.hidden(f.mvp, lo, hi, s.marginPx, s.depthSlack);
}

bool ForestRenderer::predictClusters(ClusterDraw& d) {
  if (mPyramidFrame + 1 != mFrameNumber || mPyramid.width() != mTarget->width() || mPyramid.height() != mTarget->height())
    return false;
  // The tree as last frame saw it, whose depth the pyramid holds.
  const auto it = mLastTreeFrames.find((std::uint64_t(d.instance) << 32) | d.tree);
  if (it == mLastTreeFrames.end()) return false;
  const ClusterSpace space = clusterSpace((*mInstances)[d.instance].forest->trees()[d.tree].nodes[d.nodeIndex], it->second);
  const std::size_t n = d.count();
  d.state->visible.resize(n);
  for (std::size_t c = 0; c < n; ++c) d.state->visible[c] = clusterShows(d, c, space);
  ++mFrame.predictedNodes;
  return true;
}

void ForestRenderer::cullClusters() {
  if (mClusterDraws.empty()) return;
  const double t0 = wallSeconds();
  if (!mTarget->readDepth(mDepth)) {
    mClusterDraws.clear();
    return;
  }
  mPyramid.build(mDepth, mTarget->width(), mTarget->height());
  mPyramidFrame = mFrameNumber;
  // Each drawn node's place in the late flags.
  std::size_t total = 0;
  for (ClusterDraw& d : mClusterDraws) {
    d.test = ClusterTest{};
    d.test.lateOffset = total;
    total += d.count();
  }
  mLateSelect.assign(total, 0);
  // The tests, in parallel over the nodes (each has its own state and flags), on
  // their cluster lists alone: no GPU block is held or uploaded for them. On the
  // isosurface 10M's framing view at 1 px, 113K clusters took 12 ms on one core
  // and 6.5 ms on two.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mClusterDraws.size(), 16), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      ClusterDraw& d = mClusterDraws[i];
      ClusterTest& t = d.test;
      ClusterState& s = *d.state;
      const std::size_t n = d.count();
      const ClusterSpace space = clusterSpace((*mInstances)[d.instance].forest->trees()[d.tree].nodes[d.nodeIndex], *d.frame);
      std::uint8_t* late = mLateSelect.data() + t.lateOffset;
      s.visible.resize(n);
      for (std::size_t c = 0; c < n; ++c) {
        const bool visible = clusterShows(d, c, space);
        std::uint64_t* culled = &t.culledTriangles;
        std::uint64_t count = 0;
        if (d.leaf) {
          count = (*d.clusters)[c].triangles;
        } else {
          const VoxelCluster& k = (*d.voxelClusters)[c];
          culled = &t.culledVoxels[k.cls];
          count = k.count;
        }
        const bool drawn = !d.partial || s.visible[c];  // what this frame drew by, before it becomes the next's
        s.visible[c] = visible;
        if (drawn) continue;
        ++t.predictedHidden;
        if (visible) {
          late[c] = 1;
          ++t.late;
        } else {
          *culled += count;
        }
      }
    }
  });
  std::uint64_t predictedHidden = 0;
  for (ClusterDraw& d : mClusterDraws) {
    const ClusterTest& t = d.test;
    mFrame.testedClusters += d.state->visible.size();
    mFrame.culledTriangles += t.culledTriangles;
    for (int k = 0; k < 3; ++k) mFrame.culledVoxels[k] += t.culledVoxels[k];
    mFrame.lateClusters += t.late;
    predictedHidden += t.predictedHidden;
  }
  mFrame.clusterTestMs = (wallSeconds() - t0) * 1000.0;
  mFrame.clusterMissRate = predictedHidden ? double(mFrame.lateClusters) / double(predictedHidden) : 0.0;
  // Back on the render thread: the clusters hidden last frame that show now (the
  // view moved), drawn over the finished frame, depth-tested like everything else,
  // so the picture misses nothing.
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  bool lateSplats = false;
  for (ClusterDraw& d : mClusterDraws) {
    if (!d.test.late) continue;
    std::shared_ptr<GpuNode> g = d.node.lock();
    if (!g) {
      // Evicted since it was drawn (the frame's cut outgrew the GPU cache): back in.
      // Splats queued here hold their nodes' blocks until drawn, so draw them first.
      if (lateSplats) flush();
      lateSplats = false;
      g = upload((*mInstances)[d.instance], d.tree, d.nodeIndex, true);
      if (!g || g->clusterCount(d.level) != d.state->visible.size()) {
        d.state->frame = 0;  // to be drawn whole next time
        continue;
      }
    }
    const std::uint8_t* late = mLateSelect.data() + d.test.lateOffset;
    if (d.leaf) {
      drawLeaf(*d.frame, *g, late, d.level);
    } else {
      const NodeRecord& r = (*mInstances)[d.instance].forest->trees()[d.tree].nodes[d.nodeIndex];
      mSplats->add(g, d.frame->splatTransform, r, instanceScale(*d.frame), late);
      lateSplats = true;
    }
  }
  mClusterDraws.clear();
  if (lateSplats) flush();
}

GLuint ForestRenderer::takeQuery() {
  if (mFreeQueries.empty()) {
    GLuint q[64];
    glGenQueries(64, q);
    mFreeQueries.assign(q, q + 64);
  }
  const GLuint q = mFreeQueries.back();
  mFreeQueries.pop_back();
  return q;
}

std::uint32_t ForestRenderer::draw(const RenderInstance& inst, const DrawItem& item, bool query) {
  // Drawing this frame is a promise resident() made: upload if it was evicted since.
  const std::shared_ptr<GpuNode> g = upload(inst, item.tree, item.node, true);
  return g ? drawUploaded(inst, item, g, query) : 0;
}

std::uint32_t ForestRenderer::drawUploaded(const RenderInstance& inst, const DrawItem& item, const std::shared_ptr<GpuNode>& g,
                                           bool query) {
  const std::uint32_t instance = instanceIndex(inst);
  const NodeRecord& r = inst.forest->trees()[item.tree].nodes[item.node];
  const TreeFrame& f = treeFrame(instance, inst, item.tree);
  if (mOptions.showBoxes) mBoxesToShow.push_back({instance, item});
  if (!g->leaf && mOptions.splats == SplatPath::Compute && item.projectedVoxelPx <= mOptions.computeSplatMaxPx) {
    const std::uint32_t slot =
        mSplats->add(g, f.splatTransform, r, instanceScale(f), selectClusters(instance, inst, item, f, g));
    // Held back until the next resolve; the splat pass itself says whether any of
    // the node's splats came out in front.
    return query ? kHeldQuery | slot : 0;
  }
  const GLuint q = query ? takeQuery() : 0;
  if (q) glBeginQuery(GL_ANY_SAMPLES_PASSED, q);
  if (g->leaf) {
    const int level = leafLevel(f, item, *g);
    if (level) {
      ++mFrame.lodLeaves;
      const std::uint64_t all = r.count[int(PrimClass::Triangle)], kept = primitives(r, *g, level);
      mFrame.lodSkippedTriangles += all - std::min(all, kept);
    }
    drawLeaf(f, *g, selectClusters(instance, inst, item, f, g, level), level);
  }
  else {
    drawVoxelsWithPoints(f, r, *g);
    ++mFrame.pointNodes;
  }
  if (q) endQuery(q);
  return q;
}

std::size_t ForestRenderer::drawItems(const std::vector<DrawItem>& items) {
  std::size_t missing = 0;
  for (const DrawItem& item : items) {
    if (item.instance >= mInstances->size()) continue;
    const RenderInstance& inst = (*mInstances)[item.instance];
    if (item.tree >= inst.forest->trees().size() || item.node >= inst.forest->trees()[item.tree].nodes.size()) continue;
    // Gone from both caches (budgets cut under the frozen cut): the driver refines
    // again, which asks for what it needs.
    if (const std::shared_ptr<GpuNode> g = upload(inst, item.tree, item.node, true)) drawUploaded(inst, item, g, false);
    else ++missing;
  }
  return missing;
}

std::uint32_t ForestRenderer::queryBox(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) {
  const std::uint32_t instance = instanceIndex(inst);
  const NodeRecord& r = inst.forest->trees()[tree].nodes[node];
  const TreeFrame& f = treeFrame(instance, inst, tree);
  // With the eye in (or at) the box its faces would be clipped away: no query.
  const glm::vec3 lo(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]), hi(r.boundsMax[0], r.boundsMax[1], r.boundsMax[2]);
  const glm::vec3 margin = (hi - lo) * 0.01f + glm::vec3(1e-6f);
  if (glm::all(glm::greaterThan(f.eyeLocal, lo - margin)) && glm::all(glm::lessThan(f.eyeLocal, hi + margin))) return 0;
  // A box wholly beyond the near plane shows a front face wherever a back face of it
  // would pass, nearer: its back faces are culled, half the pixels for the same
  // answer. One the near plane cuts may show only back faces where its front is
  // clipped away: that one is drawn two-sided.
  bool cull = true;
  const glm::vec4 depthRow(f.modelView[0][2], f.modelView[1][2], f.modelView[2][2], f.modelView[3][2]);
  for (const auto& c : kCube) {
    const glm::vec3 p = lo + glm::vec3(c[0], c[1], c[2]) * (hi - lo);
    // The margin also covers the float sum's rounding where the tree's origin is far.
    if (-(depthRow.x * p.x + depthRow.y * p.y + depthRow.z * p.z + depthRow.w) <
        mNearPlane * 1.01 + 1e-6 * std::abs(depthRow.w))
      cull = false;
  }
  mBox.use();
  mBox.set("uMvp", f.mvp);
  mBox.set("uBoxLo", lo);
  mBox.set("uBoxExt", hi - lo);
  glBindVertexArray(mVaoBox);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glDepthMask(GL_FALSE);
  if (cull) {
    glEnable(GL_CULL_FACE);
    if (f.mirrored) glFrontFace(GL_CW);
  }
  const GLuint q = takeQuery();
  glBeginQuery(GL_ANY_SAMPLES_PASSED, q);
  glDrawElements(GL_TRIANGLES, 36, GL_UNSIGNED_BYTE, reinterpret_cast<const void*>(sizeof kCube));
  mDrawnWork += 64;  // twelve triangles, but large ones
  endQuery(q);
  if (cull) {
    glDisable(GL_CULL_FACE);
    if (f.mirrored) glFrontFace(GL_CCW);
  }
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  return q;
}

void ForestRenderer::endQuery(GLuint q) {
  glEndQuery(GL_ANY_SAMPLES_PASSED);
  ++mDrawnWork;  // so that a query ended after a flush is never taken for flushed
  if (q >= mQueryWork.size()) mQueryWork.resize(q + 64);
  mQueryWork[q] = mDrawnWork;
}

bool ForestRenderer::unflushed(GLuint q) const { return q < mQueryWork.size() && mQueryWork[q] > mFlushedWork; }

void ForestRenderer::flushed() {
  mFlushedWork = mDrawnWork;
  ++mFrame.queryFlushes;
}

bool ForestRenderer::heldBack(std::uint32_t q) const { return (q & kHeldQuery) != 0; }

bool ForestRenderer::holdingBack() const { return mSplats->pending(); }

bool ForestRenderer::queryReady(std::uint32_t q) {
  if (heldBack(q)) return !mSplats->pending();
  const bool flushes = unflushed(q);
  if (flushes && mDrawnWork - mFlushedWork < mOptions.queryBatch) return false;
  GLuint ready = 0;
  glGetQueryObjectuiv(q, GL_QUERY_RESULT_AVAILABLE, &ready);
  if (flushes) flushed();
  return ready != 0;
}

std::uint64_t ForestRenderer::queryResult(std::uint32_t q) {
  if (heldBack(q)) {
    flush();
    return mSplats->visible(q & ~kHeldQuery) ? 1 : 0;
  }
  GLuint samples = 0;
  const bool flushes = unflushed(q);
  glGetQueryObjectuiv(q, GL_QUERY_RESULT, &samples);
  if (flushes) flushed();
  mFreeQueries.push_back(q);
  return samples;
}

void ForestRenderer::flush() {
  if (mSplats->pending()) {
    mSplats->resolve(*mTarget, *mArena);
    ++mFrame.splatFlushes;
  }
}

}  // namespace fv
