#pragma once
// How this process's allocator treats freed memory, for the renderer's executables.

namespace fv {

// Keeps freed heap memory for reuse instead of handing it back to the kernel. By
// default glibc serves every allocation over 128 KB-32 MB with a fresh mmap and
// trims the heap top as soon as 128 KB are free, so the renderer's node payloads
// and llvmpipe's per-frame bins came back as fresh pages every frame, each page
// faulted in and zeroed again: bench figures (llvmpipe, 2 cores, 1024x768, 10M
// triangles, 1 px, warm orbit) 1457 -> 902 ms per frame on the isosurface, 332 ->
// 283 ms on the scan, the assembly unchanged; bench_render measured 95-150 MB more
// resident memory beyond the caches.
// MALLOC_MMAP_THRESHOLD_ and MALLOC_TRIM_THRESHOLD_ in the environment override it.
// Call first thing in main(), before any thread starts.
void retainFreedMemory();

}  // namespace fv
