#pragma once
// glTF 2.0 reader (.gltf with its buffers beside it or as data URIs, and .glb), in
// place of Assimp, which held the whole model (about 340 bytes a triangle). The JSON
// is parsed whole (it is small: the geometry is in the buffers); the buffers are
// mapped from their files, not read, and the triangles staged straight from them,
// primitive by primitive, node by node, so what is held is the JSON, a data URI's
// decoded bytes, and the textures (TextureCache).
//
// What it reads: the default scene (`scene`, else the first; with no scenes, every
// root node; with no nodes, every mesh once, untransformed), its node hierarchy
// (`matrix` or translation, rotation, scale; a mirroring transform keeps the
// winding), triangle primitives (modes 4, 5 and 6, with or without indices; points
// and lines are counted as dropped faces), POSITION, NORMAL (else none: flat, as
// the specification asks), COLOR_0 (VEC3 or VEC4) and the base colour's TEXCOORD_n,
// in any component type the specification (and KHR_mesh_quantization) allows,
// sparse accessors too. Colour: baseColorFactor (KHR_materials_pbrSpecularGlossiness'
// diffuseFactor where the material has that extension) x the baseColorTexture's
// texel at the corner (bilinear; the sampler's wrap modes; KHR_texture_transform
// applied, turning counter-clockwise in v-down coordinates) x COLOR_0, as bytes (no
// sRGB conversion, as before); no material is glTF's default, white. Names in
// Latin-1 (not UTF-8) are read, their bytes as '?'.
//
// A glTF 1.0 file goes to Assimp, which reads that version, as does one that
// requires an extension not read here (Draco compression, which Debian's Assimp
// decodes; a technique). Errors: a scene with no triangle, malformed JSON, a
// reference to something that is not there, an accessor or view past the end of its
// buffer, an index past its vertices (Assimp dropped the triangle), a buffer file
// that is missing or shorter than it says, more than 2^20 elements of accessors
// without views (zeros) in all, and a node reached twice (its own ancestor, or a
// child of two); each names the file and what in it, on one line.

#include <fv/stage/TriangleSink.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace fv {

void readGltf(const std::filesystem::path& path, TriangleSink& sink);
// A .glb or a .gltf (told by the GLB magic) in memory; buffers and images it names
// by file are looked for beside `name`.
void readGltfMemory(const void* data, std::size_t size, const std::string& name, TriangleSink& sink);

}  // namespace fv
