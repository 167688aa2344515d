// fv-info NAME.fvf|URL [--verify] [--json]
// Describes a forest, on disk or on a web server; --verify checks every structural
// invariant and checksum (over HTTP, by reading every payload from the server).

#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/format/ForestFiles.h>
#include <fv/format/ForestManifest.h>
#include <fv/format/PayloadCodec.h>
#include <fv/io/DataSource.h>
#include <fv/io/Forest.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <algorithm>
#include <map>

namespace {

struct LevelRow {
  std::uint64_t nodes = 0, leaves = 0, prims[4] = {0, 0, 0, 0}, bytes = 0;
  std::uint64_t rawBytes = 0, compressed = 0;  // payloads as held decompressed; those stored compressed
  std::uint64_t meshCoded = 0, planes = 0;     // of those, leaves coded by meshoptimizer's codecs; as byte planes
};

// A leaf level (LeafSimplifier.h) over the leaves that have it.
struct LeafLevelRow {
  std::uint64_t leaves = 0, triangles = 0, fullTriangles = 0;
  double errorSum = 0.0;  // leaf-grid steps
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fv-info: describe and verify a farvoxels forest"};
  std::string dir;
  bool verify = false, json = false;
  app.add_option("forest", dir, "forest directory (NAME.fvf), or the http:// or https:// URL of one")->required();
  app.add_flag("--verify", verify, "check every structural invariant and every checksum; exit 1 at the first failure");
  app.add_flag("--json", json, "print JSON instead of a table");
  if (const auto status = fv::cli::parse(app, argc, argv, "fv-info")) return *status;
  try {
    // A local forest through the format's own checks (the messages fv-build's
    // users know); one on a server through the renderer's data access layer.
    fv::LocalForest local;
    std::shared_ptr<fv::Forest> remote;
    if (fv::isRemoteLocation(dir)) remote = fv::Forest::open(fv::openDataSource(dir));
    else local = fv::openLocalForest(dir);
    const fv::ForestManifest& m = remote ? remote->manifest() : local.manifest;
    const std::vector<fv::TreeIndex>& trees = remote ? remote->trees() : local.trees;
    const std::string where = remote ? remote->source().location() : dir;  // a URL's credentials as ***
    std::map<int, LevelRow> levels;
    LevelRow total;
    LeafLevelRow leafLevels[fv::kMaxLeafLods];
    for (const auto& t : trees)
      for (const auto& r : t.nodes) {
        for (int l = 0; l < fv::kMaxLeafLods && r.lodIndexCount[l]; ++l) {
          ++leafLevels[l].leaves;
          leafLevels[l].triangles += r.lodIndexCount[l] / 3;
          leafLevels[l].fullTriangles += r.count[3];
          leafLevels[l].errorSum += r.lodError[l];
        }
        LevelRow& row = levels[r.level];
        for (LevelRow* x : {&row, &total}) {
          ++x->nodes;
          x->leaves += (r.flags & fv::kNodeLeaf) ? 1 : 0;
          for (int c = 0; c < 4; ++c) x->prims[c] += r.count[c];
          x->bytes += r.payloadBytes;
          x->rawBytes += fv::rawPayloadBytes(r);
          x->compressed += (r.flags & fv::kNodeZstd) ? 1 : 0;
          x->meshCoded += (r.flags & fv::kNodeMeshCoded) ? 1 : 0;
          x->planes += (r.flags & fv::kNodePlanes) ? 1 : 0;
        }
      }
    // The index files' format versions, oldest first (each the oldest that holds its
    // tree: TreeIndex.h's oldestFormatVersionFor).
    std::string versions;
    std::vector<std::uint32_t> seen;
    for (const auto& t : trees)
      if (std::find(seen.begin(), seen.end(), t.header.version) == seen.end()) seen.push_back(t.header.version);
    std::sort(seen.begin(), seen.end());
    for (std::uint32_t v : seen) versions += (versions.empty() ? "" : ", ") + std::to_string(v);
    const std::uint64_t repositoryBytes = remote ? remote->repositoryBytes() : local.totalBytes();
    const double bytes = double(repositoryBytes);
    const double mbPerMv = m.inputVertices ? bytes / 1e6 / (double(m.inputVertices) / 1e6) : 0.0;
    std::string verified;
    if (verify) {
      if (remote) remote->verifyPayloads();
      else fv::verifyLocalForest(local);  // the indices opened above, not read again
      verified = "ok";
    }
    if (json) {
      nlohmann::json j;
      j["forest"] = where;
      j["trees"] = trees.size();
      j["format_versions"] = seen;
      j["input_triangles"] = m.inputTriangles;
      j["input_vertices"] = m.inputVertices;
      // As forest.json has them (an earlier release's forest without the choices).
      const nlohmann::json manifest = nlohmann::json::parse(fv::manifestToJson(m));
      for (const char* key : {"sources", "bounds", "build"}) j[key] = manifest.at(key);
      j["bytes"] = repositoryBytes;
      j["mb_per_million_input_vertices"] = mbPerMv;
      nlohmann::json lv = nlohmann::json::array();
      for (const auto& [level, row] : levels)
        lv.push_back({{"level", level}, {"nodes", row.nodes}, {"leaves", row.leaves}, {"k1a", row.prims[0]},
                      {"k1b", row.prims[1]}, {"k2", row.prims[2]}, {"triangles", row.prims[3]}, {"bytes", row.bytes}});
      j["levels"] = lv;
      j["nodes"] = total.nodes;
      j["payload_bytes"] = total.bytes;
      j["payload_raw_bytes"] = total.rawBytes;
      j["payloads_compressed"] = total.compressed;
      j["leaves_mesh_coded"] = total.meshCoded;
      j["leaves_as_byte_planes"] = total.planes;
      j["leaves"] = total.leaves;
      j["primitives"] = {{"k1a", total.prims[0]}, {"k1b", total.prims[1]}, {"k2", total.prims[2]}, {"triangles", total.prims[3]}};
      nlohmann::json ll = nlohmann::json::array();
      for (int l = 0; l < fv::kMaxLeafLods; ++l) {
        const LeafLevelRow& x = leafLevels[l];
        if (!x.leaves) break;
        ll.push_back({{"level", l + 1}, {"leaves", x.leaves}, {"triangles", x.triangles}, {"leaf_triangles", x.fullTriangles},
                      {"mean_error_steps", x.errorSum / double(x.leaves)}});
      }
      j["leaf_levels"] = ll;
      if (verify) j["verify"] = verified;
      std::cout << j.dump(2) << std::endl;
      return 0;
    }
    std::printf("forest %s\n", where.c_str());
    for (const auto& s : m.sources)
      std::printf("  source    %s (%llu bytes, crc32c %08x)\n", s.path.c_str(), static_cast<unsigned long long>(s.bytes), s.crc32c);
    std::printf("  input     %llu triangles, %llu vertices\n", static_cast<unsigned long long>(m.inputTriangles),
                static_cast<unsigned long long>(m.inputVertices));
    std::printf("  bounds    [%.6g %.6g %.6g] - [%.6g %.6g %.6g]\n", m.boundsMin.x, m.boundsMin.y, m.boundsMin.z,
                m.boundsMax.x, m.boundsMax.y, m.boundsMax.z);
    std::printf("  build     leaf-tris %u, voxels %u, rays %u, theta-max %g deg, chunk-tris %llu, seed %llu, occlusion %s\n",
                m.params.leafTris, m.params.voxels, m.params.rays, m.params.thetaMaxDeg,
                static_cast<unsigned long long>(m.params.chunkTris), static_cast<unsigned long long>(m.params.seed),
                m.params.occlusion ? "on" : "off");
    if (m.choices.known)
      std::printf("            strips %s, leaf levels %s, STL facet normals %s\n", m.choices.strips ? "on" : "off",
                  m.choices.leafLevels ? "on" : "off", m.choices.stlFacetNormals ? "on" : "off");
    std::printf("  trees     %zu\n", trees.size());
    std::printf("  format    %s\n\n", versions.empty() ? "no tree, no version" : ("version " + versions).c_str());
    std::printf("  %5s %8s %8s %10s %10s %10s %11s %12s\n", "level", "nodes", "leaves", "K1a", "K1b", "K2", "triangles", "bytes");
    auto line = [](const char* name, const LevelRow& r) {
      std::printf("  %5s %8llu %8llu %10llu %10llu %10llu %11llu %12llu\n", name, static_cast<unsigned long long>(r.nodes),
                  static_cast<unsigned long long>(r.leaves), static_cast<unsigned long long>(r.prims[0]),
                  static_cast<unsigned long long>(r.prims[1]), static_cast<unsigned long long>(r.prims[2]),
                  static_cast<unsigned long long>(r.prims[3]), static_cast<unsigned long long>(r.bytes));
    };
    for (const auto& [level, row] : levels) line(std::to_string(level).c_str(), row);
    line("all", total);
    for (int l = 0; l < fv::kMaxLeafLods && leafLevels[l].leaves; ++l) {
      const LeafLevelRow& x = leafLevels[l];
      std::printf("%s leaf level %d: %llu leaves, %.1f%% of their triangles, mean error %.1f grid steps\n", l ? " " : "\n ", l + 1,
                  static_cast<unsigned long long>(x.leaves), 100.0 * double(x.triangles) / double(std::max<std::uint64_t>(1, x.fullTriangles)),
                  x.errorSum / double(x.leaves));
    }
    std::printf("\n  on disk   %.2f MB, %.1f MB per million input vertices\n", bytes / 1e6, mbPerMv);
    std::printf("  payloads  %.2f MB as stored, %.2f MB raw; %llu of %llu nodes compressed (zstd)", double(total.bytes) / 1e6,
                double(total.rawBytes) / 1e6, static_cast<unsigned long long>(total.compressed),
                static_cast<unsigned long long>(total.nodes));
    if (total.leaves)
      std::printf(", of %llu leaves %llu mesh-coded and %llu as byte planes", static_cast<unsigned long long>(total.leaves),
                  static_cast<unsigned long long>(total.meshCoded), static_cast<unsigned long long>(total.planes));
    std::printf("\n");
    if (verify) std::printf("  verify    ok: every record, payload and checksum\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fv-info: %s%s\n", verify ? "verify failed: " : "error: ", e.what());
    return 1;
  }
}
