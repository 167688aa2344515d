// Forest construction end to end: fv-build's pipeline in process and on the command
// line, fv-info --verify, determinism, occlusion, offsets, cancellation, replacement.

#include "../support/PlyFixture.h"
#include "../support/TestUtil.h"

#include <fv/build/ForestBuilder.h>
#include <fv/core/Error.h>
#include <fv/format/Checksum.h>
#include <fv/format/ForestFiles.h>
#include <fv/format/ForestManifest.h>
#include <fv/format/TreeIndex.h>
#include <fv/format/LeafGrid.h>
#include <fv/format/PayloadCodec.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <thread>


using fv::test::runTool;
namespace fs = std::filesystem;

namespace {

fv::ForestBuildOptions smallOptions() {
  fv::ForestBuildOptions o;
  o.params.leafTris = 256;
  o.params.voxels = 512;
  o.params.rays = 4096;
  o.threads = 2;
  return o;
}

// A UV sphere (closed, outward) into a fixture.
void addSphere(fv::test::PlyFixture& f, glm::dvec3 c, double r, int rings, int segs, std::uint8_t red) {
  const auto base = static_cast<std::int64_t>(f.vertices.size());
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segs;
      const glm::dvec3 n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      const glm::dvec3 p = c + r * n;
      f.vertices.push_back({p.x, p.y, p.z, float(n.x), float(n.y), float(n.z), red, 80, 80});
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const std::int64_t a = base + i * segs + j, b = base + i * segs + (j + 1) % segs, c2 = a + segs,
                         d = b + segs;
      if (i > 0) f.faces.push_back({a, d, b});
      if (i + 1 < rings) f.faces.push_back({a, c2, d});
    }
}

// A closed box shell of half size h around the origin, subdivided n x n per face, facing in.
void addShell(fv::test::PlyFixture& f, double h, int n) {
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      const auto base = static_cast<std::int64_t>(f.vertices.size());
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          glm::dvec3 p(0.0);
          p[axis] = side * h;
          p[u] = -h + 2 * h * i / n;
          p[v] = -h + 2 * h * j / n;
          glm::vec3 nn(0.0f);
          nn[axis] = float(-side);
          f.vertices.push_back({p.x, p.y, p.z, nn.x, nn.y, nn.z, 200, 200, 200});
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const std::int64_t a = base + i * (n + 1) + j, b = a + 1, c = a + (n + 1), d = c + 1;
          f.faces.push_back({a, b, d});
          f.faces.push_back({a, d, c});
        }
    }
}

fs::path writePly(const fv::test::ScratchDir& d, const std::string& name, const fv::test::PlyFixture& f) {
  fv::test::writeFile(d / name, f.build());
  return d / name;
}

fs::path generate(const fv::test::ScratchDir& d, const std::string& kind, int tris, const std::string& extra = "") {
  const auto p = d / (kind + std::to_string(tris) + ".ply");
  std::vector<std::string> args = {kind, "--triangles", std::to_string(tris), "-o", p.string(), "-q"};
  if (!extra.empty()) {
    args.push_back("--offset");
    args.push_back(extra);
    args.push_back("0");
    args.push_back("0");
  }
  EXPECT_EQ(runTool("fv-gen", args).status, 0);
  return p;
}

std::string verifyError(const fs::path& dir) {
  try {
    fv::verifyLocalForest(fv::openLocalForest(dir));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ForestBuild, BuildsVerifiesAndIsTheSameForAnyThreadCount) {
  fv::test::ScratchDir d;
  const auto ply = generate(d, "assembly", 30000);
  auto o = smallOptions();
  o.threads = 1;
  fv::buildForest({ply}, d / "t1.fvf", o);
  o.threads = 2;
  const nlohmann::json r = fv::buildForest({ply}, d / "t2.fvf", o);
  EXPECT_EQ(verifyError(d / "t1.fvf"), "");
  EXPECT_EQ(verifyError(d / "t2.fvf"), "");
  for (const char* f : {"forest.json", "tree-0.idx", "tree-0.dat"})
    EXPECT_EQ(fv::test::readFile(d / "t1.fvf" / f), fv::test::readFile(d / "t2.fvf" / f)) << f;
  EXPECT_EQ(r["triangles_kept"].get<int>(), 30000);
  EXPECT_GT(r["voxels"]["total"].get<int>(), 0);
  EXPECT_GT(r["leaves"].get<int>(), 30000 / 256 / 2);
  for (const char* k : {"staging", "chunking", "trees", "total"}) EXPECT_TRUE(r["seconds"].contains(k)) << k;
  for (const char* k : {"bsp", "sampling", "fitting", "leaves", "writing"}) EXPECT_TRUE(r["node_seconds"].contains(k)) << k;
  EXPECT_GT(r["mb_per_million_input_vertices"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(d / "t2.fvf" / "build.json"));
  // Nothing is left beside the forest.
  for (const auto& e : fs::directory_iterator(d.path()))
    EXPECT_EQ(e.path().string().find(".work-"), std::string::npos) << e.path();
}

namespace {

// A 20K-triangle scan built twice at d: z.fvf with the default compression, raw.fvf
// with --compression 0. Returns the model's path.
fs::path compressedAndRawScan(const fv::test::ScratchDir& d) {
  const auto ply = generate(d, "scan", 20000);
  auto o = smallOptions();
  fv::buildForest({ply}, d / "z.fvf", o);
  o.compression = 0;
  fv::buildForest({ply}, d / "raw.fvf", o);
  return ply;
}

}  // namespace

// Payloads are stored as zstd frames (PayloadCompression.h), every leaf coded by
// meshoptimizer's codecs first (LeafMeshCoding.h), and read back as the very bytes
// a build with --compression 0 stores; every record but its payload
// fields and flag is the same, and the compressed forest verifies.
TEST(ForestBuild, PayloadsAreStoredCompressedAndReadAsTheRawOnes) {
  fv::test::ScratchDir d;
  const auto ply = compressedAndRawScan(d);
  EXPECT_EQ(verifyError(d / "z.fvf"), "");
  const fv::LocalForest z = fv::openLocalForest(d / "z.fvf"), raw = fv::openLocalForest(d / "raw.fvf");
  ASSERT_EQ(z.trees.size(), raw.trees.size());
  std::uint64_t storedZ = 0, storedRaw = 0, compressed = 0, meshCoded = 0, leaves = 0;
  std::vector<std::uint8_t> a, b;
  for (std::uint32_t t = 0; t < z.trees.size(); ++t) {
    ASSERT_EQ(z.trees[t].nodes.size(), raw.trees[t].nodes.size());
    for (std::uint32_t i = 0; i < z.trees[t].nodes.size(); ++i) {
      const fv::NodeRecord& rz = z.trees[t].nodes[i];
      const fv::NodeRecord& rr = raw.trees[t].nodes[i];
      ASSERT_EQ(rr.flags & fv::kNodeZstd, 0);
      compressed += (rz.flags & fv::kNodeZstd) != 0;
      storedZ += rz.payloadBytes;
      storedRaw += rr.payloadBytes;
      EXPECT_EQ(rz.flags & ~(fv::kNodeZstd | fv::kNodePlanes | fv::kNodeMeshCoded), rr.flags);
      EXPECT_TRUE(!(rz.flags & (fv::kNodePlanes | fv::kNodeMeshCoded)) || (rz.flags & fv::kNodeLeaf));
      meshCoded += (rz.flags & fv::kNodeMeshCoded) != 0;
      leaves += (rz.flags & fv::kNodeLeaf) != 0;
      EXPECT_EQ(fv::rawPayloadBytes(rz), rr.payloadBytes);
      EXPECT_EQ(std::memcmp(rz.count, rr.count, sizeof rz.count), 0);
      ASSERT_EQ(fv::readLocalPayload(z, t, i, a), "") << i;
      ASSERT_EQ(fv::readLocalPayload(raw, t, i, b), "") << i;
      ASSERT_EQ(a, b) << "tree " << t << " node " << i;
    }
  }
  // Each forest says the oldest version that holds it: a raw one is what earlier
  // releases read (version 2), a coded one needs this release's (4); data files too.
  EXPECT_EQ(raw.trees[0].header.version, 2u);
  EXPECT_EQ(z.trees[0].header.version, 4u);
  for (const auto& [forest, version] : {std::pair{&raw, 2u}, std::pair{&z, 4u}}) {
    const std::string dat = fv::test::readFile(forest->dir / "tree-0.dat");
    fv::DataHeader h;
    std::memcpy(&h, dat.data(), sizeof h);
    EXPECT_EQ(h.version, version);
    EXPECT_TRUE(fv::validDataHeader(h, 0));
  }
  EXPECT_GT(compressed * 10, z.trees[0].nodes.size() * 9);  // nearly all shrink
  EXPECT_EQ(meshCoded, leaves);  // every leaf the builder makes codes
  EXPECT_LT(storedZ * 10, storedRaw * 9);
}

namespace {

// A sphere's forest, leaves of about 400 triangles, at d / name.
fs::path sphereForest(const fv::test::ScratchDir& d, const std::string& name, bool leafLevels = true, int compression = 9) {
  fv::test::PlyFixture f;
  addSphere(f, {0, 0, 0}, 1.0, 24, 48, 200);
  const auto ply = writePly(d, "s.ply", f);
  auto o = smallOptions();
  o.params.leafTris = 400;
  o.leafLevels = leafLevels;
  o.compression = compression;
  fv::buildForest({ply}, d / name, o);
  return d / name;
}

}  // namespace

// fv-build --repack stores a forest's payloads again: a raw build repacked is the
// compressed build byte for byte, and repacked raw again (in place) the raw build;
// the build's report is kept with its sizes updated; bad input is one line, and a
// payload that fails its checks leaves the output as it was.
TEST(ForestBuild, ARepackIsTheBuildOfThatCompression) {
  fv::test::ScratchDir d;
  const auto ply = compressedAndRawScan(d);
  const auto same = [&](const fs::path& a, const fs::path& b) {
    for (const char* f : {"tree-0.idx", "tree-0.dat"})
      if (fv::test::readFile(a / f) != fv::test::readFile(b / f)) return false;
    return true;
  };
  ASSERT_FALSE(same(d / "z.fvf", d / "raw.fvf"));
  auto r = runTool("fv-build", {"--repack", (d / "raw.fvf").string(), "-o", (d / "rz.fvf").string(), "-q"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(same(d / "rz.fvf", d / "z.fvf"));
  EXPECT_EQ(verifyError(d / "rz.fvf"), "");
  const nlohmann::json report = nlohmann::json::parse(fv::test::readFile(d / "rz.fvf" / "build.json"));
  EXPECT_EQ(report["triangles_read"], 20000);  // the build's own report, kept
  ASSERT_EQ(report["repacks"].size(), 1u);
  const nlohmann::json& repack = report["repacks"][0];
  EXPECT_EQ(report["bytes_on_disk"], repack["bytes_on_disk"]);
  EXPECT_EQ(report["output"], repack["output"]);
  EXPECT_LT(repack["bytes_on_disk"].get<double>(), repack["bytes_on_disk_before"].get<double>());
  EXPECT_EQ(repack["leaves_mesh_coded"], repack["leaves"]);
  r = runTool("fv-build", {"--repack", (d / "rz.fvf").string(), "-o", (d / "rz.fvf").string(), "-q", "--compression", "0"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(same(d / "rz.fvf", d / "raw.fvf"));

  for (const auto& [args, mention] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--repack", ply.string(), "-o", (d / "x.fvf").string()}, "not a forest directory"},
           {{"--repack", (d / "z.fvf").string(), "-o", (d / "x.fvf").string(), "--leaf-tris", "100"}, "excludes"},
           {{"--repack", (d / "z.fvf").string(), (d / "raw.fvf").string(), "-o", (d / "x.fvf").string()}, "one forest"},
           {{"--repack", (d / "z.fvf").string(), "-o", (d / "z.fvf" / "in.fvf").string()}, "inside the forest"}}) {
    r = runTool("fv-build", args);
    EXPECT_EQ(r.status, 1) << mention;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(d / "x.fvf"));
  // A flipped payload byte: the node is named, the forest at the output kept.
  std::string dat = fv::test::readFile(d / "raw.fvf" / "tree-0.dat");
  dat[dat.size() / 2] = static_cast<char>(dat[dat.size() / 2] ^ 0x20);
  fv::test::writeFile(d / "raw.fvf" / "tree-0.dat", dat);
  const std::string kept = fv::test::readFile(d / "z.fvf" / "tree-0.dat");
  r = runTool("fv-build", {"--repack", (d / "raw.fvf").string(), "-o", (d / "z.fvf").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("tree-0.dat: node "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("checksum mismatch"), std::string::npos) << r.err;
  EXPECT_EQ(fv::test::readFile(d / "z.fvf" / "tree-0.dat"), kept);
  // A bad data header, though every payload is whole.
  fs::copy(d / "z.fvf", d / "hd.fvf");
  std::string header = fv::test::readFile(d / "hd.fvf" / "tree-0.dat");
  header[0] = 'X';
  fv::test::writeFile(d / "hd.fvf" / "tree-0.dat", header);
  r = runTool("fv-build", {"--repack", (d / "hd.fvf").string(), "-o", (d / "hd2.fvf").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("bad data header"), std::string::npos) << r.err;
  // An empty forest never replaces another, as a build that keeps nothing does not.
  fv::test::writeFile(d / "empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                       "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n");
  fv::buildForest({d / "empty.ply"}, d / "e.fvf", smallOptions());
  r = runTool("fv-build", {"--repack", (d / "e.fvf").string(), "-o", (d / "z.fvf").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("left as it was"), std::string::npos) << r.err;
  EXPECT_EQ(fv::test::readFile(d / "z.fvf" / "tree-0.dat"), kept);
  // An input named as a killed run's work directory is read, not swept up.
  fs::copy(d / "z.fvf", d / "y.fvf.work-999999");
  r = runTool("fv-build", {"--repack", (d / "y.fvf.work-999999").string(), "-o", (d / "y.fvf").string(), "-q"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "y.fvf.work-999999" / "forest.json"));
  EXPECT_EQ(verifyError(d / "y.fvf"), "");
  fs::remove_all(d / "y.fvf.work-999999");
  for (const auto& e : fs::directory_iterator(d.path())) EXPECT_EQ(e.path().string().find(".work-"), std::string::npos) << e.path();
}

TEST(ForestBuild, VerifyCatchesEverySingleFlippedByte) {
  fv::test::ScratchDir d;
  sphereForest(d, "f.fvf");
  ASSERT_EQ(verifyError(d / "f.fvf"), "");
  int checked = 0;
  for (const char* name : {"forest.json", "tree-0.idx", "tree-0.dat"}) {
    const fs::path p = d / "f.fvf" / name;
    const std::string good = fv::test::readFile(p);
    // Every byte of the manifest and the index; a stride over the data (all of its
    // bytes are covered by a header or payload checksum, see TreeIndex.cpp).
    const std::size_t stride = std::string(name) == "tree-0.dat" ? 7 : 1;
    for (std::size_t i = 0; i < good.size(); i += stride)
      for (unsigned char mask : {0x01, 0x80}) {
        std::string bad = good;
        bad[i] = static_cast<char>(bad[i] ^ mask);
        fv::test::writeFile(p, bad);
        EXPECT_NE(verifyError(d / "f.fvf"), "") << name << " byte " << i << " mask " << int(mask);
        ++checked;
      }
    fv::test::writeFile(p, good);
  }
  EXPECT_GT(checked, 1000);
  EXPECT_EQ(verifyError(d / "f.fvf"), "");
}

// forest.json has its own checksum, so a manifest edited and re-checksummed (by a
// tool, by hand) passed every check while saying things of a tree that its index
// does not: each such field is now compared with the index, at every open
// (openLocalForest here, the runtime's Forest::open through the same check).
TEST(ForestBuild, AManifestThatDisagreesWithTheIndexIsRejected) {
  fv::test::ScratchDir d;
  const fs::path forest = sphereForest(d, "f.fvf");
  const fv::ForestManifest good = fv::readManifest(forest);
  ASSERT_FALSE(good.trees.empty());
  const std::vector<std::pair<std::string, std::function<void(fv::TreeInfo&)>>> edits = {
      {"level count", [](fv::TreeInfo& t) { t.levels += 1; }},
      {"quantization step", [](fv::TreeInfo& t) { t.quantStep *= 2.0; }},
      {"origin", [](fv::TreeInfo& t) { t.origin.x = 1e308; }},
      {"leaf count", [](fv::TreeInfo& t) { t.leaves = 0; }},
      {"triangle count", [](fv::TreeInfo& t) { t.triangles += 1; }},
      {"voxel count", [](fv::TreeInfo& t) { t.voxels[2] += 1; }},
      {"bounds", [](fv::TreeInfo& t) { t.boundsMax.z = t.boundsMin.z - 1.0; }},
      {"bounds", [](fv::TreeInfo& t) { t.boundsMax.x += 1.0; }},  // the root's box says otherwise
      {"bounds", [](fv::TreeInfo& t) { t.boundsMin = t.boundsMax = glm::dvec3(0.0); }},
  };
  for (const auto& [what, edit] : edits) {
    fv::ForestManifest m = good;
    edit(m.trees[0]);
    fv::test::writeFile(forest / "forest.json", fv::manifestToJson(m));
    EXPECT_NE(verifyError(forest).find(what), std::string::npos) << what << ": " << verifyError(forest);
  }
  fv::ForestManifest none = good;
  none.trees.clear();
  fv::test::writeFile(forest / "forest.json", fv::manifestToJson(none));
  EXPECT_NE(verifyError(forest).find("no trees"), std::string::npos) << verifyError(forest);
  fv::test::writeFile(forest / "forest.json", fv::manifestToJson(good));
  EXPECT_EQ(verifyError(forest), "");
}

TEST(ForestBuild, FvInfoVerifyNamesTheBadNode) {
  fv::test::ScratchDir d;
  fv::test::PlyFixture f;
  addSphere(f, {0, 0, 0}, 1.0, 16, 32, 100);
  const auto ply = writePly(d, "s.ply", f);
  const auto b = runTool("fv-build", {ply.string(), "-o", (d / "f.fvf").string(), "-q", "--leaf-tris", "100",
                                      "--voxels", "256", "--rays", "2048"});
  ASSERT_EQ(b.status, 0) << b.err;
  auto ok = runTool("fv-info", {(d / "f.fvf").string(), "--verify"});
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_NE(ok.out.find("verify    ok"), std::string::npos);
  auto js = runTool("fv-info", {(d / "f.fvf").string(), "--json"});
  EXPECT_EQ(nlohmann::json::parse(js.out)["trees"].get<int>(), 1);
  // Damage the last payload.
  const fs::path dat = d / "f.fvf" / "tree-0.dat";
  std::string bytes = fv::test::readFile(dat);
  bytes[bytes.size() - 9] ^= 0x10;
  fv::test::writeFile(dat, bytes);
  auto bad = runTool("fv-info", {(d / "f.fvf").string(), "--verify"});
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("node"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find('\n'), bad.err.size() - 1);
}

TEST(ForestBuild, OccluderRemovesTheVoxelsOfWhatItHides) {
  fv::test::ScratchDir d;
  fv::test::PlyFixture f;
  addShell(f, 6.0, 24);
  addSphere(f, {0.5, -0.3, 0.2}, 1.5, 40, 80, 250);
  const auto ply = writePly(d, "hidden.ply", f);
  auto o = smallOptions();
  o.params.leafTris = 300;
  o.measureOcclusion = true;
  const nlohmann::json withOcc = fv::buildForest({ply}, d / "occ.fvf", o);
  o.params.occlusion = false;
  const nlohmann::json without = fv::buildForest({ply}, d / "noocc.fvf", o);
  // Voxels of inner nodes lying inside the shell: none when occlusion counts.
  auto hiddenVoxels = [](const fs::path& dir) {
    const fv::LocalForest forest = fv::openLocalForest(dir);
    std::uint64_t n = 0;
    const auto& t = forest.trees[0];
    const glm::dvec3 origin(t.header.origin[0], t.header.origin[1], t.header.origin[2]);
    for (const auto& r : t.nodes) {
      if (r.flags & fv::kNodeLeaf) continue;
      const glm::dvec3 lo = origin + glm::dvec3(r.boundsMin[0], r.boundsMin[1], r.boundsMin[2]);
      const glm::dvec3 hi = origin + glm::dvec3(r.boundsMax[0], r.boundsMax[1], r.boundsMax[2]);
      if (glm::all(glm::greaterThan(lo, glm::dvec3(-5.5))) && glm::all(glm::lessThan(hi, glm::dvec3(5.5))))
        n += r.count[0] + r.count[1] + r.count[2];
    }
    return n;
  };
  EXPECT_EQ(hiddenVoxels(d / "occ.fvf"), 0u);
  EXPECT_GT(hiddenVoxels(d / "noocc.fvf"), 200u);
  EXPECT_LT(withOcc["voxels"]["total"].get<double>(), without["voxels"]["total"].get<double>());
  EXPECT_GT(withOcc["voxels_removed_by_occlusion"].get<double>(), 200.0);
}

TEST(ForestBuild, OffsetModelKeepsTheSameRelativeQuantizationError) {
  fv::test::ScratchDir d;
  fv::test::PlyFixture f;
  f.doublePositions = true;
  addSphere(f, {0, 0, 0}, 3.0, 30, 60, 120);
  fv::test::PlyFixture far = f;
  for (auto& v : far.vertices) v.x += 1e7, v.z -= 3e6;
  const auto o = smallOptions();
  fv::buildForest({writePly(d, "near.ply", f)}, d / "near.fvf", o);
  fv::buildForest({writePly(d, "far.ply", far)}, d / "far.fvf", o);
  // Worst distance of a leaf vertex from the true sphere, relative to its radius.
  auto worst = [](const fs::path& dir, glm::dvec3 centre) {
    const fv::LocalForest forest = fv::openLocalForest(dir);
    double err = 0;
    std::vector<std::uint8_t> buf;
    const auto& t = forest.trees[0];
    const glm::dvec3 origin(t.header.origin[0], t.header.origin[1], t.header.origin[2]);
    for (std::uint32_t i = 0; i < t.nodes.size(); ++i) {
      if (!(t.nodes[i].flags & fv::kNodeLeaf)) continue;
      EXPECT_EQ(fv::readLocalPayload(forest, 0, i, buf), "");
      fv::LeafView v;
      fv::validateLeafPayload(t.nodes[i], buf.data(), buf.size(), &v);
      for (std::uint32_t k = 0; k < v.vertexCount; ++k) {
        std::uint64_t q;
        std::memcpy(&q, buf.data() + v.positionsOffset + k * 8, 8);
        // Clipped vertices lie on chords, inside the sphere: only outward errors count.
        const double r = glm::length(origin + fv::unpackLeafPosition(q, t.header.quantStep) - centre);
        err = std::max(err, r - 3.0);
      }
    }
    return err / 3.0;
  };
  const double nearErr = worst(d / "near.fvf", {0, 0, 0}), farErr = worst(d / "far.fvf", {1e7, 0, -3e6});
  EXPECT_LT(nearErr, 1e-5);
  EXPECT_LT(farErr, 1e-5);
  EXPECT_NEAR(farErr, nearErr, 0.1 * nearErr + 1e-7);
}

TEST(ForestBuild, CancelLeavesNothing) {
  fv::test::ScratchDir d;
  const auto ply = generate(d, "scan", 20000);
  std::atomic<bool> cancel{true};
  auto o = smallOptions();
  o.cancel = &cancel;
  EXPECT_THROW(fv::buildForest({ply}, d / "c.fvf", o), fv::BuildCancelled);
  EXPECT_FALSE(fs::exists(d / "c.fvf"));
  for (const auto& e : fs::directory_iterator(d.path()))
    EXPECT_EQ(e.path().string().find(".work-"), std::string::npos) << e.path();
}

TEST(ForestBuild, ReplacesAForestAtomicallyButNeverOtherData) {
  fv::test::ScratchDir d;
  const auto a = generate(d, "scan", 5000), b = generate(d, "isosurface", 5000);
  const auto o = smallOptions();
  fv::buildForest({a}, d / "x.fvf", o);
  fv::buildForest({b}, d / "x.fvf", o);
  EXPECT_NE(fv::readManifest(d / "x.fvf").sources[0].path.find("isosurface"), std::string::npos);
  EXPECT_EQ(verifyError(d / "x.fvf"), "");
  fs::create_directories(d / "mine");
  fv::test::writeFile(d / "mine" / "thesis.tex", "precious");
  EXPECT_THROW(fv::buildForest({a}, d / "mine", o), fv::Error);
  EXPECT_EQ(fv::test::readFile(d / "mine" / "thesis.tex"), "precious");
  // Nor what the user put into a forest: the rebuild would have deleted it.
  fv::test::writeFile(d / "x.fvf" / "notes.txt", "mine");
  EXPECT_THROW(fv::buildForest({a}, d / "x.fvf", o), fv::Error);
  EXPECT_EQ(fv::test::readFile(d / "x.fvf" / "notes.txt"), "mine");
  fs::remove(d / "x.fvf" / "notes.txt");
  // A forest inside a forest would go with it.
  EXPECT_THROW(fv::buildForest({a}, d / "x.fvf" / "inner.fvf", o), fv::Error);
  EXPECT_FALSE(fs::exists(d / "x.fvf" / "inner.fvf"));
  // Beside it is fine, however it is written; so is below a forest.json of another kind.
  fv::buildForest({a}, d / "x.fvf" / ".." / "z.fvf", o);
  EXPECT_EQ(verifyError(d / "z.fvf"), "");
  fs::create_directories(d / "web");
  fv::test::writeFile(d / "web" / "forest.json", R"({"trees": "oak, ash"})");
  fv::buildForest({a}, d / "web" / "w.fvf", o);
  EXPECT_EQ(verifyError(d / "web" / "w.fvf"), "");
  // "x.fvf/" (a shell's completion) is x.fvf: it used to fail after the whole build.
  fv::buildForest({a}, (d / "x.fvf").string() + "/", o);
  EXPECT_NE(fv::readManifest(d / "x.fvf").sources[0].path.find("scan"), std::string::npos);
  fv::buildForest({b}, d / "y.fvf" / "", o);
  EXPECT_EQ(verifyError(d / "y.fvf"), "");
  // A link to a forest rebuilds the forest it points to and stays a link.
  fs::create_symlink(d / "y.fvf", d / "link.fvf");
  fv::buildForest({a}, d / "link.fvf", o);
  EXPECT_TRUE(fs::is_symlink(d / "link.fvf"));
  EXPECT_NE(fv::readManifest(d / "y.fvf").sources[0].path.find("scan"), std::string::npos);
  EXPECT_EQ(verifyError(d / "y.fvf"), "");
}

// Coordinates under the smallest normal float are 0: a model scaled into them built
// a forest whose bounds disagreed with its own index, which nothing could open.
TEST(ForestBuild, SubnormalCoordinatesAreZero) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "tiny.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                       "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
                                       "end_header\n0 0 0\n1e-42 0 0\n0 1e-42 0\n1 0 0\n3 0 1 2\n3 0 3 2\n");
  fv::buildForest({d / "tiny.ply"}, d / "tiny.fvf", smallOptions());
  EXPECT_EQ(verifyError(d / "tiny.fvf"), "");
  EXPECT_EQ(runTool("fv-info", {(d / "tiny.fvf").string()}).status, 0);
  EXPECT_EQ(fv::readManifest(d / "tiny.fvf").inputTriangles, 0u) << "both triangles are degenerate once flushed";
}

// A forest.json that is a FIFO, a device or huge is refused at once: it hung, or
// grew without end.
TEST(ForestBuild, AManifestThatIsNoSmallRegularFileIsRefused) {
  fv::test::ScratchDir d;
  fv::buildForest({generate(d, "scan", 5000)}, d / "x.fvf", smallOptions());
  const fs::path manifest = d / "x.fvf" / "forest.json";
  const auto refused = [&](const char* what) {
    SCOPED_TRACE(what);
    EXPECT_THROW(fv::readManifest(d / "x.fvf"), fv::Error);
    const auto r = runTool("farvoxels", {"--headless", (d / "x.fvf").string(), "--camera-path", "orbit", "--out",
                                         (d / "out").string(), "--width", "64", "--height", "48", "-q"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("forest.json"), std::string::npos) << r.err;
  };
  fs::remove(manifest);
  ASSERT_EQ(::mkfifo(manifest.c_str(), 0600), 0);
  refused("a FIFO");
  fs::remove(manifest);
  fs::create_symlink("/dev/zero", manifest);
  refused("/dev/zero");
  fs::remove(manifest);
  fv::test::writeFile(manifest, std::string(65u << 20, ' '));
  refused("65 MB");
}

// A data file one byte short, or with a damaged header, was opened by farvoxels,
// which then skipped node after node: now refused at open, as fv-info refuses it.
TEST(ForestBuild, ADataFileCutShortLongOrWithABadHeaderIsRefusedAtOpen) {
  fv::test::ScratchDir d;
  fv::buildForest({generate(d, "scan", 5000)}, d / "x.fvf", smallOptions());
  const fs::path dat = d / "x.fvf" / "tree-0.dat";
  const std::string good = fv::test::readFile(dat);
  const auto refused = [&](const char* what, const std::string& mention) {
    SCOPED_TRACE(what);
    const auto r = runTool("farvoxels", {"--headless", (d / "x.fvf").string(), "--camera-path", "orbit", "--out",
                                         (d / "out").string(), "--width", "64", "--height", "48", "-q"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
    EXPECT_NE(runTool("fv-info", {"--verify", (d / "x.fvf").string()}).status, 0);
  };
  fv::test::writeFile(dat, good.substr(0, good.size() - 1));
  refused("one byte short", "tree-0.dat");
  std::string bad = good;
  bad[9] ^= 1;  // the version
  fv::test::writeFile(dat, bad);
  refused("bad header", "bad data header");
  fv::test::writeFile(dat, good + "x");
  refused("one byte long", "is longer than");
  fv::test::writeFile(dat, good);
  EXPECT_EQ(runTool("farvoxels", {"--headless", (d / "x.fvf").string(), "--camera-path", "orbit", "--out",
                                  (d / "out").string(), "--width", "64", "--height", "48", "--max-frames", "1", "-q"}).status, 0);
}

// An index or data file that is a FIFO would make a reader wait for a writer for
// ever, a directory has no bytes to read: every reader says which file, at once.
TEST(ForestBuild, AnIndexOrDataFileThatIsNoRegularFileIsRefusedByEveryReader) {
  fv::test::ScratchDir d;
  fv::buildForest({generate(d, "scan", 5000)}, d / "x.fvf", smallOptions());
  for (const char* name : {"tree-0.idx", "tree-0.dat"})
    for (const bool fifo : {true, false}) {
      SCOPED_TRACE(std::string(name) + (fifo ? " as a FIFO" : " as a directory"));
      fs::remove_all(d / "y.fvf");
      fs::copy(d / "x.fvf", d / "y.fvf");
      const fs::path p = d / "y.fvf" / name;
      fs::remove(p);
      if (fifo) ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
      else fs::create_directory(p);
      for (const std::vector<std::string>& cmd :
           std::vector<std::vector<std::string>>{{"fv-info", (d / "y.fvf").string()},
                                                 {"fv-info", "--verify", (d / "y.fvf").string()},
                                                 {"fv-raster", (d / "y.fvf").string(), "-o", (d / "r.png").string(), "--width", "32",
                                                  "--height", "24"},
                                                 {"farvoxels", "--headless", (d / "y.fvf").string(), "--camera-path", "orbit",
                                                  "--out", (d / "run").string(), "--width", "32", "--height", "24", "-q"}}) {
        const auto r = runTool(cmd[0], std::vector<std::string>(cmd.begin() + 1, cmd.end()));
        EXPECT_EQ(r.status, 1) << cmd[0];
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd[0] << ": " << r.err;
        EXPECT_NE(r.err.find(name), std::string::npos) << cmd[0] << ": " << r.err;
      }
    }
}

// An input all of whose triangles are dropped (NaNs, say) builds an empty forest
// where there was none, but never replaces one; a model whose coordinates a stray
// far vertex made too coarse is warned of.
TEST(ForestBuild, AnInputWithNothingKeptLeavesAnExistingForestAsItWas) {
  fv::test::ScratchDir d;
  fv::buildForest({generate(d, "scan", 5000)}, d / "x.fvf", smallOptions());
  // The first vertex 1e9 away and unused: the rest, in float relative to it, collapse.
  fv::test::writeFile(d / "stray.ply", "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                                       "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                                       "1e9 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 1 2 3\n3 1 3 4\n");
  auto r = runTool("fv-build", {(d / "stray.ply").string(), "-o", (d / "x.fvf").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("left as it was"), std::string::npos) << r.err;
  EXPECT_EQ(verifyError(d / "x.fvf"), "");
  EXPECT_GT(fv::readManifest(d / "x.fvf").trees.size(), 0u);
  r = runTool("fv-build", {(d / "stray.ply").string(), "-o", (d / "new.fvf").string(), "-q"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("dropped as collinear"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no triangle was kept"), std::string::npos) << r.err;
  // Empty at the origin, not where the dropped vertices lay (1e9 here; at 1e308 no
  // view could frame it, and fv-raster said "eye, target and up must be finite").
  const fv::ForestManifest empty = fv::readManifest(d / "new.fvf");
  EXPECT_EQ(empty.boundsMin, glm::dvec3(0.0));
  EXPECT_EQ(empty.boundsMax, glm::dvec3(0.0));
  r = runTool("fv-raster", {(d / "new.fvf").string(), "-o", (d / "empty.png").string(), "--width", "32", "--height", "24"});
  EXPECT_EQ(r.status, 0) << r.err;
}

// Outputs of the viewer and of fv-raster are refused inside a forest (its next
// build would refuse the forest for holding them); a failed fv-raster run leaves
// an existing picture as it was, and it says when nodes of the cut were damaged.
TEST(ForestBuild, OutputsStayOutOfForestsAndFailedRunsKeepWhatWasThere) {
  fv::test::ScratchDir d;
  const fs::path ply = generate(d, "scan", 5000);
  fv::buildForest({ply}, d / "x.fvf", smallOptions());
  auto r = runTool("farvoxels", {"--headless", (d / "x.fvf").string(), "--camera-path", "orbit", "--out",
                                 (d / "x.fvf" / "run").string(), "--width", "32", "--height", "24", "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("inside the forest"), std::string::npos) << r.err;
  r = runTool("fv-raster", {(d / "x.fvf").string(), "-o", (d / "x.fvf" / "x.png").string(), "--width", "32", "--height", "24"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("inside the forest"), std::string::npos) << r.err;
  r = runTool("fv-reference", {ply.string(), "-o", (d / "x.fvf" / "x.png").string(), "--width", "32", "--height", "24"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("inside the forest"), std::string::npos) << r.err;
  r = runTool("fv-gen", {"scan", "--triangles", "100", "-o", (d / "x.fvf" / "x.ply").string(), "-q"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("inside the forest"), std::string::npos) << r.err;
  EXPECT_EQ(verifyError(d / "x.fvf"), "");
  fv::test::writeFile(d / "keep.png", "keep");
  r = runTool("fv-raster", {(d / "x.fvf").string(), "-o", (d / "keep.png").string(), "--width", "32", "--height", "24",
                            "--compare", (d / "missing.ply").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(fv::test::readFile(d / "keep.png"), "keep");
  // A damaged root: nothing of the cut reads, an error; a damaged leaf, a warning.
  const fv::LocalForest f = fv::openLocalForest(d / "x.fvf");
  const std::string good = fv::test::readFile(d / "x.fvf" / "tree-0.dat");
  std::uint32_t leaf = 0;
  for (std::uint32_t i = 0; i < f.trees[0].nodes.size(); ++i)
    if (f.trees[0].nodes[i].flags & fv::kNodeLeaf) leaf = i;
  for (const std::uint32_t node : {0u, leaf}) {
    std::string dat = good;
    dat[f.trees[0].nodes[node].payloadOffset + 20] ^= 0x7F;
    fv::test::writeFile(d / "x.fvf" / "tree-0.dat", dat);
    r = runTool("fv-raster", {(d / "x.fvf").string(), "-o", (d / "r.png").string(), "--width", "32", "--height", "24",
                              node ? "--tolerance" : "--level", "0"});
    EXPECT_EQ(r.status, node ? 0 : 1) << r.err;
    EXPECT_NE(r.err.find("node " + std::to_string(node)), std::string::npos) << r.err;
  }
}

TEST(ForestBuild, EmptyModelBuildsAnEmptyForest) {
  fv::test::ScratchDir d;
  fv::test::writeFile(d / "empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                       "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n");
  const auto r = fv::buildForest({d / "empty.ply"}, d / "e.fvf", smallOptions());
  EXPECT_EQ(r["trees"].get<int>(), 0);
  EXPECT_EQ(verifyError(d / "e.fvf"), "");
}

TEST(ForestBuild, DuplicatesAreRemovedAndReported) {
  fv::test::ScratchDir d;
  const auto ply = d / "dup.ply";
  ASSERT_EQ(runTool("fv-gen", {"assembly", "--triangles", "30000", "--degenerate", "0.1", "--nonfinite", "0.01", "-o",
                               ply.string(), "-q"}).status, 0);
  const auto r = fv::buildForest({ply}, d / "dup.fvf", smallOptions());
  EXPECT_EQ(r["dropped"]["duplicate"].get<int>(), 1000);
  EXPECT_EQ(r["dropped"]["nonfinite"].get<int>(), 300);
  EXPECT_EQ(r["triangles_kept"].get<int>(), 30000 - 3000 - 300);
}

TEST(ForestBuild, ChunksBecomeTreesOfOneForest) {
  fv::test::ScratchDir d;
  const auto ply = generate(d, "isosurface", 40000);
  auto o = smallOptions();
  o.params.chunkTris = 12000;
  const auto r = fv::buildForest({ply}, d / "c.fvf", o);
  EXPECT_GE(r["trees"].get<int>(), 4);
  EXPECT_EQ(r["triangles_kept"].get<int>(), 40000 - r["dropped"]["degenerate"].get<int>() - r["dropped"]["collinear"].get<int>());
  const fv::LocalForest f = fv::openLocalForest(d / "c.fvf");
  std::uint64_t leafTris = 0;
  for (const auto& t : f.manifest.trees) leafTris += t.triangles;
  EXPECT_GE(leafTris, 40000u * 95 / 100);  // clipping adds, collapsed pieces drop a few
  EXPECT_EQ(verifyError(d / "c.fvf"), "");
}

TEST(ForestBuild, KillMinus9NeverLeavesALoadableForest) {
  fv::test::ScratchDir d;
  const auto ply = generate(d, "isosurface", 200000);
  const std::string out = (d / "k.fvf").string();
  const pid_t pid = fv::test::startTool("fv-build", {ply.string(), "-o", out, "-q"});
  ASSERT_NE(pid, 0);
  // Kill it in the middle: once tree data is being written. The file has no name
  // until it is complete (AtomicFile.h: O_TMPFILE), so it is seen among the
  // process's open files, as "WORK/#INODE (deleted)"; or, without O_TMPFILE, as
  // its named temporary.
  const fs::path work = d / ("k.fvf.work-" + std::to_string(pid));
  const std::string unnamed = fs::weakly_canonical(d.path()).string() + "/" + work.filename().string() + "/#";
  const fs::path fds = "/proc/" + std::to_string(pid) + "/fd";
  bool writing = false;
  for (int i = 0; i < 3000 && !writing; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(work, ec))
      if (e.path().filename().string().rfind("tree-0.dat.tmp", 0) == 0) writing = true;
    for (const auto& e : fs::directory_iterator(fds, ec)) {
      const std::string target = fs::read_symlink(e.path(), ec).string();
      if (!ec && target.rfind(unnamed, 0) == 0 && fs::exists(work / "soup.fvs")) writing = true;
    }
  }
  ::kill(pid, SIGKILL);
  EXPECT_TRUE(writing) << "the build finished or never started writing";
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_FALSE(fs::exists(d / "k.fvf" / "forest.json"));
  for (const auto& e : fs::directory_iterator(d.path()))
    if (e.path().string().find(".work-") != std::string::npos) {
      EXPECT_FALSE(fs::exists(e.path() / "forest.json"));
      EXPECT_THROW(fv::openLocalForest(e.path()), fv::Error);
    }
  // The user's own things named like work directories: a report file, a directory
  // with a file no run makes, one whose suffix is no process id. They stay.
  fv::test::writeFile(d / "k.fvf.work-99999997", "{}");
  const fs::path notes = d / "k.fvf.work-99999998" / "notes.txt", other = d / "k.fvf.work-abc" / "tree-0.idx";
  fs::create_directories(notes.parent_path());
  fs::create_directories(other.parent_path());
  fv::test::writeFile(notes, "precious");
  fv::test::writeFile(other, "mine");
  // The next build sweeps the killed one's work directory away, and only that.
  ASSERT_EQ(runTool("fv-build", {ply.string(), "-o", out, "-q", "--voxels", "256", "--rays", "1024"}).status, 0);
  EXPECT_FALSE(fs::exists(work));
  EXPECT_EQ(fv::test::readFile(notes), "precious");
  EXPECT_EQ(fv::test::readFile(other), "mine");
  EXPECT_EQ(fv::test::readFile(d / "k.fvf.work-99999997"), "{}");
  fs::remove_all(notes.parent_path());
  fs::remove_all(other.parent_path());
  fs::remove(d / "k.fvf.work-99999997");
  for (const auto& e : fs::directory_iterator(d.path()))
    EXPECT_EQ(e.path().string().find(".work-"), std::string::npos) << e.path();
  EXPECT_EQ(verifyError(d / "k.fvf"), "");
}

TEST(ForestBuild, BadArgumentsAndInputsFailCleanly) {
  fv::test::ScratchDir d;
  auto r = runTool("fv-build", {(d / "none.ply").string(), "-o", (d / "x.fvf").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_FALSE(fs::exists(d / "x.fvf"));
  r = runTool("fv-build", {"x.ply", "-o", (d / "x.fvf").string(), "--leaf-tris", "0"});
  EXPECT_NE(r.status, 0);
  fv::test::writeFile(d / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  r = runTool("fv-build", {(d / "bad.ply").string(), "-o", (d / "x.fvf").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("bad.ply"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "x.fvf"));
  // The directories a failed build made for its output go with it.
  r = runTool("fv-build", {(d / "bad.ply").string(), "-o", (d / "new" / "dir" / "x.fvf").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_FALSE(fs::exists(d / "new"));
  // Binary data named .ply is no PLY (it was "line longer than 64 bytes").
  fv::test::writeFile(d / "binary.ply", std::string(200, '\x01'));
  r = runTool("fv-build", {(d / "binary.ply").string(), "-o", (d / "x.fvf").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("not a PLY file"), std::string::npos) << r.err;
  // An empty value, and an output link to nothing: refused before any staging.
  const fs::path ply = generate(d, "scan", 2000);
  r = runTool("fv-build", {ply.string(), "-o", (d / "x.fvf").string(), "--report", ""});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--report: the value is empty"), std::string::npos) << r.err;
  fs::create_symlink(d / "nowhere.fvf", d / "link.fvf");
  r = runTool("fv-build", {ply.string(), "-o", (d / "link.fvf").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("symbolic link to nothing"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("staging"), std::string::npos) << r.err;
  // fv-gen writes PLY, OBJ or STL, by the name; a PLY file is read as one whatever its
  // name (Assimp called a binary PLY named .obj a bad OBJ); a FIFO is not looked into
  // (opening it would wait for a writer).
  r = runTool("fv-gen", {"scan", "--triangles", "100", "-o", (d / "g.txt").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("unsupported output format '.txt'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "g.txt"));
  fs::copy_file(ply, d / "ply.obj");
  r = runTool("fv-build", {(d / "ply.obj").string(), "-o", (d / "obj.fvf").string(), "-q", "--voxels", "256", "--rays", "1024"});
  EXPECT_EQ(r.status, 0) << r.err;
  ASSERT_EQ(::mkfifo((d / "fifo.obj").c_str(), 0600), 0);
  r = runTool("fv-reference", {(d / "fifo.obj").string(), "-o", (d / "f.png").string(), "--width", "16", "--height", "16"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("fifo.obj"), std::string::npos) << r.err;
}

// A model further from the origin than 1e15 times its size keeps no detail in
// doubles (at 1e20 a 100-unit model is 16384-unit steps, and its bounds no longer
// enclose it): not built, and nothing written. 1e12 away it builds and draws.
TEST(ForestBuild, AModelTooFarFromTheOriginForDoublesIsNotBuilt) {
  fv::test::ScratchDir d;
  for (const char* offset : {"1e20", "1.7e308"}) {
    SCOPED_TRACE(offset);
    const fs::path ply = d / "far.ply";
    ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "2000", "--offset", offset, "0", "0", "-o", ply.string(), "-q"}).status, 0);
    const auto r = runTool("fv-build", {ply.string(), "-o", (d / "far.fvf").string(), "-q"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("times its own size from the origin"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(d / "far.fvf"));
  }
  const fs::path ply = d / "near.ply";
  ASSERT_EQ(runTool("fv-gen", {"scan", "--triangles", "2000", "--offset", "1e12", "0", "0", "-o", ply.string(), "-q"}).status, 0);
  ASSERT_EQ(runTool("fv-build", {ply.string(), "-o", (d / "near.fvf").string(), "-q", "--voxels", "256", "--rays", "1024"}).status, 0);
  EXPECT_EQ(verifyError(d / "near.fvf"), "");
}

TEST(ForestBuild, RealModelsBuildAndVerify) {
  const fs::path models = "/usr/share/assimp/models";
  if (!fs::exists(models)) GTEST_SKIP() << "assimp-testmodels not installed";
  fv::test::ScratchDir d;
  int built = 0;
  for (const char* rel : {"PLY/Wuson.ply", "OBJ/spider.obj", "STL/sphereWithHole.stl", "OFF/Wuson.off",
                          "glTF2/BoxTextured-glTF/BoxTextured.gltf", "STL/Spider_binary.stl"}) {
    if (!fs::exists(models / rel)) continue;
    const fs::path out = d / (fs::path(rel).stem().string() + ".fvf");
    auto o = smallOptions();
    o.params.leafTris = 512;
    EXPECT_NO_THROW(fv::buildForest({models / rel}, out, o)) << rel;
    EXPECT_EQ(verifyError(out), "") << rel;
    ++built;
  }
  EXPECT_GE(built, 4);
}

// Forests of format version 1 (before leaf levels: the record's level fields were
// reserved, zero) load and verify; such a file with level fields set does not.
TEST(ForestBuild, VersionOneForestsStillLoad) {
  fv::test::ScratchDir d;
  const fs::path dir = sphereForest(d, "v1.fvf", false, 0);  // version 1 had no compressed payloads
  // Rewrite both headers as version 1, and the manifest's checksum of the index.
  auto rewrite = [&](const std::function<void(fv::TreeIndex&)>& records) {
    const std::string idx = fv::test::readFile(dir / "tree-0.idx");
    fv::TreeIndex t = fv::parseIndex(reinterpret_cast<const std::uint8_t*>(idx.data()), idx.size(), "tree-0.idx");
    records(t);
    for (fv::NodeRecord& r : t.nodes) r.recordCrc = fv::recordChecksum(r);
    t.header.version = 1;
    t.header.headerCrc = fv::indexHeaderChecksum(t.header);
    std::string out(sizeof t.header + t.nodes.size() * sizeof(fv::NodeRecord), '\0');
    std::memcpy(out.data(), &t.header, sizeof t.header);
    std::memcpy(out.data() + sizeof t.header, t.nodes.data(), t.nodes.size() * sizeof(fv::NodeRecord));
    fv::test::writeFile(dir / "tree-0.idx", out);
    std::string dat = fv::test::readFile(dir / "tree-0.dat");
    fv::DataHeader h;
    std::memcpy(&h, dat.data(), sizeof h);
    h.version = 1;
    h.headerCrc = fv::dataHeaderChecksum(h);
    std::memcpy(dat.data(), &h, sizeof h);
    fv::test::writeFile(dir / "tree-0.dat", dat);
    fv::ForestManifest m = fv::readManifest(dir);
    m.trees[0].idxCrc32c = fv::crc32c(out.data(), out.size());
    fv::test::writeFile(dir / "forest.json", fv::manifestToJson(m));
  };
  rewrite([](fv::TreeIndex&) {});
  EXPECT_EQ(verifyError(dir), "");
  const fv::LocalForest forest = fv::openLocalForest(dir);
  EXPECT_EQ(forest.trees[0].header.version, 1u);
  std::uint32_t leaf = 0;
  while (!forest.trees[0].isLeaf(leaf)) ++leaf;
  fv::LeafView v;
  std::vector<std::uint8_t> payload;
  EXPECT_EQ(fv::readLocalPayload(forest, 0, leaf, payload), "");
  EXPECT_EQ(fv::validateLeafPayload(forest.trees[0].nodes[leaf], payload.data(), payload.size(), &v), "");
  EXPECT_EQ(v.lodCount, 0u);
  rewrite([&](fv::TreeIndex& t) { t.nodes[leaf].lodError[0] = 1.0f; });
  EXPECT_NE(verifyError(dir).find("version 1"), std::string::npos) << verifyError(dir);
}
