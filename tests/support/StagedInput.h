#pragma once
// A model file staged into memory, as the readers' tests look at it.

#include <fv/stage/InputFormat.h>
#include <fv/stage/Stager.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fv::test {

struct Staged {
  MemorySoup soup;
  StageCounts counts;
  std::vector<std::string> warnings;
};

// Reads `path` as fv-build would (its format by content and extension).
inline Staged stage(const std::filesystem::path& path) {
  Staged s;
  Stager stager(s.soup);
  stageInput(path, stager);
  s.counts = stager.totals();
  s.warnings = stager.warnings();
  return s;
}

}  // namespace fv::test
