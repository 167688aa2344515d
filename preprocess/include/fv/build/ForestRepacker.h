#pragma once
// fv-build --repack: a forest's payloads stored again, nothing rebuilt. Every payload
// is read and checked (its CRC, its frame, its layout), its leaves' triangles turned
// so that they code (LeafMeshCoding.h), and written compressed at the level asked
// (0: raw), in the same order with the same records but their payload fields and
// flags. A forest built by an older release comes out as small as a new build's in
// the time it takes to read and compress it (minutes for 10^8 triangles, against
// hours to build them again); the pictures are the same. The output may be the
// input: it is replaced, atomically, only once the new forest is complete
// (ForestOutput.h). A repack's input is never swept up as a work directory left by a
// killed run, whatever its name.

#include <fv/build/Progress.h>

#include <nlohmann/json_fwd.hpp>

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

namespace fv {

struct ForestRepackOptions {
  int compression = 9;  // zstd level, 1-19 (PayloadCompression.h); 0: raw
  int threads = 0;      // 0: all cores
  Progress::Mode progress = Progress::Mode::Off;
  const std::atomic<bool>* cancel = nullptr;
  std::function<void(const std::string&)> warn;  // told what is kept otherwise (a build.json that does not parse)
};

// Repacks the local forest `input` into `output`; returns the report, which is also
// added to build.json's "repacks" (the build's own report kept, its place and size
// updated). Throws fv::Error naming the data file and node of a payload that fails its
// checks (with several threads, whichever is found first), or what else is wrong
// (a bad data header, an empty forest over one that is not), BuildCancelled when
// cancelled; nothing is written in either case.
nlohmann::json repackForest(const std::filesystem::path& input, const std::filesystem::path& output,
                            const ForestRepackOptions& options);

}  // namespace fv
