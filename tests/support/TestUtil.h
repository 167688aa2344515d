#pragma once
// Small helpers shared by the tests: scratch directories, files, running the
// executables and capturing what they print.

#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fv::test {

// A fresh directory under the system temp dir, removed when the object dies.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag = "fvtest");
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return mPath; }
  std::filesystem::path operator/(const std::string& name) const { return mPath / name; }

 private:
  std::filesystem::path mPath;
};

void writeFile(const std::filesystem::path& path, const std::string& contents);
std::string readFile(const std::filesystem::path& path);

struct RunResult {
  int status = -1;  // exit status, or -1 when killed by a signal
  std::string out, err;
};
// Runs an executable from the build's bin directory with arguments (no shell).
RunResult runTool(const std::string& tool, const std::vector<std::string>& args);
// Starts one in the background (its output where this process's goes): its pid, or
// 0 when it could not be started. The caller waits for it.
pid_t startTool(const std::string& tool, const std::vector<std::string>& args);
// Directory holding the built executables (from FV_BIN_DIR).
std::filesystem::path binDir();
// Checks `done` every few milliseconds until it holds or `seconds` pass; whether it
// held. For what other threads or processes bring about, never for timing.
bool waitUntil(const std::function<bool()>& done, double seconds = 60.0);

}  // namespace fv::test
