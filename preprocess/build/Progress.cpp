#include <fv/build/Progress.h>

#include <fv/core/ProcessStats.h>

#include <unistd.h>

#include <cstdio>

namespace fv {

Progress::Progress(Mode mode) : mMode(mode) {}

Progress::Mode Progress::detect() { return ::isatty(2) ? Mode::Terminal : Mode::Lines; }

void Progress::phase(const std::string& name, std::uint64_t total) {
  std::lock_guard<std::mutex> lock(mMutex);
  mName = name;
  mTotal = total;
  mDone = 0;
  mStart = wallSeconds();
  mLastDraw = 0.0;
  if (mMode == Mode::Lines) std::fprintf(stderr, "fv-build: %s\n", name.c_str());
}

void Progress::advance(std::uint64_t n) {
  mDone += n;
  if (mMode == Mode::Off) return;
  const double now = wallSeconds();
  const double interval = mMode == Mode::Terminal ? 0.2 : 5.0;
  if (now - mLastDraw < interval) return;
  std::lock_guard<std::mutex> lock(mMutex);
  if (now - mLastDraw < interval) return;
  mLastDraw = now;
  draw(false);
}

void Progress::draw(bool final) {
  const std::uint64_t done = mDone;
  const double frac = mTotal ? double(done) / double(mTotal) : 1.0;
  const double elapsed = wallSeconds() - mStart;
  char eta[32] = "--:--";
  if (frac > 0.01 && !final) {
    const int left = static_cast<int>(elapsed / frac - elapsed + 0.5);
    std::snprintf(eta, sizeof eta, "%d:%02d", left / 60, left % 60);
  }
  if (mMode == Mode::Terminal) {
    const int width = 24, filled = static_cast<int>(frac * width + 0.5);
    char bar[32];
    for (int i = 0; i < width; ++i) bar[i] = i < filled ? '#' : '.';
    bar[width] = 0;
    std::fprintf(stderr, "\r%-34.34s [%s] %5.1f%%  %s %s   ", mName.c_str(), bar, frac * 100.0,
                 final ? "done in" : "ETA", final ? (std::to_string(int(elapsed)) + " s").c_str() : eta);
    if (final) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "fv-build: %s %5.1f%% (%llu/%llu) ETA %s\n", mName.c_str(), frac * 100.0,
                 static_cast<unsigned long long>(done), static_cast<unsigned long long>(mTotal), eta);
  }
  std::fflush(stderr);
}

void Progress::done() {
  if (mMode == Mode::Off) return;
  std::lock_guard<std::mutex> lock(mMutex);
  mDone = mTotal;
  if (mMode == Mode::Terminal) draw(true);
}

}  // namespace fv
