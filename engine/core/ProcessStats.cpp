#include <fv/core/ProcessStats.h>

#include <chrono>
#include <cstdio>
#include <cstring>

namespace fv {
namespace {

std::uint64_t readStatusKb(const char* key, const char* file = "/proc/self/status") {
  std::FILE* f = std::fopen(file, "r");
  if (!f) return 0;
  char line[256];
  std::uint64_t kb = 0;
  const std::size_t keyLen = std::strlen(key);
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, key, keyLen) == 0 && line[keyLen] == ':') {
      unsigned long long v = 0;
      if (std::sscanf(line + keyLen + 1, "%llu", &v) == 1) kb = v;
      break;
    }
  }
  std::fclose(f);
  return kb;
}

}  // namespace

std::uint64_t currentRssBytes() { return readStatusKb("VmRSS") * 1024; }
std::uint64_t peakRssBytes() { return readStatusKb("VmHWM") * 1024; }
std::uint64_t availableMemoryBytes() { return readStatusKb("MemAvailable", "/proc/meminfo") * 1024; }

double wallSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace fv
