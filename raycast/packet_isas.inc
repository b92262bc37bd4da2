// The instruction sets of the ray-packet kernels: includes the kernel named by DVRX_PK_KERNEL
// (a quoted path) once per set, inside an unnamed namespace of the including file, with
// DVRX_PK_NS (the namespace: avx2, avx512), DVRX_PK_TARGET (GCC's target string) and
// DVRX_PK_LANES (rays per vector) defined — the same source compiled for AVX2 (4 lanes) and
// AVX-512 (8). For sample_packets.cpp and face_packets.cpp, on x86-64 with GCC or clang.
// Internal to raycast/.

// GCC 12's AVX-512 headers pass an undefined source operand to the masked builtins behind
// _mm512_cvtps_pd, _mm512_permutexvar_ps and the like, and then warn of it wherever they are
// inlined (the same in core/lanes.cpp).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#define DVRX_PK_NS avx2
#define DVRX_PK_TARGET "avx2"
#define DVRX_PK_LANES 4
#include DVRX_PK_KERNEL
#undef DVRX_PK_NS
#undef DVRX_PK_TARGET
#undef DVRX_PK_LANES

#define DVRX_PK_NS avx512
#define DVRX_PK_TARGET "avx512f,avx512dq"
#define DVRX_PK_LANES 8
#include DVRX_PK_KERNEL
#undef DVRX_PK_NS
#undef DVRX_PK_TARGET
#undef DVRX_PK_LANES
