#pragma once
// Where a forest is written, shared by a build and a repack: the output path as the
// user named it resolved, checked before any work, and a work directory beside it
// (NAME.fvf.work-PID) that is moved into place only when the forest is complete, an
// existing forest swapped out atomically (renameat2 RENAME_EXCHANGE) and removed
// after. forest.json is named in the work directory only when everything else is
// there, so an interrupted run leaves nothing that loads in the output's place, and
// the next run removes its work directory.

#include <fv/core/MadeDirectories.h>

#include <filesystem>

namespace fv {

// "NAME.fvf/" or "NAME.fvf/." (a shell's completion) is NAME.fvf: the work directory
// and the final rename need the name itself (only trailing parts: a "link/.." inside
// the path means what the kernel makes of it). A symbolic link names the forest it
// points to: that one is replaced, the link kept.
std::filesystem::path resolveForestOutput(const std::filesystem::path& output);

// Throws fv::Error unless `output` may receive a forest: not inside a forest, and
// either absent, an empty directory, or a forest holding only its own files that
// this user may replace.
void checkForestOutput(const std::filesystem::path& output);

// Removes NAME.fvf.work-PID directories of runs that were killed, but never `keep`
// (a repack's input, whatever its name), nor anything so named that holds a file no
// run of ours makes there, nor a file or a link (the user's, named like one).
void removeStaleWorkDirs(const std::filesystem::path& output, const std::filesystem::path& keep = {});

class ForestWorkDir {
 public:
  explicit ForestWorkDir(const std::filesystem::path& output);
  ~ForestWorkDir();
  ForestWorkDir(const ForestWorkDir&) = delete;
  ForestWorkDir& operator=(const ForestWorkDir&) = delete;
  const std::filesystem::path& path() const { return mPath; }
  // Where forest.json is written until publish() names it.
  std::filesystem::path pendingManifest() const { return mPath / "forest.json.pending"; }
  // The forest is complete: name its forest.json, then put it at `output`, replacing
  // (atomically) what was there.
  void publish(const std::filesystem::path& output);

 private:
  std::filesystem::path mPath;
  // The work directory and the parents this run made: removed again, when empty, by
  // a run that failed (a bad input to -o new/dir/x.fvf left new/dir/).
  MadeDirectories mMade;
};

}  // namespace fv
