// Reads of a node's streams from a GPU-cache page (fv/render/GpuArena.h) bound as
// shader storage at binding 2, at byte offsets (the payload layouts of
// fv/format/PayloadCodec.h: streams 4-byte aligned).
layout(std430, binding = 2) readonly buffer Page { uint words[]; };

uint readU16(uint byteOffset) {
  uint w = words[byteOffset >> 2];
  return (byteOffset & 2u) != 0u ? (w >> 16) : (w & 0xFFFFu);
}
// unorm16 x 3 (voxel position in the node box) -> [0,1]^3
vec3 readUnorm16x3(uint byteOffset) {
  return vec3(readU16(byteOffset), readU16(byteOffset + 2u), readU16(byteOffset + 4u)) / 65535.0;
}
// snorm16 x 2 (octahedral normal), as GL's normalized GL_SHORT
vec2 readSnorm2(uint byteOffset) {
  uint w = words[byteOffset >> 2];
  return max(vec2(float(int(w << 16) >> 16), float(int(w) >> 16)) / 32767.0, vec2(-1.0));
}
vec4 readUnorm4(uint byteOffset) { return unpackUnorm4x8(words[byteOffset >> 2]); }
