#include <fv/render/SplatRasterizer.h>

#include <fv/render/ClusterRuns.h>
#include <fv/render/ForestRenderer.h>
#include <fv/render/GpuArena.h>
#include <fv/render/RenderTarget.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace fv {

namespace {
constexpr std::uint32_t kMaxGroups = 65535;  // GL's guaranteed minimum per dispatch axis

// A storage buffer of at least `bytes`, regrown (to twice that) when smaller. With
// `keep` its contents survive the growth and the new part is zero.
void ensureCapacity(GLuint* buffer, std::uint64_t* capacity, std::uint64_t bytes, bool keep = false) {
  if (*buffer && *capacity >= bytes) return;
  const std::uint64_t grown = std::max<std::uint64_t>(bytes, 4096) * 2;
  GLuint b = 0;
  glCreateBuffers(1, &b);
  glNamedBufferStorage(b, static_cast<GLsizeiptr>(grown), nullptr, GL_DYNAMIC_STORAGE_BIT);
  if (keep) {
    glClearNamedBufferData(b, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, nullptr);
    if (*buffer) glCopyNamedBufferSubData(*buffer, b, 0, 0, static_cast<GLsizeiptr>(*capacity));
  }
  if (*buffer) glDeleteBuffers(1, buffer);
  *buffer = b;
  *capacity = grown;
}
}  // namespace

SplatRasterizer::SplatRasterizer() {
  for (int pass = 0; pass < 2; ++pass)
    for (int k2 = 0; k2 < 2; ++k2)
      mCompute[pass][k2] = GlProgram(
          "splat.comp", {{GL_COMPUTE_SHADER, {"common.glsl", "voxel_eval.glsl", "page_read.glsl", "splat.comp"}}},
          "#define SPLAT_PASS " + std::to_string(pass) + "\n#define SPLAT_K2 " + std::to_string(k2) + "\n");
  mResolve = GlProgram("splat_resolve", {{GL_VERTEX_SHADER, {"common.glsl", "fullscreen.vert"}},
                                         {GL_FRAGMENT_SHADER, {"common.glsl", "splat_resolve.frag"}}});
  glCreateVertexArrays(1, &mVao);
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  mAutoVoxelsPerInvocation = renderer && std::strstr(renderer, "llvmpipe") ? 8 : 1;
  GLint align = 16;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &align);
  mSsboAlignment = static_cast<std::uint32_t>(std::max(align, 4));
}

SplatRasterizer::~SplatRasterizer() {
  for (GLuint b : {mDepth, mAccum, mNodes, mTransforms, mGroups, mVisible})
    if (b) glDeleteBuffers(1, &b);
  glDeleteVertexArrays(1, &mVao);
}

void SplatRasterizer::beginFrame(RenderTarget& target, double nearPlane, float splatScale, const glm::vec3& light,
                                 bool classColors, bool fillHoles, std::uint32_t voxelsPerInvocation) {
  mNear = static_cast<float>(nearPlane);
  mVoxelsPerInvocation = voxelsPerInvocation ? std::min<std::uint32_t>(voxelsPerInvocation, 64) : mAutoVoxelsPerInvocation;
  mFillHoles = fillHoles;
  clearQueue();
  mKeepAlive.clear();
  mTransformData.clear();
  mPendingCount = 0;
  if (mVisible && mSlots) glClearNamedBufferSubData(mVisible, GL_R32UI, 0, GLsizeiptr(mSlots) * 4, GL_RED_INTEGER,
                                                    GL_UNSIGNED_INT, nullptr);
  mSlots = 0;
  mFlagsRead = 0;
  if (target.width() != mWidth || target.height() != mHeight || !mDepth) {
    if (mDepth) glDeleteBuffers(1, &mDepth);
    if (mAccum) glDeleteBuffers(1, &mAccum);
    mWidth = target.width();
    mHeight = target.height();
    const GLsizeiptr px = GLsizeiptr(mWidth) * mHeight;
    glCreateBuffers(1, &mDepth);
    glNamedBufferStorage(mDepth, px * 4, nullptr, GL_DYNAMIC_STORAGE_BIT);
    glCreateBuffers(1, &mAccum);
    glNamedBufferStorage(mAccum, px * 8, nullptr, GL_DYNAMIC_STORAGE_BIT);
    // Only the compute passes in resolve() write these, and resolve() clears them
    // when done: a new frame finds them clear, except after (re)allocation.
    const GLuint far = 0x7F800000u;  // +infinity: nothing yet
    glClearNamedBufferData(mDepth, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &far);
    glClearNamedBufferData(mAccum, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, nullptr);
  }
  mSplatScale = splatScale;
  resetRect();
  for (auto& pass : mCompute)
    for (GlProgram& c : pass) {
      c.set("uSplatScale", splatScale);
      c.set("uLight", light);
      c.set("uClassColors", classColors ? 1 : 0);
      c.set("uClassTint", kClassTintK1);
      c.set("uClassTintK2", kClassTintK2);
      glProgramUniform2i(c.id(), c.location("uSize"), mWidth, mHeight);
      glProgramUniform1ui(c.id(), c.location("uVoxelsPerInvocation"), mVoxelsPerInvocation);
    }
}

void SplatRasterizer::clearQueue() {
  for (auto& list : mLists) list.clear();  // keep each list and its memory
}

std::uint32_t SplatRasterizer::addTransform(const SplatTransform& t) {
  mTransformData.push_back(t);
  return static_cast<std::uint32_t>(mTransformData.size() - 1);
}

std::uint32_t SplatRasterizer::add(std::shared_ptr<GpuNode> node, std::uint32_t transform, const NodeRecord& r,
                                   float scale, const std::uint8_t* select) {
  const std::uint32_t slot = mSlots++;
  if (select && std::none_of(select, select + node->voxelClusters->size(), [](std::uint8_t f) { return f != 0; }))
    return slot;  // nothing to draw: the slot stays "not visible"
  const std::uint32_t page = node->block.page;
  if (mLists.size() < 2 * (page + 1)) mLists.resize(2 * (page + 1));
  const auto base = static_cast<std::uint32_t>(node->block.offset);
  // The node's box and its affine map from q in [0,1]^3 to clip space and eye depth,
  // shared by the node's classes.
  Descriptor box{};
  for (int a = 0; a < 3; ++a) {
    box.boxLo[a] = r.boundsMin[a];
    box.boxExt[a] = r.boundsMax[a] - r.boundsMin[a];
  }
  box.boxLo[3] = r.voxelSize;
  box.boxExt[3] = r.voxelSize * scale;
  box.transform = transform;
  const SplatTransform& t = mTransformData[transform];
  const glm::vec3 lo(box.boxLo[0], box.boxLo[1], box.boxLo[2]), ext(box.boxExt[0], box.boxExt[1], box.boxExt[2]);
  const glm::vec4 c0 = t.mvp * glm::vec4(lo, 1.0f);
  const glm::vec4 cols[3] = {t.mvp[0] * ext.x, t.mvp[1] * ext.y, t.mvp[2] * ext.z};
  for (int k = 0; k < 4; ++k) {
    box.clip[0][k] = c0[k];
    for (int a = 0; a < 3; ++a) box.clip[1 + a][k] = cols[a][k];
  }
  const glm::vec4 row(t.modelView[0][2], t.modelView[1][2], t.modelView[2][2], t.modelView[3][2]);  // eye z
  box.depth[0] = -row.x * ext.x;
  box.depth[1] = -row.y * ext.y;
  box.depth[2] = -row.z * ext.z;
  box.depth[3] = -(row.x * lo.x + row.y * lo.y + row.z * lo.z + row.w);
  growRect(box, t.eyeLocal.w);
  // Voxels [first, first + count) of class c, one descriptor: its streams' offsets
  // moved to the first voxel (K1: 4-byte normals and colours; K2: 6 of each).
  const auto queue = [&](std::uint32_t c, std::uint32_t first, std::uint32_t count) {
    const VoxelStreams& s = node->innerView.cls[c];
    auto& list = mLists[2 * page + (c == 2)];
    const std::uint32_t stride = c == 2 ? 24u : 4u;
    Descriptor d = box;
    // Each run starts on a workgroup boundary (SplatRasterizer.h).
    const std::uint32_t group = groupVoxels();
    d.first = list.empty() ? 0u : (list.back().first + list.back().count + group - 1) / group * group;
    d.count = count;
    d.pos = base + static_cast<std::uint32_t>(s.positionsOffset) + first * 6u;
    d.normal = base + static_cast<std::uint32_t>(s.normalsOffset) + first * stride;
    d.color = base + static_cast<std::uint32_t>(s.frontOffset) + first * stride;
    d.back = base + static_cast<std::uint32_t>(c == 2 ? s.frontOffset : s.backOffset) + first * stride;
    d.slot = slot;
    list.push_back(d);
    mPendingCount += count;
  };
  if (!select) {
    for (std::uint32_t c = 0; c < 3; ++c)
      if (node->innerView.cls[c].count) queue(c, 0, node->innerView.cls[c].count);
  } else {
    // Runs of selected clusters of one class, each one descriptor.
    const std::vector<VoxelCluster>& k = *node->voxelClusters;
    forEachSelectedRun(
        select, k.size(), [&](std::size_t a, std::size_t b) { return k[a].cls == k[b].cls; },
        [&](std::size_t first, std::size_t last) {
          queue(k[first].cls, k[first].first, k[last].first + k[last].count - k[first].first);
        });
  }
  mKeepAlive.push_back(std::move(node));
  return slot;
}

void SplatRasterizer::growRect(const Descriptor& d, float pixelScale) {
  // The node box's eight corners on screen, grown by the largest splat radius (at
  // the nearest corner, as splat.comp sizes splats) and by the pixel hole filling reads.
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY, zmin = INFINITY;
  for (int k = 0; k < 8; ++k) {
    const float q[3] = {float(k & 1), float((k >> 1) & 1), float((k >> 2) & 1)};
    float c[4];
    for (int i = 0; i < 4; ++i) c[i] = d.clip[0][i] + q[0] * d.clip[1][i] + q[1] * d.clip[2][i] + q[2] * d.clip[3][i];
    const float z = d.depth[3] + q[0] * d.depth[0] + q[1] * d.depth[1] + q[2] * d.depth[2];
    if (c[3] <= 0.0f || z <= 0.0f) {  // a corner behind the eye: the box may cover anything
      mRect = {0, 0, mWidth - 1, mHeight - 1};
      return;
    }
    const float px = (c[0] / c[3] * 0.5f + 0.5f) * float(mWidth), py = (c[1] / c[3] * 0.5f + 0.5f) * float(mHeight);
    x0 = std::min(x0, px);
    x1 = std::max(x1, px);
    y0 = std::min(y0, py);
    y1 = std::max(y1, py);
    zmin = std::min(zmin, z);
  }
  const float radius = 0.5f * std::clamp(d.boxLo[3] * pixelScale / zmin * mSplatScale, 1.0f, 64.0f);
  const float margin = radius + 2.0f;
  const auto clampX = [&](float v) { return static_cast<int>(std::clamp(v, 0.0f, float(mWidth - 1))); };
  const auto clampY = [&](float v) { return static_cast<int>(std::clamp(v, 0.0f, float(mHeight - 1))); };
  mRect[0] = std::min(mRect[0], clampX(std::floor(x0 - margin)));
  mRect[1] = std::min(mRect[1], clampY(std::floor(y0 - margin)));
  mRect[2] = std::max(mRect[2], clampX(std::ceil(x1 + margin)));
  mRect[3] = std::max(mRect[3], clampY(std::ceil(y1 + margin)));
}

bool SplatRasterizer::visible(std::uint32_t slot) {
  if (slot >= mSlots || std::uint64_t(slot) * 4 >= mVisibleCapacity) return true;  // never resolved: no verdict
  if (slot >= mFlagsRead) {
    mFlags.resize(mSlots);
    const std::uint32_t n = static_cast<std::uint32_t>(std::min<std::uint64_t>(mSlots, mVisibleCapacity / 4));
    glGetNamedBufferSubData(mVisible, 0, GLsizeiptr(n) * 4, mFlags.data());
    mFlagsRead = n;
  }
  return mFlags[slot] != 0;
}

void SplatRasterizer::resolve(RenderTarget& target, const GpuArena& arena) {
  if (!mPendingCount) return;
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

  // All descriptors in one buffer, list after list, and the node of every workgroup
  // (indices within its list's range).
  std::vector<std::pair<std::uint64_t, std::uint64_t>>& ranges = mRanges;            // offset, count
  std::vector<std::pair<std::uint64_t, std::uint64_t>>& groupRanges = mGroupRanges;  // offset, groups
  std::vector<Descriptor>& all = mAll;
  std::vector<std::uint32_t>& groups = mGroupNodes;
  ranges.resize(mLists.size());
  groupRanges.resize(mLists.size());
  all.clear();
  groups.clear();
  const std::uint32_t group = groupVoxels();
  for (std::size_t p = 0; p < mLists.size(); ++p) {
    // Each list's ranges start where the GL lets a shader storage range start
    // (GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT: 16 on llvmpipe, up to 256 elsewhere).
    while ((all.size() * sizeof(Descriptor)) % mSsboAlignment) all.push_back(Descriptor{});
    while ((groups.size() * 4) % mSsboAlignment) groups.push_back(0);
    ranges[p] = {all.size() * sizeof(Descriptor), mLists[p].size()};
    const std::size_t g0 = groups.size();
    for (std::uint32_t n = 0; n < mLists[p].size(); ++n) {
      const Descriptor& d = mLists[p][n];
      for (std::uint32_t g = d.first / group; g < (d.first + d.count + group - 1) / group; ++g) groups.push_back(n);
    }
    groupRanges[p] = {g0 * 4, groups.size() - g0};
    all.insert(all.end(), mLists[p].begin(), mLists[p].end());
  }
  ensureCapacity(&mNodes, &mNodesCapacity, all.size() * sizeof(Descriptor));
  glNamedBufferSubData(mNodes, 0, static_cast<GLsizeiptr>(all.size() * sizeof(Descriptor)), all.data());
  ensureCapacity(&mGroups, &mGroupsCapacity, groups.size() * 4);
  glNamedBufferSubData(mGroups, 0, static_cast<GLsizeiptr>(groups.size() * 4), groups.data());
  ensureCapacity(&mVisible, &mVisibleCapacity, std::uint64_t(mSlots) * 4, true);
  ensureCapacity(&mTransforms, &mTransformsCapacity, mTransformData.size() * sizeof(SplatTransform));
  glNamedBufferSubData(mTransforms, 0, static_cast<GLsizeiptr>(mTransformData.size() * sizeof(SplatTransform)),
                       mTransformData.data());

  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, mDepth);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, mAccum);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, mTransforms);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, mVisible);
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t p = 0; p < mLists.size(); ++p) {
      const auto& list = mLists[p];
      if (list.empty()) continue;
      GlProgram& program = mCompute[pass][p % 2];
      program.use();
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, arena.buffer(static_cast<std::uint32_t>(p / 2)));
      glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 3, mNodes, static_cast<GLintptr>(ranges[p].first),
                        static_cast<GLsizeiptr>(ranges[p].second * sizeof(Descriptor)));
      glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 5, mGroups, static_cast<GLintptr>(groupRanges[p].first),
                        static_cast<GLsizeiptr>(groupRanges[p].second * 4));
      const auto total = static_cast<std::uint32_t>(groupRanges[p].second);
      for (std::uint32_t base = 0; base < total; base += kMaxGroups) {
        glProgramUniform1ui(program.id(), program.location("uGroupBase"), base);
        glDispatchCompute(std::min<std::uint32_t>(kMaxGroups, total - base), 1, 1);
      }
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  }

  // Resolve: averages and depths into the frame, depth-tested against the raster.
  target.bind();
  mResolve.use();
  glProgramUniform2i(mResolve.id(), mResolve.location("uSize"), mWidth, mHeight);
  mResolve.set("uNear", mNear);
  mResolve.set("uFillHoles", mFillHoles ? 1 : 0);
  glBindVertexArray(mVao);
  // Only the batch's pixels: a frame resolves several batches when occlusion queries
  // wait for them, and a whole-frame pass cost 15 ms each on llvmpipe at 1024x768.
  glEnable(GL_SCISSOR_TEST);
  glScissor(mRect[0], mRect[1], mRect[2] - mRect[0] + 1, mRect[3] - mRect[1] + 1);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDisable(GL_SCISSOR_TEST);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

  // Ready for the next batch (later splats test against the depth just written):
  // the rows the batch could have touched.
  const GLuint far = 0x7F800000u;
  const GLintptr row0 = GLintptr(mRect[1]) * mWidth, rows = GLintptr(mRect[3] - mRect[1] + 1) * mWidth;
  glClearNamedBufferSubData(mDepth, GL_R32UI, row0 * 4, rows * 4, GL_RED_INTEGER, GL_UNSIGNED_INT, &far);
  glClearNamedBufferSubData(mAccum, GL_R32UI, row0 * 8, rows * 8, GL_RED_INTEGER, GL_UNSIGNED_INT, nullptr);
  resetRect();
  clearQueue();
  mKeepAlive.clear();
  mPendingCount = 0;
  mFlagsRead = 0;
}

}  // namespace fv
