#pragma once
/// \file allocator.h
/// Process-wide allocator settings for renders repeated in one process (benchmarks, crossval,
/// stress): freed image buffers stay in the heap instead of going back to the kernel.
///
/// Why: a 512² render's output is four float channels (4 MiB) allocated per render. With glibc's
/// defaults each such buffer is a fresh mmap, and touching it costs a page fault per 4 KiB page
/// — measured 11 ms for the four channels on the 2-core benchmark VM, serial, about 13 % of a
/// 2-thread ray-face-data render of the 64³ blobs scene at 512² (docs/raycast.md, "Allocator").
/// Kept in the heap, the next render's buffers reuse faulted pages (0.1 ms).

namespace dvrx {

/// Raise glibc's mmap and trim thresholds (mallopt) so that buffers up to 32 MiB are served
/// from the heap and freed memory is kept. Call once at the start of main(); idempotent; a no-op
/// where the C library is not glibc.
void configureAllocator();

} // namespace dvrx
