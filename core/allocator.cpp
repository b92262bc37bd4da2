#include "core/allocator.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dvrx {

void configureAllocator() {
#if defined(__GLIBC__)
    // 32 MiB is glibc's largest mmap threshold on 64-bit (DEFAULT_MMAP_THRESHOLD_MAX); larger
    // buffers (volumes) are still mapped and returned on free.
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
#endif
}

} // namespace dvrx
