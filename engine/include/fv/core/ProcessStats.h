#pragma once
// Memory figures of this process, read from /proc/self/status (Linux), and the
// system's available memory.

#include <cstdint>

namespace fv {

// Resident set size now, in bytes (VmRSS); 0 where it cannot be read.
std::uint64_t currentRssBytes();
// Peak resident set size since the process started, in bytes (VmHWM); 0 where unknown.
std::uint64_t peakRssBytes();
// Memory the system could give without swapping (MemAvailable of /proc/meminfo), in
// bytes; 0 where unknown.
std::uint64_t availableMemoryBytes();
// Seconds of wall time since an arbitrary fixed point (steady clock).
double wallSeconds();

}  // namespace fv
