#include <fv/core/MemoryPolicy.h>

#include <malloc.h>

#include <cstdlib>

namespace fv {

void retainFreedMemory() {
  // Allocations up to 64 MB come from the heap (and go back to it); the heap keeps
  // up to 256 MB free at its top. Setting either disables glibc's sliding threshold.
  // glibc's own variables, where set, win: they are how a user trades speed for RSS.
  if (!std::getenv("MALLOC_MMAP_THRESHOLD_")) mallopt(M_MMAP_THRESHOLD, 64 << 20);
  if (!std::getenv("MALLOC_TRIM_THRESHOLD_")) mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace fv
