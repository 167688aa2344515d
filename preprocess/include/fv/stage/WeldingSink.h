#pragma once
// Smooth normals for a soup, whose faces share no vertex (STL): the corners at one
// position are taken for one vertex, and each gets the crease normal of
// CreaseNormals.h over the faces there (weighted by their angles at the corner), so
// a scan saved as STL is lit smooth, and its leaves weld (LeafBuilder welds by
// position, normal and colour) and so simplify, while a CAD part keeps its edges.
// Positions are compared as staged (floats relative to the origin), exactly, -0 as 0.
// A welded corner also takes its group's colour (its first face's) when its own is
// within kColourWeld of it in every channel: a coloured STL's facets, each of its own
// 15-bit colour, differ by a step or two across a scan's surface, and corners that
// differed so did not weld in the leaves either; distinct colours (a CAD model's
// parts) stay apart.
//
// A reader runs through it twice: the first pass only gathers each face at its
// corners (nothing reaches `out` but the origin's anchor and warnings), the second
// passes every triangle, rejected face and vertex count on, with those normals at the
// corners that came without one (kNoNormal). A corner with a normal of its own (an
// OBJ face with `vn`s among the soup) keeps it and is not counted. A face of no
// area, or at a non-finite position, goes on as it came (the stager drops it), as
// does a corner the first pass did not see (the file changed between the passes).
//
// Memory: 16 bytes a slot of the position table, at most 70% full, and 20 bytes a
// group (one a position, four where the surface creases): about 45-70 bytes per
// distinct position, held until the sink is gone.

#include <fv/stage/CreaseNormals.h>
#include <fv/stage/TriangleSink.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace fv {

// Colours whose channels differ by at most this much are one colour to a weld: three
// steps of STL's five bits a channel.
inline constexpr int kColourWeld = 24;

class WeldingSink final : public TriangleSink {
 public:
  explicit WeldingSink(TriangleSink& out);

  // Ends the first pass: from here on everything goes on to `out`.
  void beginSecondPass() { mSecondPass = true; }
  std::uint64_t positions() const { return mPositions; }
  std::uint64_t bytes() const;

  void anchor(const glm::dvec3& p) override { mOut.anchor(p); }
  glm::dvec3 origin() const override { return mOut.origin(); }
  void addTriangle(const StageVertex& a, const StageVertex& b, const StageVertex& c) override;
  void addRejectedFace(DropReason reason) override {
    if (mSecondPass) mOut.addRejectedFace(reason);
  }
  void addInputVertices(std::uint64_t count) override {
    if (mSecondPass) mOut.addInputVertices(count);
  }
  // Said in either pass: a texture that fails in the first is not tried (nor said)
  // again in the second; the stager says each warning once.
  void warn(const std::string& message) override { mOut.warn(message); }

 private:
  struct Slot {
    std::uint32_t key[3];
    std::uint32_t groups;  // kEmpty, or the first group's index, kWide set for four groups
  };
  static constexpr std::uint32_t kEmpty = 0xFFFFFFFFu;
  static constexpr std::uint32_t kWide = 0x80000000u;
  static constexpr unsigned kChunkBits = 16;  // groups are allocated 64K (1 MB) at a time

  Slot* find(const float p[3], bool insert);
  void grow();
  NormalGroup* group(std::uint32_t index) { return &mChunks[index >> kChunkBits][index & ((1u << kChunkBits) - 1)]; }
  // A group's colour, its first face's corner's (0 before one came).
  std::uint32_t& colour(std::uint32_t index) { return mColours[index >> kChunkBits][index & ((1u << kChunkBits) - 1)]; }
  std::uint32_t allocate(int count);
  void gather(const float p[3], const glm::vec3& area, std::uint32_t rgba);

  TriangleSink& mOut;
  bool mSecondPass = false;
  std::vector<Slot> mSlots;
  std::uint64_t mPositions = 0;
  std::vector<std::unique_ptr<NormalGroup[]>> mChunks;
  std::vector<std::unique_ptr<std::uint32_t[]>> mColours;  // a chunk for each of mChunks
  std::uint64_t mGroupsUsed = 0;
};

// Runs a reader's pass twice through a WeldingSink in front of `*sink` (the reader's
// own sink pointer, pointing at it meanwhile): once to gather, once to emit.
template <class Pass>
void throughWeldingSink(TriangleSink*& sink, Pass&& pass) {
  WeldingSink weld(*sink);
  TriangleSink* const out = std::exchange(sink, &weld);
  struct Restore {
    TriangleSink*& sink;
    TriangleSink* out;
    ~Restore() { sink = out; }
  } restore{sink, out};
  pass();
  weld.beginSecondPass();
  pass();
}

// Whether a mesh read by index is a soup, whose faces share no vertex (as naive
// marching cubes writes them), so that its normals by index would be flat: counted
// as the readers add faces to their vertices' normals, a corner at a vertex no face
// had used counts as a first. Four corners in five are firsts in a soup, one in six
// in a mesh; vertices no face uses do not count.
struct SoupCount {
  std::uint64_t corners = 0, firsts = 0;
  void add(bool first) {
    ++corners;
    firsts += first;
  }
  bool soup() const { return corners > 0 && 5 * firsts >= 4 * corners; }
};

}  // namespace fv
