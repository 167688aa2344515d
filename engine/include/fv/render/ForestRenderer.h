#pragma once
// The GL 4.5 side of a frame: the RefineBackend that draws nodes and runs
// occlusion queries, and the GPU cache (one buffer per node holding its payload
// exactly as it sits on disk: the streams are the vertex attributes). Uploads are
// capped per frame so a burst of arrivals cannot stall one.
//
// Splat paths:
//  - Points (the paper's, the reference): GL_POINTS with the view-dependent voxel
//    shaders in the vertex program, round splats sized to the projected voxel;
//  - Compute: SplatRasterizer (compute-shader splatting, a depth pass then an
//    averaging colour pass, resolved into the frame's colour and depth).
// Leaves are always triangles on the raster pipeline; both share one depth buffer.

#include <fv/cache/NodeStore.h>
#include <fv/format/LeafClusters.h>
#include <fv/format/VoxelClusters.h>
#include <fv/refine/Refiner.h>
#include <fv/render/DepthPyramid.h>
#include <fv/render/GlProgram.h>
#include <fv/render/GpuArena.h>
#include <fv/render/RenderTarget.h>
#include <fv/render/Shading.h>

#include <epoxy/gl.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <limits>
#include <unordered_map>
#include <vector>

namespace fv {

class SharedGlContext;
class SplatRasterizer;

enum class SplatPath { Points, Compute };

// The primitive classes' colours in class-colour mode (paper Fig. 5, `--classes`),
// for every path that draws them and for what reads such an image (fv-bench's error
// by class): red K2, yellow K1, white triangles.
inline const glm::vec3 kClassTintK1{0.95f, 0.85f, 0.20f}, kClassTintK2{0.90f, 0.15f, 0.10f},
    kClassTintTriangles{0.95f, 0.95f, 0.95f};

struct RendererOptions {
  SplatPath splats = SplatPath::Compute;
  float splatScale = 1.4f;  // splat diameter over the projected voxel side (fv-bench: best of 1.0-1.7)
  bool fillHoles = true;    // compute splats: fill one-pixel holes and cracks between splats
  std::uint32_t splatVoxelsPerInvocation = 0;  // compute splats: voxels per shader invocation; 0: per driver (SplatRasterizer.h)
  // Compute splats for nodes whose voxels project to at most this many pixels; larger
  // voxels go to GL_POINTS. The compute pass loops over a splat's pixels in one
  // invocation, so its cost grows with the splat's area, and points are cheaper for
  // big voxels — but they look worse: an isosurface fly-in at tolerance 4 took 120 ms
  // a frame all compute and 78 ms with points over 3 px, yet fv-bench measured 2.6-3.2
  // dB less at 4 px (isosurface 26.2 -> 23.0, scan 32.5 -> 29.9), losing to
  // meshopt_simplify. So by default every voxel is a compute splat.
  float computeSplatMaxPx = std::numeric_limits<float>::infinity();
  // Leaf triangles facing away from the eye are not drawn (for every instance; a
  // scene can ask it per instance, InstanceSettings::cullBackFaces). Only for closed,
  // consistently wound models seen from outside (isosurfaces, solids): an open sheet
  // loses its back, and from inside a closed model one sees through it. Triangles
  // are drawn two-sided otherwise, and on llvmpipe leaf-heavy frames pay for the
  // hidden half: 1M-triangle models at framing (all leaves) 1.45-1.75x faster culled.
  bool cullBackFaces = false;
  // Leaf triangles in clusters (fv/format/LeafClusters.h), and compute-splat voxels
  // in clusters (VoxelClusters.h), that the last frame's depth buffer hid are not
  // drawn; the end of the frame tests them against this frame's depth and draws the
  // ones that show after all, so the picture is the same. The node-level occlusion
  // queries cull whole nodes; this culls inside the nodes they let through. Needs
  // one depth read-back per frame; off with multisampling.
  bool clusterCulling = true;
  // A leaf is drawn at its coarsest level (fv/build/LeafSimplifier.h) whose deviation
  // from the leaf projects to at most this share of the tolerance; 0: always the leaf
  // itself. A level keeps the leaf's vertex normals, so what it loses first is the
  // shading of sub-pixel relief, not the shape: fv-bench at 1 px on the 10M models,
  // share 0 / 0.1 / 0.25, isosurface 35.36 / 35.19 / 34.61 dB with 2.81 / 1.75 / 1.48M
  // primitives, scan 36.93 / 36.82 / 35.95 dB with 2.26 / 0.98 / 0.85M. 0.1 keeps
  // within 0.2 dB of the leaves.
  float leafLodError = 0.1f;
  // A level's triangles must also be no larger on screen than this many tolerances
  // (mean edge): 1.5 is an equilateral triangle of about a voxel face's area, so
  // normals and colours interpolated across it are averaged over no more than a
  // voxel averages them, and a flat patch, whose levels deviate by nothing, is still
  // drawn whole close up. Coarser pays in the shading of relief: fv-bench at 1 px on
  // the 10M models, share / edge 0.1 / 1.5 (the defaults), 0.25 / 2, 1 / 3:
  // isosurface 35.19 / 33.40 / 28.55 dB with 1.75 / 1.04 / 0.65M primitives, scan
  // 36.82 / 35.48 / 35.29 dB with 0.98 / 0.70 / 0.59M (README, "Leaf levels").
  float leafLodEdge = 1.5f;
  // The refiner asks whether the oldest occlusion query has its answer after every
  // node, but asking about a query the driver has not been given yet makes it flush
  // what was drawn so far (Mesa's llvmpipe does, as do most drivers on the first
  // ask). After every node that cut the frame into ~1000 flushes, and on llvmpipe
  // each ends a scene: binning and rasterizing stop taking turns in parallel. So such
  // a query is only asked about once this many primitives (triangles, points, 64 a
  // box) were drawn since the last flush; until then it counts as not answered yet,
  // as on a GPU still busy with it. 0: ask every time. Measured on the 10M
  // isosurface's framing orbit: 0 / 16K / 64K / 256K gave 389 / 396 / 330 / 302 ms,
  // 429 flushes a frame at 0, 14 at 256K, the same nodes culled within 6%.
  std::uint32_t queryBatch = 262144;
  bool classColors = false; // red K2, yellow K1, white triangles (paper Fig. 5)
  bool showBoxes = false;   // outline the boxes of drawn nodes
  std::uint64_t gpuBudgetBytes = 512ull << 20;
  std::uint64_t uploadBytesPerFrame = 48ull << 20;
  // Where the GPU cache's pages are made (GpuArena): null, on the render thread when
  // needed, stalling that frame; else on this context by a worker, ahead of need,
  // while the nodes that would need a page not yet made wait a frame. Must outlive
  // the renderer.
  SharedGlContext* pageContext = nullptr;
  Lighting lighting;
};

// A node's payload in the GPU arena. The block is freed when the last reference
// goes, not at eviction: a node queued for the splat pass stays valid until drawn.
struct GpuNode {
  GpuArena* arena = nullptr;
  ArenaBlock block;
  bool leaf = false;
  LeafView leafView;
  LeafClusterList clusters[1 + kMaxLeafLods];  // leaves: per level (NodeData::clusters)
  VoxelClusterList voxelClusters;              // inner nodes
  std::size_t clusterCount(int level = 0) const {
    if (!leaf) return voxelClusters ? voxelClusters->size() : 0;
    return clusters[level] ? clusters[level]->size() : 0;
  }
  InnerView innerView;
  GpuNode() = default;
  GpuNode(const GpuNode&) = delete;
  GpuNode& operator=(const GpuNode&) = delete;
  ~GpuNode() {
    if (arena) arena->release(block);
  }
};

struct RendererFrameStats {
  std::uint64_t uploads = 0, uploadedBytes = 0, refusedUploads = 0;
  std::uint64_t noRoomUploads = 0;  // of the refused, those the GPU cache had no room for (LruCache.h)
  std::uint64_t deferredUploads = 0;  // of the refused, those a later frame takes (the per-frame budget, a page being made)
  std::uint64_t splatFlushes = 0;
  std::uint64_t pointNodes = 0;  // voxel nodes drawn as GL_POINTS (over computeSplatMaxPx, or the points path)
  // Cluster culling: leaf triangles and voxels (K1a, K1b, K2) of the cut not drawn at
  // all (their clusters were hidden), clusters drawn at the end of the frame (hidden
  // last frame, showing now), and the clusters tested.
  std::uint64_t culledTriangles = 0, lateClusters = 0, testedClusters = 0;
  std::uint64_t culledVoxels[3] = {0, 0, 0};
  // Of the clusters left out (last frame's test hid them), the share found showing:
  // how well the last frame predicted this one.
  double clusterMissRate = 0.0;
  double clusterTestMs = 0.0;  // the end-of-frame test on the CPU: read-back, pyramid, tests (not the late draws)
  // Leaf triangles of the cut left out because a coarser level of their leaf was drawn.
  std::uint64_t lodSkippedTriangles = 0;
  std::uint64_t lodLeaves = 0;  // leaves drawn at a coarser level
  // Asks about occlusion queries the driver had not been given yet, which made it
  // flush what was drawn so far (see RendererOptions::queryBatch).
  std::uint64_t queryFlushes = 0;
  // Cluster culling: nodes drawn whole for want of last frame's test of them (new
  // to the cut, hidden or at another level last frame), and their primitives.
  std::uint64_t wholeNodes = 0, wholePrimitives = 0;
  // Nodes without last frame's test whose clusters were tested when drawn, against
  // last frame's depth as that frame's camera saw them.
  std::uint64_t predictedNodes = 0;
  CacheStats gpu;
};

class ForestRenderer final : public RefineBackend {
 public:
  // Needs a current GL 4.5 context.
  ForestRenderer(NodeStore& store, const RendererOptions& options);
  ~ForestRenderer() override;

  RendererOptions& options() { return mOptions; }
  LruCache<GpuNode>& gpuCache() { return *mGpu; }
  // Bytes of GL buffer the GPU cache has allocated (pages), used or not.
  std::uint64_t gpuAllocatedBytes() const;

  // Clears the target and sets the camera; `nearPlane` for the reversed-Z projection.
  void beginFrame(RenderTarget& target, const FrameCamera& camera, const std::vector<RenderInstance>& instances,
                  double nearPlane);
  // Resolves pending splats, draws overlays; returns this frame's figures.
  RendererFrameStats endFrame();
  // Draws a list of nodes without refining or querying (freeze mode).
  // Draws a frozen cut; returns how many of its nodes are no longer in the caches
  // (not drawn).
  std::size_t drawItems(const std::vector<DrawItem>& items);

  bool resident(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) override;
  bool available(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) override;
  void request(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, float priority) override;
  std::uint32_t draw(const RenderInstance& inst, const DrawItem& item, bool query) override;
  std::uint32_t queryBox(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node) override;
  bool heldBack(std::uint32_t query) const override;
  bool holdingBack() const override;
  bool queryReady(std::uint32_t query) override;
  std::uint64_t queryResult(std::uint32_t query) override;
  void flush() override;

 private:
  // draw() once the node is on the GPU.
  std::uint32_t drawUploaded(const RenderInstance& inst, const DrawItem& item, const std::shared_ptr<GpuNode>& g, bool query);
  struct TreeFrame {
    std::uint32_t splatTransform;  // index in the splat pass's transform table
    glm::mat4 mvp, modelView;
    glm::vec3 eyeLocal, sunLocal;
    float pixelScale;
    float quantStep;
    bool mirrored;
    bool cullBackFaces;  // the renderer's option or the instance's
  };
  const TreeFrame& treeFrame(std::uint32_t instance, const RenderInstance& inst, std::uint32_t tree);
  std::shared_ptr<GpuNode> upload(const RenderInstance& inst, std::uint32_t tree, std::uint32_t node, bool force);
  void setCommon(GlProgram& p, const TreeFrame& f, const NodeRecord& r);  // per node
  void drawVoxelsWithPoints(const TreeFrame& f, const NodeRecord& r, const GpuNode& g);
  // The leaf's triangles at `level`, or only that level's clusters `select` flags.
  void drawLeaf(const TreeFrame& f, const GpuNode& g, const std::uint8_t* select, int level);
  // A node's primitives: a voxel node's voxels, a leaf's triangles at `level`.
  static std::uint64_t primitives(const NodeRecord& r, const GpuNode& g, int level);
  // The coarsest level of the leaf within RendererOptions::leafLodError and leafLodEdge.
  int leafLevel(const TreeFrame& f, const DrawItem& item, const GpuNode& g) const;
  // Cluster culling (RendererOptions::clusterCulling): which clusters of a node drawn
  // now to draw (null: all), the node kept for the end-of-frame test against the
  // frame's depth, which draws those left out that show after all.
  const std::uint8_t* selectClusters(std::uint32_t instance, const RenderInstance& inst, const DrawItem& item,
                                     const TreeFrame& f, const std::shared_ptr<GpuNode>& g, int level = 0);
  void cullClusters();
  struct ClusterDraw;
  // What the tests of one node's clusters share: its tree seen through `frame` (the
  // frame mPyramid is of) and, for voxel clusters, the node's box in the steps of
  // their bounds and how far a splat reaches past its voxel.
  struct ClusterSpace {
    const TreeFrame* frame;
    glm::vec3 boxLo, boxStep, pad;
    float marginPx, depthSlack;
  };
  ClusterSpace clusterSpace(const NodeRecord& r, const TreeFrame& f) const;
  // Whether cluster `c` of `d` can show in front of mPyramid's depth.
  bool clusterShows(const ClusterDraw& d, std::size_t c, const ClusterSpace& s) const;
  // For a node drawn without last frame's test of it: tests its clusters against last
  // frame's depth now (into its state's `visible`); false when there is no such depth.
  bool predictClusters(ClusterDraw& d);
  // A splat-pass node's scale argument (SplatRasterizer::add): the instance's scale.
  float instanceScale(const TreeFrame& f) const { return static_cast<float>(f.pixelScale / mCamera.focalPx); }
  GLuint takeQuery();
  // queryBatch: ends query `q`, noting how much work was drawn before it; whether
  // asking about `q` makes the driver flush (it ended after the last flush); notes
  // that asking did.
  void endQuery(GLuint q);
  bool unflushed(GLuint q) const;
  void flushed();
  // Marks the "queries" of compute-splat nodes: their slot in the splat pass's
  // visibility flags, not GL query names (Mesa and the drivers number those from 1
  // up; the bit keeps the two apart).
  static constexpr std::uint32_t kHeldQuery = 0x80000000u;
  std::uint32_t instanceIndex(const RenderInstance& inst) const;

  NodeStore& mStore;
  RendererOptions mOptions;
  std::unique_ptr<GpuArena> mArena;
  std::unique_ptr<LruCache<GpuNode>> mGpu;
  std::unique_ptr<SplatRasterizer> mSplats;
  GlProgram mK1, mK2, mLeaf, mBox;
  GLuint mVaoK1 = 0, mVaoK2 = 0, mVaoLeaf = 0, mVaoBox = 0, mBoxBuffer = 0;
  std::vector<GLuint> mFreeQueries;
  // queryBatch: primitives drawn (ever; a box query counts 64), how many of them the
  // driver was last made to flush, and per query name the count when it ended.
  std::uint64_t mDrawnWork = 0, mFlushedWork = 0;
  std::vector<std::uint64_t> mQueryWork;
  // Cluster culling: per node drawn (and instance), what the last test found.
  struct ClusterKey {
    std::uint64_t node;
    std::uint32_t instance;
    bool operator==(const ClusterKey&) const = default;
  };
  struct ClusterKeyHash {
    std::size_t operator()(const ClusterKey& k) const { return std::hash<std::uint64_t>()(k.node * 0x9E3779B97F4A7C15ull ^ k.instance); }
  };
  struct ClusterState {
    std::uint64_t frame = 0;            // the frame that drew the node last (its end tested `visible`)
    int level = 0;                      // a leaf's level that frame drew (whose clusters `visible` flags)
    std::vector<std::uint8_t> visible;  // per cluster; until this frame's test, what it draws
  };
  // A drawn node's end-of-frame test: where its late flags start in mLateSelect, and
  // what it found.
  struct ClusterTest {
    std::size_t lateOffset = 0;
    std::uint64_t culledTriangles = 0, culledVoxels[3] = {0, 0, 0}, late = 0, predictedHidden = 0;
  };
  struct ClusterDraw {
    // Not a reference that would keep the node's GPU block: under GPU budget
    // pressure later nodes of the frame must be able to take its place.
    std::weak_ptr<GpuNode> node;
    LeafClusterList clusters;  // the node's, for the test (which needs no GPU block)
    VoxelClusterList voxelClusters;
    std::uint32_t instance, tree, nodeIndex;
    bool leaf;               // triangle clusters, else voxel clusters (splat pass)
    int level;               // a leaf's level (GpuNode::clusters)
    bool partial;            // drew only the clusters ClusterState::visible flags (else all)
    const TreeFrame* frame;  // in mTreeFrames, which holds it until the next frame
    ClusterState* state;
    ClusterTest test{};      // filled at the frame's end
    std::size_t count() const { return leaf ? clusters->size() : voxelClusters->size(); }  // at least 2
  };
  std::unordered_map<ClusterKey, ClusterState, ClusterKeyHash> mClusterStates;
  std::vector<ClusterDraw> mClusterDraws;
  std::vector<float> mDepth;
  DepthPyramid mPyramid;
  std::uint64_t mPyramidFrame = 0;  // the frame whose depth mPyramid holds
  std::vector<GLsizei> mRangeCounts;
  std::vector<const void*> mRangeOffsets;
  std::vector<std::uint8_t> mLateSelect;
  std::uint64_t mFrameNumber = 0;
  // Frame state.
  RenderTarget* mTarget = nullptr;
  FrameCamera mCamera;
  glm::dmat4 mProjection{1.0};
  double mNearPlane = 1e-3;
  const std::vector<RenderInstance>* mInstances = nullptr;
  std::unordered_map<std::uint64_t, TreeFrame> mTreeFrames, mLastTreeFrames;  // this frame's, the last one's
  std::uint64_t mUploadLeft = 0;
  RendererFrameStats mFrame;
  std::vector<std::pair<std::uint32_t, DrawItem>> mBoxesToShow;
};

// Infinite reversed-Z projection for a zero-to-one clip range (glClipControl):
// depth = near / distance, 1 at the near plane, 0 at infinity.
glm::dmat4 reversedZProjection(double fovYDeg, double aspect, double nearPlane);

}  // namespace fv
