#pragma once
// A directory made for an output, with the parents that were not there: a run that
// fails removes them again (while empty), so it leaves no empty directories where
// the user named an output (fv-build -o new/dir/x.fvf, fv-bench --out new/dir).

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace fv {

class MadeDirectories {
 public:
  // Makes `dir` and its missing parents; false, with `ec` set and nothing left made,
  // where that fails.
  bool create(const std::filesystem::path& dir, std::error_code& ec) {
    mMade.clear();
    for (std::filesystem::path p = std::filesystem::absolute(dir, ec);
         !p.empty() && p != p.root_path() && !std::filesystem::exists(std::filesystem::symlink_status(p, ec)); p = p.parent_path())
      mMade.push_back(p);
    std::filesystem::create_directories(dir, ec);
    if (ec) removeEmpty();
    return !ec;
  }
  // Removes those that were made, deepest first, each only while empty (never what
  // the run put there, nor anything else).
  void removeEmpty() {
    std::error_code ignored;
    for (const std::filesystem::path& p : mMade) std::filesystem::remove(p, ignored);
    mMade.clear();
  }

 private:
  std::vector<std::filesystem::path> mMade;  // deepest first
};

}  // namespace fv
