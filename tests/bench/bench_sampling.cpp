// bench_sampling MODEL [--rays N] [--level L] [--cut C]: rays per second of node sampling
// on the root box and on a few deeper boxes of a model, with and without occlusion.

#include <fv/core/CommandLine.h>
#include <fv/core/Error.h>
#include <fv/build/ChunkScene.h>
#include <fv/build/SahBsp.h>
#include <fv/build/Sampler.h>
#include <fv/core/ProcessStats.h>
#include <fv/stage/InputFormat.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>

namespace {

int run(int argc, char** argv) {
  CLI::App app{"bench_sampling: Embree ray-casting throughput of node sampling"};
  std::string model;
  std::uint32_t rays = 262144;
  int levelsDown = 4;
  double cut = 256;
  app.add_option("model", model, "input model (.ply .obj .stl .off .gltf .glb)")->required();
  app.add_option("--rays", rays, "rays per node")->check(CLI::Range(1u, 1u << 30));
  app.add_option("--level", levelsDown, "BSP level of the deeper boxes")->check(CLI::Range(0, 64));
  app.add_option("--cut", cut, "cut triangles longer than extent / CUT for the BVH (0: never)")->check(CLI::Range(0.0, 1e9));
  if (const auto status = fv::cli::parse(app, argc, argv, "bench_sampling")) return *status;
  fv::MemorySoup soup;
  fv::Stager stager(soup);
  fv::stageInput(model, stager);
  const auto& tris = soup.triangles;
  if (tris.empty())
    throw fv::errorInFile(model, "no triangle to sample: none of the " + std::to_string(stager.totals().read) +
                                     " read was kept (NaN, degenerate or none)");
  fv::Aabb box;
  for (const auto& t : tris)
    for (const auto& p : t.p) box.grow(glm::dvec3(p[0], p[1], p[2]));
  const glm::dvec3 toTree = -box.lo;
  RTCDevice dev = fv::createEmbreeDevice();
  double t0 = fv::wallSeconds();
  const glm::dvec3 ext = box.extent();
  fv::ChunkScene scene(dev, tris, toTree, cut > 0 ? std::max({ext.x, ext.y, ext.z}) / cut : 0.0);
  std::printf("embree build %.2f s, %zu triangles, %zu pieces\n", fv::wallSeconds() - t0, tris.size(), scene.pieces());
  fv::Aabb root;
  root.lo = glm::dvec3(0);
  root.hi = box.extent();
  fv::BspOptions bo;
  auto tri = [&](std::size_t i, glm::dvec3* v) {
    for (int k = 0; k < 3; ++k) v[k] = glm::dvec3(tris[i].p[k][0], tris[i].p[k][1], tris[i].p[k][2]) + toTree;
  };
  t0 = fv::wallSeconds();
  const fv::BspTree bsp = fv::buildSahBsp(tris.size(), tri, root, bo);
  std::size_t refs = 0, leaves = 0;
  for (const auto& n : bsp.nodes)
    if (n.leaf()) refs += n.leafRefCount, ++leaves;
  std::printf("bsp %.2f s, %zu nodes, %zu leaves, %.3f refs per triangle\n", fv::wallSeconds() - t0, bsp.nodes.size(),
              leaves, double(refs) / tris.size());
  std::vector<std::size_t> picks = {0};
  for (std::size_t i = 0; i < bsp.nodes.size() && picks.size() < 5; ++i)
    if (int(bsp.nodes[i].level) == levelsDown && !bsp.nodes[i].leaf()) picks.push_back(i);
  for (bool occ : {true, false})
    for (bool measure : {false, true}) {
      if (!occ && measure) continue;
      double rs = 0, tt = 0;
      std::uint64_t samples = 0, occluded = 0;
      for (std::size_t id : picks) {
        const fv::VoxelGrid g = fv::VoxelGrid::fit(bsp.nodes[id].bounds, 16384);
        fv::SamplerOptions so;
        so.rays = rays;
        so.occlusion = occ;
        so.measureOcclusion = measure;
        std::vector<fv::Sample> out;
        fv::SamplingStats st;
        t0 = fv::wallSeconds();
        fv::sampleNode(scene, tris, toTree, bsp.nodes[id].bounds, g, so, 7 + id, out, st);
        tt += fv::wallSeconds() - t0;
        rs += double(st.rays + (measure ? st.occluded : 0));
        samples += st.samples;
        occluded += st.occluded;
      }
      std::printf("occlusion %-3s measure %-3s: %5.2f M rays/s  (%zu nodes, %.2f s, samples %.0f%%, occluded %.0f%%)\n",
                  occ ? "on" : "off", measure ? "on" : "off", rs / tt / 1e6, picks.size(), tt,
                  100.0 * samples / rs, 100.0 * occluded / rs);
    }
  rtcReleaseDevice(dev);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fv::cli::guarded("bench_sampling", [&] { return run(argc, argv); });
}
