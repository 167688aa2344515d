#pragma once
// Synthetic hard cases, deterministic for a given (triangles, seed). Each hits the
// requested triangle count within a few triangles, however large.
//   isosurface — marching cubes of a turbulent two-fluid mixing layer (Richtmyer–
//                Meshkov-like): high genus, holes, droplets, huge depth complexity;
//   assembly   — thousands of loosely connected, interweaving parts (pipes, plates,
//                bolts, wire bundles, slivers of aspect 1e4, one colour per part)
//                inside a hull (Boeing-777-like);
//   scan       — one dense, finely detailed, mostly smooth surface (St.-Matthew-like).

#include <fv/gen/MeshBuilder.h>

#include <cstdint>
#include <string>
#include <vector>

namespace fv {

struct GenOptions {
  std::uint64_t triangles = 1000000;
  std::uint64_t seed = 1;
  int threads = 0;  // 0: all cores
};

void generateIsosurface(const GenOptions& options, MeshBuilder& out);
void generateAssembly(const GenOptions& options, MeshBuilder& out);
void generateScan(const GenOptions& options, MeshBuilder& out);

// "isosurface", "assembly", "scan".
const std::vector<std::string>& generatorKinds();
// Runs the generator named `kind`; throws fv::Error for an unknown one.
void generate(const std::string& kind, const GenOptions& options, MeshBuilder& out);

}  // namespace fv
