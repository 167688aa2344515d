#include <fv/format/ForestManifest.h>

#include <fv/core/Error.h>
#include <fv/core/ReadFile.h>
#include <fv/core/Text.h>
#include <fv/format/Checksum.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace fv {
namespace {

using Json = nlohmann::json;

constexpr std::size_t kMaxManifestDepth = 64;

Json vec(const glm::dvec3& v) { return Json::array({v.x, v.y, v.z}); }

glm::dvec3 toVec(const Json& j) {
  if (!j.is_array() || j.size() != 3) throw Error("expected [x, y, z]");
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

std::uint32_t contentCrc(Json j) {
  j.erase("content_crc32c");
  const std::string s = j.dump();
  return crc32c(s.data(), s.size());
}

// A count, size or checksum: a whole number that fits its field. nlohmann's get<>
// would take 3.7 as 3 and -1 as 4294967295.
template <class T>
T whole(const Json& j, const char* key) {
  const Json& v = j.at(key);
  if (!v.is_number_unsigned() || v.get<std::uint64_t>() > std::numeric_limits<T>::max())
    throw Error(std::string("'") + key + "' must be a whole number from 0 to " + std::to_string(std::numeric_limits<T>::max()));
  return v.get<T>();
}

// A file name inside the forest directory: no separators, no "..".
std::string safeName(const Json& j) {
  std::string s = j.get<std::string>();
  if (s.empty() || s.find('/') != std::string::npos || s.find('\\') != std::string::npos || s == "." || s == "..")
    throw Error("bad file name '" + s + "'");
  return s;
}

}  // namespace

std::string manifestToJson(const ForestManifest& m) {
  Json j;
  j["format"] = kManifestFormat;
  j["version"] = m.version;
  Json sources = Json::array();
  for (const auto& s : m.sources) sources.push_back({{"path", s.path}, {"bytes", s.bytes}, {"crc32c", s.crc32c}});
  j["sources"] = sources;
  const BuildParams& p = m.params;
  j["build"] = {{"leaf_tris", p.leafTris}, {"voxels", p.voxels}, {"rays", p.rays}, {"theta_max_deg", p.thetaMaxDeg},
                {"chunk_tris", p.chunkTris}, {"seed", p.seed}, {"occlusion", p.occlusion}};
  if (m.choices.known) {
    j["build"]["strips"] = m.choices.strips;
    j["build"]["leaf_levels"] = m.choices.leafLevels;
    j["build"]["stl_facet_normals"] = m.choices.stlFacetNormals;
  }
  j["input_triangles"] = m.inputTriangles;
  j["input_vertices"] = m.inputVertices;
  j["bounds"] = {{"min", vec(m.boundsMin)}, {"max", vec(m.boundsMax)}};
  Json trees = Json::array();
  for (const auto& t : m.trees)
    trees.push_back({{"index", t.index},
                     {"idx", t.idxFile},
                     {"dat", t.datFile},
                     {"origin", vec(t.origin)},
                     {"bounds", {{"min", vec(t.boundsMin)}, {"max", vec(t.boundsMax)}}},
                     {"nodes", t.nodes},
                     {"leaves", t.leaves},
                     {"levels", t.levels},
                     {"triangles", t.triangles},
                     {"voxels", {{"k1a", t.voxels[0]}, {"k1b", t.voxels[1]}, {"k2", t.voxels[2]}}},
                     {"idx_bytes", t.idxBytes},
                     {"dat_bytes", t.datBytes},
                     {"idx_crc32c", t.idxCrc32c},
                     {"quant_step", t.quantStep}});
  j["trees"] = trees;
  j["content_crc32c"] = contentCrc(j);
  return j.dump(2) + "\n";
}

ForestManifest manifestFromJson(const std::string& text, const std::string& name) {
  // JSON text holds no NUL byte: a manifest padded with them is damaged.
  if (text.find('\0') != std::string::npos) throw errorInFile(name, "not a farvoxels forest manifest (binary data)");
  // A manifest nests four deep; its checksum's dump() recurses through whatever it holds.
  if (jsonNestingDepth(text) > kMaxManifestDepth)
    throw errorInFile(name, "not a farvoxels forest manifest (nested more than " + std::to_string(kMaxManifestDepth) + " deep)");
  Json j;
  try {
    j = Json::parse(text);
  } catch (const std::exception& e) {
    throw errorInFile(name, "not valid JSON: " + plainJsonError(e.what()));
  }
  try {
    if (!j.is_object() || j.value("format", "") != kManifestFormat) throw Error("not a farvoxels forest manifest");
    if (!j.contains("content_crc32c") || whole<std::uint32_t>(j, "content_crc32c") != contentCrc(j))
      throw Error("content checksum mismatch (the file was changed or damaged)");
    ForestManifest m;
    m.version = whole<std::uint32_t>(j, "version");
    if (m.version != 1) throw Error("unsupported forest version " + std::to_string(m.version));
    for (const auto& s : j.at("sources"))
      m.sources.push_back({s.at("path").get<std::string>(), whole<std::uint64_t>(s, "bytes"), whole<std::uint32_t>(s, "crc32c")});
    const Json& b = j.at("build");
    m.params.leafTris = whole<std::uint32_t>(b, "leaf_tris");
    m.params.voxels = whole<std::uint32_t>(b, "voxels");
    m.params.rays = whole<std::uint32_t>(b, "rays");
    m.params.thetaMaxDeg = b.at("theta_max_deg").get<double>();
    m.params.chunkTris = whole<std::uint64_t>(b, "chunk_tris");
    m.params.seed = whole<std::uint64_t>(b, "seed");
    m.params.occlusion = b.at("occlusion").get<bool>();
    // An earlier release's forest has none of the three; a forest has all or none.
    const int choices = int(b.contains("strips")) + int(b.contains("leaf_levels")) + int(b.contains("stl_facet_normals"));
    if (choices != 0 && choices != 3) throw Error("'build' names some of strips, leaf_levels, stl_facet_normals but not all");
    if (choices == 3) {
      m.choices.known = true;
      m.choices.strips = b.at("strips").get<bool>();
      m.choices.leafLevels = b.at("leaf_levels").get<bool>();
      m.choices.stlFacetNormals = b.at("stl_facet_normals").get<bool>();
    }
    m.inputTriangles = whole<std::uint64_t>(j, "input_triangles");
    m.inputVertices = whole<std::uint64_t>(j, "input_vertices");
    m.boundsMin = toVec(j.at("bounds").at("min"));
    m.boundsMax = toVec(j.at("bounds").at("max"));
    for (const auto& t : j.at("trees")) {
      TreeInfo ti;
      ti.index = whole<std::uint32_t>(t, "index");
      ti.idxFile = safeName(t.at("idx"));
      ti.datFile = safeName(t.at("dat"));
      ti.origin = toVec(t.at("origin"));
      ti.boundsMin = toVec(t.at("bounds").at("min"));
      ti.boundsMax = toVec(t.at("bounds").at("max"));
      ti.nodes = whole<std::uint32_t>(t, "nodes");
      ti.leaves = whole<std::uint32_t>(t, "leaves");
      ti.levels = whole<std::uint32_t>(t, "levels");
      ti.triangles = whole<std::uint64_t>(t, "triangles");
      ti.voxels[0] = whole<std::uint64_t>(t.at("voxels"), "k1a");
      ti.voxels[1] = whole<std::uint64_t>(t.at("voxels"), "k1b");
      ti.voxels[2] = whole<std::uint64_t>(t.at("voxels"), "k2");
      ti.idxBytes = whole<std::uint64_t>(t, "idx_bytes");
      ti.datBytes = whole<std::uint64_t>(t, "dat_bytes");
      ti.idxCrc32c = whole<std::uint32_t>(t, "idx_crc32c");
      ti.quantStep = t.at("quant_step").get<double>();
      if (ti.index != m.trees.size()) throw Error("trees out of order");
      // Cache keys give a tree 16 bits (nodeKey): tree 65536 would be tree 0's.
      if (m.trees.size() >= 65536) throw Error("more than 65536 trees (rebuild with a larger --chunk-tris)");
      m.trees.push_back(std::move(ti));
    }
    // The forest's box holds its trees' (each checked against its index on open),
    // and a forest of kept triangles has trees.
    if (m.trees.empty() && m.inputTriangles > 0)
      throw Error("no trees, but " + std::to_string(m.inputTriangles) + " input triangles");
    for (int a = 0; a < 3; ++a)
      if (!(m.boundsMin[a] <= m.boundsMax[a]) || !std::isfinite(m.boundsMin[a]) || !std::isfinite(m.boundsMax[a]))
        throw Error("bad bounds");
    const glm::dvec3 e = m.boundsMax - m.boundsMin;
    const double slack = 1e-6 * std::max({e.x, e.y, e.z, 1e-30});
    for (const TreeInfo& t : m.trees)
      for (int a = 0; a < 3; ++a)
        if (t.boundsMin[a] < m.boundsMin[a] - slack || t.boundsMax[a] > m.boundsMax[a] + slack)
          throw Error("tree " + std::to_string(t.index) + " lies outside the forest's bounds");
    return m;
  } catch (const Error& e) {
    throw errorInFile(name, e.what());
  } catch (const std::exception& e) {
    throw errorInFile(name, "bad manifest field: " + plainJsonError(e.what()));
  }
}

ForestManifest readManifest(const std::filesystem::path& forestDir) {
  const std::filesystem::path p = forestDir / kManifestName;
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) throw errorInFile(p.string(), "cannot open (not a complete forest?)");
  return manifestFromJson(readSmallFile(p), p.string());
}

bool isForestDirectory(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(dir / kManifestName, ec)) return false;
  try {
    const Json j = Json::parse(readSmallFile(dir / kManifestName), nullptr, false);
    return j.is_object() && j.value("format", "") == kManifestFormat;
  } catch (const std::exception&) {
    return false;  // unreadable or over 64 MB: no manifest of ours
  }
}

std::filesystem::path enclosingForest(const std::filesystem::path& path) {
  std::error_code ec;
  // Resolved: "../x.png" from inside a forest is beside it, not in it.
  for (std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec).parent_path();
       !p.empty(); p = p.parent_path()) {
    if (isForestDirectory(p)) return p;
    if (p == p.root_path()) break;
  }
  return {};
}

void refuseInsideForest(const std::filesystem::path& output, bool directory) {
  if (directory && isForestDirectory(output)) throw errorInFile(output.string(), "is a forest; write it elsewhere");
  if (const std::filesystem::path f = enclosingForest(directory ? output / "file" : output); !f.empty())
    throw errorInFile(output.string(), "is inside the forest " + f.string() + "; write it elsewhere");
}

}  // namespace fv
