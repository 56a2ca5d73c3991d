#pragma once
// Process-wide allocator policy for the pipeline's large, short-lived buffers.

namespace panicle3d {

// glibc gives freed memory back to the kernel as soon as the top of the heap holds more
// than a small, adaptive threshold, and serves blocks above 32 MB with fresh mmaps.
// Every torch layer and every 24 MP image decode allocates and frees such buffers, so
// by default each one is paid again in page faults, which then take most of SegNet's
// inference time (docs/benchmarks.md#image-decode-and-memory-reuse). Keeps up to 1 GiB
// of freed memory for reuse; peak RSS is unchanged. Call once from main(); no-op
// without glibc.
// Process-wide by nature, so the library never calls it on its own.
void KeepFreedMemoryForReuse();

}  // namespace panicle3d
