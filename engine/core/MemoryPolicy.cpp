#include <fv/core/MemoryPolicy.h>

#include <malloc.h>

namespace fv {

void retainFreedMemory() {
  // Allocations up to 64 MB come from the heap (and go back to it); the heap keeps
  // up to 256 MB free at its top. Setting either disables glibc's sliding threshold.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace fv
