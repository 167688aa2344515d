#pragma once
// The fast splat path: voxels splatted by compute shaders into storage buffers
// (assets/shaders/splat.comp: a depth pass, then a colour pass that averages the
// splats within a depth epsilon of the nearest), then resolved into the frame's
// colour and depth, where the raster pipeline's depth test merges them with the
// leaf triangles. Nodes queue up between resolves; each resolve is one dispatch per
// GPU-cache page, pass and class group (K1a and K1b; K2), whatever the number of
// nodes, each pass and class its own program (splat.comp says why). The renderer resolves
// before any occlusion query must see them, and at the end of the frame. Each
// run of a node's voxels (a class, or the clusters of one that cluster culling
// draws) starts on a workgroup boundary; a table gives every workgroup its run.

#include <fv/format/PayloadCodec.h>
#include <fv/render/GlProgram.h>

#include <epoxy/gl.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace fv {

struct GpuNode;
class GpuArena;
class RenderTarget;

// Per (instance, tree) data the splat shader needs, shared by that tree's nodes.
struct SplatTransform {
  glm::mat4 mvp, modelView;
  glm::vec4 eyeLocal;  // w: pixel scale
  glm::vec4 sunLocal;
};
static_assert(sizeof(SplatTransform) == 160);

class SplatRasterizer {
 public:
  SplatRasterizer();
  ~SplatRasterizer();
  SplatRasterizer(const SplatRasterizer&) = delete;
  SplatRasterizer& operator=(const SplatRasterizer&) = delete;

  // `voxelsPerInvocation`: voxels each compute invocation splats in turn; 0: 8 on
  // llvmpipe, 1 elsewhere. llvmpipe runs invocations in SIMD batches with a fixed cost
  // each (the node's descriptor gathered per lane, the batch's set-up) that rivals a
  // splat's: 8 per invocation cut the scan's splat passes at 2.5x the framing distance
  // from 12.5 + 14.0 to 8.3 + 9.6 ms. A GPU wants the invocations instead. The picture
  // is the same.
  void beginFrame(RenderTarget& target, double nearPlane, float splatScale, const glm::vec3& light, bool classColors,
                  bool fillHoles, std::uint32_t voxelsPerInvocation = 0);
  // A transform for the nodes that follow; returns its index.
  std::uint32_t addTransform(const SplatTransform& t);
  // Queues a voxel node; `scale` is the instance's uniform scale. With `select`,
  // only the clusters it flags (one byte per GpuNode::voxelClusters). Returns the
  // node's visibility slot for visible().
  std::uint32_t add(std::shared_ptr<GpuNode> node, std::uint32_t transform, const NodeRecord& record, float scale,
                    const std::uint8_t* select = nullptr);
  bool pending() const { return mPendingCount != 0; }
  // Splats everything queued into the target and empties the queue.
  void resolve(RenderTarget& target, const GpuArena& arena);
  // Whether any splat of the node in `slot` (this frame, resolved) came out in
  // front of the other splats of its batch: the node's occlusion-query result.
  // Leaf triangles in front do not count, so it errs towards visible.
  bool visible(std::uint32_t slot);

 private:
  void clearQueue();
  // Matches `struct Node` in splat.comp (std430).
  struct Descriptor {
    std::uint32_t first, count, pos, normal;
    std::uint32_t color, back, slot, transform;  // slot: the node's visibility flag
    float boxLo[4];
    float boxExt[4];
    float clip[4][4];  // clip0, clipX, clipY, clipZ
    float depth[4];
  };
  static_assert(sizeof(Descriptor) == 144);
  // The pixels the queued splats may touch: x0, y0, x1, y1 (inclusive), empty when
  // x1 < x0.
  void growRect(const Descriptor& d, float pixelScale);
  void resetRect() { mRect = {1 << 30, 1 << 30, -1, -1}; }
  std::array<int, 4> mRect{};
  float mSplatScale = 1.0f;
  std::uint32_t mVoxelsPerInvocation = 1, mAutoVoxelsPerInvocation = 1;
  std::uint32_t mSsboAlignment = 16;  // GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT
  // Voxels a workgroup covers; each node's run starts on a multiple of it.
  std::uint32_t groupVoxels() const { return 64u * mVoxelsPerInvocation; }  // 64: local_size_x of splat.comp

  GlProgram mCompute[2][2];  // [pass][K2]: splat.comp's variants
  GlProgram mResolve;
  GLuint mDepth = 0, mAccum = 0, mVao = 0, mNodes = 0, mTransforms = 0, mGroups = 0, mVisible = 0;
  std::uint64_t mNodesCapacity = 0, mTransformsCapacity = 0, mGroupsCapacity = 0, mVisibleCapacity = 0;
  // Visibility slots handed out this frame, and the flags read back of the first
  // mFlagsRead of them (a resolve since invalidates them).
  std::uint32_t mSlots = 0, mFlagsRead = 0;
  std::vector<std::uint32_t> mFlags;
  int mWidth = 0, mHeight = 0;
  float mNear = 1e-3f;
  bool mFillHoles = true;
  // Pending descriptors by arena page and class: list 2 * page for K1a and K1b, 2 *
  // page + 1 for K2 (one dispatch and program each).
  std::vector<std::vector<Descriptor>> mLists;
  std::vector<std::shared_ptr<GpuNode>> mKeepAlive;  // nodes queued (eviction may not free them yet)
  std::vector<SplatTransform> mTransformData;
  // resolve()'s working sets, kept between flushes for their memory.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> mRanges, mGroupRanges;
  std::vector<Descriptor> mAll;
  std::vector<std::uint32_t> mGroupNodes;
  std::uint64_t mPendingCount = 0;
};

}  // namespace fv
