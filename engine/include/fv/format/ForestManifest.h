#pragma once
// forest.json: what a forest is built from and with, its trees and their files.
// The JSON carries its own checksum ("content_crc32c", over the canonical dump of
// everything else), so a changed digit is caught like a flipped payload byte. A
// forest loads only if forest.json is present, parses, checks, and names files that
// exist with the sizes and index CRCs it records.

#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fv {

inline constexpr const char* kManifestName = "forest.json";
inline constexpr const char* kManifestFormat = "farvoxels-forest";

struct SourceFile {
  std::string path;
  std::uint64_t bytes = 0;
  std::uint32_t crc32c = 0;
};

struct BuildParams {
  std::uint32_t leafTris = 8192;
  std::uint32_t voxels = 16384;
  std::uint32_t rays = 262144;
  double thetaMaxDeg = 0.5;
  std::uint64_t chunkTris = 16000000;
  std::uint64_t seed = 1;
  bool occlusion = true;
};

// How the leaves were made, beyond BuildParams: recorded since format version 4's
// releases; `known` is false for a forest an earlier release built, which said nothing.
struct BuildChoices {
  bool known = false;
  bool strips = true;           // leaf triangles as strips where smaller (fv-build --no-strips)
  bool leafLevels = true;       // coarser levels of the leaves (--no-leaf-levels)
  bool stlFacetNormals = false; // STL facets lit flat by their own normals (--stl-facet-normals)
};

struct TreeInfo {
  std::uint32_t index = 0;
  std::string idxFile, datFile;
  glm::dvec3 origin{0.0};
  glm::dvec3 boundsMin{0.0}, boundsMax{0.0};  // world
  std::uint32_t nodes = 0, leaves = 0, levels = 0;
  std::uint64_t triangles = 0;  // in leaves, after clipping
  std::uint64_t voxels[3] = {0, 0, 0};
  std::uint64_t idxBytes = 0, datBytes = 0;
  std::uint32_t idxCrc32c = 0;
  double quantStep = 0.0;
};

struct ForestManifest {
  std::uint32_t version = 1;
  std::vector<SourceFile> sources;
  BuildParams params;
  BuildChoices choices;
  std::uint64_t inputTriangles = 0;  // kept after staging and de-duplication
  std::uint64_t inputVertices = 0;   // vertices of the input meshes
  glm::dvec3 boundsMin{0.0}, boundsMax{0.0};
  std::vector<TreeInfo> trees;
};

std::string manifestToJson(const ForestManifest& m);
// Parses and checks the self-checksum and every field; throws fv::Error naming `name`.
ForestManifest manifestFromJson(const std::string& text, const std::string& name);
// Reads DIR/forest.json.
ForestManifest readManifest(const std::filesystem::path& forestDir);
// Whether `dir` holds a forest: a forest.json that says it is a farvoxels manifest
// (damaged or not), not merely some file of that name.
bool isForestDirectory(const std::filesystem::path& dir);
// The forest `path` would lie in: the nearest of its (resolved) parent directories
// that is one, or empty. An output there goes when that forest is rebuilt, and a
// rebuild refuses a forest holding files not its own.
std::filesystem::path enclosingForest(const std::filesystem::path& path);
// Throws fv::Error naming `output` when it lies inside a forest (enclosingForest);
// `directory`: `output` is a directory to write files in, so it may not be one either.
void refuseInsideForest(const std::filesystem::path& output, bool directory = false);

}  // namespace fv
