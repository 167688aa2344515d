#pragma once
// Build progress: on a terminal one line redrawn in place (phase, percentage, ETA);
// elsewhere a plain line every few seconds. advance() is thread-safe and cheap.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

namespace fv {

class Progress {
 public:
  enum class Mode { Off, Terminal, Lines };
  explicit Progress(Mode mode);
  static Mode detect();  // Terminal when stderr is a terminal, else Lines

  void phase(const std::string& name, std::uint64_t total);
  void advance(std::uint64_t n = 1);
  // Ends the current phase's line.
  void done();

 private:
  void draw(bool force);

  Mode mMode;
  std::mutex mMutex;
  std::string mName;
  std::uint64_t mTotal = 0;
  std::atomic<std::uint64_t> mDone{0};
  double mStart = 0.0, mLastDraw = 0.0;
};

}  // namespace fv
