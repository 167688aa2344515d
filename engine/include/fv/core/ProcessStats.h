#pragma once
// Memory figures of this process, read from /proc/self/status (Linux).

#include <cstdint>

namespace fv {

// Resident set size now, in bytes (VmRSS); 0 where it cannot be read.
std::uint64_t currentRssBytes();
// Peak resident set size since the process started, in bytes (VmHWM); 0 where unknown.
std::uint64_t peakRssBytes();
// Seconds of wall time since an arbitrary fixed point (steady clock).
double wallSeconds();

}  // namespace fv
