#include <fv/build/ForestOutput.h>

#include <fv/core/Error.h>
#include <fv/format/ForestManifest.h>

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <string>

namespace fs = std::filesystem;

namespace fv {
namespace {

// The files a forest is made of; anything else in its directory is the user's.
bool isForestFile(const std::string& name) {
  static const std::regex kTree(R"(tree-[0-9]+\.(idx|dat))");
  return name == kManifestName || name == "build.json" || std::regex_match(name, kTree);
}

}  // namespace

fs::path resolveForestOutput(const fs::path& outputArg) {
  fs::path output = outputArg;
  while (output.has_parent_path() && output != output.root_path() && (!output.has_filename() || output.filename() == "."))
    output = output.parent_path();
  // (The run's rename would replace the link itself, leaving the old forest.)
  std::error_code ec;
  if (fs::is_symlink(output, ec)) {
    const fs::path target = fs::weakly_canonical(output, ec);
    if (ec || target.empty()) throw errorInFile(output.string(), "a symbolic link that cannot be followed");
    output = target;
  }
  return output;
}

void checkForestOutput(const fs::path& output) {
  std::error_code ec;
  if (output.empty()) throw Error("the output path is empty");
  // Inside a forest the new one would go when that forest is rebuilt.
  if (const fs::path f = enclosingForest(output); !f.empty()) throw errorInFile(output.string(), "is inside the forest " + f.string());
  if (!fs::exists(output, ec)) {
    // Found at the end, after the whole build, otherwise.
    if (fs::is_symlink(fs::symlink_status(output, ec)))
      throw errorInFile(output.string(), "is a symbolic link to nothing; remove it or name its target");
    return;
  }
  if (!fs::is_directory(output, ec)) throw errorInFile(output.string(), "exists and is not a forest directory");
  // Never replace a directory that is not a forest: it may hold the user's data.
  if (!fs::exists(output / kManifestName, ec)) {
    if (!fs::is_empty(output, ec))
      throw errorInFile(output.string(), "exists and is not a farvoxels forest; refusing to replace it");
    return;
  }
  // Nor a forest that holds more than its own files: the rebuild would delete them.
  for (const auto& e : fs::directory_iterator(output, ec))
    if (!isForestFile(e.path().filename().string()))
      throw errorInFile(output.string(), "holds " + e.path().filename().string() +
                                             ", which is not part of the forest; move it out before replacing the forest");
  // The old forest is deleted once the new one is in place: found out first, not after the build.
  if (::access(output.c_str(), W_OK | X_OK) != 0)
    throw errorInFile(output.string(), "cannot replace: " + lastSystemError() + " (its files could not be removed)");
}


// Removes NAME.fvf.work-PID directories of builds that were killed.
void removeStaleWorkDirs(const fs::path& output, const fs::path& keep) {
  std::error_code ec;
  const fs::path parent = output.parent_path().empty() ? fs::path(".") : output.parent_path();
  const std::string prefix = output.filename().string() + ".work-";
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM)) continue;  // still running
    if (!keep.empty() && fs::equivalent(e.path(), keep, ec)) continue;
    fs::remove_all(e.path(), ec);
  }
}

ForestWorkDir::ForestWorkDir(const fs::path& output) {
  mPath = output;
  mPath += ".work-" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(mPath, ec);
  fs::create_directories(mPath, ec);
  if (ec) throw errorInFile(mPath.string(), "cannot create: " + ec.message());
}

ForestWorkDir::~ForestWorkDir() {
  std::error_code ec;
  if (!mPath.empty() && fs::remove_all(mPath, ec) == static_cast<std::uintmax_t>(-1))
    std::fprintf(stderr, "fv-build: warning: %s: could not be removed (%s)\n", mPath.c_str(), ec.message().c_str());
}

void ForestWorkDir::publish(const fs::path& output) {
  fs::rename(pendingManifest(), mPath / kManifestName);
  std::error_code ec;
  if (fs::exists(output, ec)) {
    if (::renameat2(AT_FDCWD, mPath.c_str(), AT_FDCWD, output.c_str(), RENAME_EXCHANGE) != 0)
      throw errorInFile(output.string(), "cannot replace: " + lastSystemError());
    // mPath now holds the old forest; the destructor removes it.
    return;
  }
  if (std::rename(mPath.c_str(), output.c_str()) != 0) throw errorInFile(output.string(), "cannot create: " + lastSystemError());
  mPath.clear();
}

}  // namespace fv
