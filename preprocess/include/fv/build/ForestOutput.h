#pragma once
// Where a forest is written, shared by a build and a repack: the output path as the
// user named it resolved, checked before any work, and a work directory beside it
// (NAME.fvf.work-PID) that is moved into place only when the forest is complete, an
// existing forest swapped out atomically (renameat2 RENAME_EXCHANGE) and removed
// after. An interrupted run leaves no forest.json anywhere, so nothing partial loads.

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

// Removes NAME.fvf.work-PID directories of runs that were killed.
void removeStaleWorkDirs(const std::filesystem::path& output);

class ForestWorkDir {
 public:
  explicit ForestWorkDir(const std::filesystem::path& output);
  ~ForestWorkDir();
  ForestWorkDir(const ForestWorkDir&) = delete;
  ForestWorkDir& operator=(const ForestWorkDir&) = delete;
  const std::filesystem::path& path() const { return mPath; }
  // The forest is complete: put it at `output`, replacing (atomically) what was there.
  void commit(const std::filesystem::path& output);

 private:
  std::filesystem::path mPath;
};

}  // namespace fv
