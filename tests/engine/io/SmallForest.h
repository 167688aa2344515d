#pragma once
// The io tests' forest: a 20K-triangle scan with small nodes (many of them to fetch),
// built once per test process; the forest is `s.fvf` in this directory, its model
// `s.ply`.
#include "../../support/TestUtil.h"

#include <fv/build/ForestBuilder.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <memory>

namespace fv::test {

inline const ScratchDir& smallForestDir() {
  static std::unique_ptr<ScratchDir> d;
  if (!d) {
    d = std::make_unique<ScratchDir>("fvio");
    const auto ply = *d / "s.ply";
    EXPECT_EQ(runTool("fv-gen", {"scan", "--triangles", "20000", "-o", ply.string(), "-q"}).status, 0);
    ForestBuildOptions o;
    o.params.leafTris = 512;
    o.params.voxels = 512;
    o.params.rays = 4096;
    buildForest({ply}, *d / "s.fvf", o);
  }
  return *d;
}

}  // namespace fv::test
