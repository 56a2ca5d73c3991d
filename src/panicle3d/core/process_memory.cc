#include "panicle3d/core/process_memory.h"

#include <cstddef>  // defines __GLIBC__ where glibc is the C library

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace panicle3d {

void KeepFreedMemoryForReuse() {
#if defined(__GLIBC__)
  // A fixed threshold also stops glibc's dynamic adjustment, so the values below hold.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum: blocks below it come from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);   // keep up to 1 GiB of freed heap top
  mallopt(M_TOP_PAD, 256 << 20);        // grow the heap in 256 MiB steps
#endif
}

}  // namespace panicle3d
