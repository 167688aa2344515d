#pragma once
// A leaf's streams coded by meshoptimizer's vertex and index codecs before zstd
// (kNodeMeshCoded, format version 4). zstd sees the raw streams as bytes; the codecs
// know them as vertices and triangles: positions, normals and colours coded as deltas
// from the vertex before (vertices are in about first-use order, so neighbours), each
// triangle list as edges and vertices shared with the triangles just before. The
// scan's and the isosurface's 10M leaves come out a third smaller than zstd over
// byte planes, the assembly's a sixth, and decode (and validate) at about 500 MB/s a
// core on the I/O workers. Nothing of the raw payload changes: the caches and the GPU
// see what they saw before.
//
// Coded, inside the zstd frame: the leaf's LeafPayloadHeader as it is; the smallest
// grid coordinate of its vertices per axis (u32[3]); the coded sizes (u32[5]) of
// positions (12-byte vertices: x, y, z less that corner), normals, colours (4-byte
// vertices), the leaf's own indices (the index codec for a list, the sequence codec
// for a strip) and its coarser levels' (one list, all levels one after the other;
// 0 bytes when none); then those five, back to back.

#include <fv/format/ForestFormat.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fv {

// Each triangle of `list` with its vertices rotated (winding and triangle order kept)
// as the index codec gives it back: the codec turns a triangle to start at an edge it
// shares with one before, and a list turned that way comes back as it went in. The
// builder turns a leaf's own list and its levels' (each as one list), so that coding
// them loses nothing.
void rotateTrianglesAsCoded(std::vector<std::uint32_t>& list);

// The same for a raw leaf payload that record `r` describes (an older builder's leaf,
// repacked): its own list (a strip stays as it is) and its levels' turned in place.
// Nothing else changes; a payload that does not match `r` is left as it is.
void rotateLeafPayloadAsCoded(const NodeRecord& r, std::vector<std::uint8_t>& raw);

// `raw`, a leaf payload its record `r` describes (counts and flags), coded; empty when
// it has no vertices, does not match `r`, is larger coded, or would not come back
// byte for byte (a list the builder did not turn, a position off the leaf grid).
std::vector<std::uint8_t> codeLeafMesh(const NodeRecord& r, const std::vector<std::uint8_t>& raw);

// `coded` back into `raw` (rawPayloadBytes(r) bytes, zeroed by the caller: the
// padding stays zero). Checks the coded sizes against `size` and every position
// against the grid; "" or what is wrong. Indices are not checked against the vertex
// count here: validateLeafPayload does that, as for any payload.
std::string decodeLeafMesh(const NodeRecord& r, const std::uint8_t* coded, std::size_t size, std::uint8_t* raw);

}  // namespace fv
