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

// What a build or a repack leaves in its work directory when killed: the forest's
// files, the staged soup and its chunks, the manifest not yet named, a file
// AtomicFile had not yet named (NAME.tmp-PID, where O_TMPFILE is missing), a
// spilled array between mkstemp and unlink; after the exchange, the old forest.
bool isWorkDirFile(const std::string& name) {
  static const std::regex kTemp(R"((.+)\.tmp-[0-9]+)");
  static const std::regex kWork(R"((soup|chunk-[0-9]+)\.fvs|forest\.json\.pending|fv-array-......)");
  std::smatch m;
  const std::string base = std::regex_match(name, m, kTemp) ? m[1].str() : name;
  return isForestFile(base) || std::regex_match(base, kWork);
}

// Whether `dir` is a work directory a run of ours left: a directory (not a link)
// holding only such files. Anything else named like one is the user's and stays.
bool isWorkDir(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(dir, ec))) return false;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (!fs::is_regular_file(it->symlink_status(ec)) || !isWorkDirFile(it->path().filename().string())) return false;
  return !ec;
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
    const std::string digits = name.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::strtol(digits.c_str(), nullptr, 10);
    if (pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM)) continue;  // still running
    if (!keep.empty() && fs::equivalent(e.path(), keep, ec)) continue;
    if (!isWorkDir(e.path())) continue;  // a file or directory of the user's, named like one
    fs::remove_all(e.path(), ec);
  }
}

ForestWorkDir::ForestWorkDir(const fs::path& output) {
  mPath = output;
  mPath += ".work-" + std::to_string(::getpid());
  std::error_code ec;
  // A dead run of this PID's leftovers go; what else is there is the user's.
  if (fs::exists(fs::symlink_status(mPath, ec)) && !isWorkDir(mPath)) {
    const fs::path p = mPath;
    mPath.clear();
    throw errorInFile(p.string(), "is in the way of the build's work directory and is not one; move it");
  }
  fs::remove_all(mPath, ec);
  if (!mMade.create(mPath, ec)) throw errorInFile(mPath.string(), "cannot create: " + ec.message());
}

ForestWorkDir::~ForestWorkDir() {
  std::error_code ec;
  if (mPath.empty()) return;  // published by a rename: the parents hold the forest
  if (fs::remove_all(mPath, ec) == static_cast<std::uintmax_t>(-1))
    std::fprintf(stderr, "fv-build: warning: %s: could not be removed (%s)\n", mPath.c_str(), ec.message().c_str());
  mMade.removeEmpty();  // only while empty: never a forest or anything else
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
