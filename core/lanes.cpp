#include "core/lanes.h"

#include <algorithm>
#include <cstdint>

#include "core/segment_models.h"
#include "core/segment_series.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

// GCC 12's AVX-512 headers pass an undefined source operand to the masked builtins behind the
// gathers, and then warn of it wherever they are inlined (the same in
// raycast/sample_packets.cpp).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace dvrx::detail {

DataPieceLanes::DataPieceLanes(const TransferFunction& tf) {
    const std::vector<TfPoint>& p = tf.points();
    const int n = int(p.size());
    clearBelow = tf.clearBelow();
    clearAbove = tf.clearAbove();
    if (n < 2 || n > kMaxPoints)
        return;
    points = n;
    for (int i = 0; i < n; ++i) {
        const TfPoint& a = p[size_t(i)];
        const TfPoint& b = p[size_t(std::min(i + 1, n - 1))];
        v[i] = a.v;
        v1[i] = b.v;
        width[i] = b.v - a.v;
        ar[i] = a.r;
        ag[i] = a.g;
        ab[i] = a.b;
        as[i] = a.sigma;
        dr[i] = b.r - a.r;
        dg[i] = b.g - a.g;
        db[i] = b.b - a.b;
        ds[i] = b.sigma - a.sigma;
    }
}

// The kernel once per instruction set (core/lanes_kernel.inc).
#define DVRX_SL_NS lanesBaseline
#define DVRX_SL_ATTR
#define DVRX_SL_ISA 0
#include "core/lanes_kernel.inc"
#undef DVRX_SL_NS
#undef DVRX_SL_ATTR
#undef DVRX_SL_ISA

#if defined(__x86_64__) && defined(__GNUC__)
#define DVRX_SL_NS lanesAvx2
#define DVRX_SL_ATTR [[gnu::target("avx2")]]
#define DVRX_SL_ISA 256
#include "core/lanes_kernel.inc"
#undef DVRX_SL_NS
#undef DVRX_SL_ATTR
#undef DVRX_SL_ISA

#define DVRX_SL_NS lanesAvx512
#define DVRX_SL_ATTR [[gnu::target("avx512f")]]
#define DVRX_SL_ISA 512
#include "core/lanes_kernel.inc"
#undef DVRX_SL_NS
#undef DVRX_SL_ATTR
#undef DVRX_SL_ISA

namespace {
const int kWidest = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f"))
        return 8;
    return __builtin_cpu_supports("avx2") ? 4 : 2;
}();
int g_width = kWidest;
const bool kHasAvx2 = __builtin_cpu_supports("avx2");
} // namespace

void integrateDataLanes(const TransferFunction& tf, const DataPieceLanes& pieces, int n,
                        const double* length, const double* sIn, const double* sOut,
                        SegmentColor* out) {
    switch (g_width) {
    case 8:
        // Four or fewer (a projected cell's few fragments): one AVX2 group costs less than an
        // AVX-512 one with its lanes half empty (the same bits either way).
        if (n <= 4 && kHasAvx2)
            lanesAvx2::integrate(tf, pieces, n, length, sIn, sOut, out);
        else
            lanesAvx512::integrate(tf, pieces, n, length, sIn, sOut, out);
        return;
    case 4:
        lanesAvx2::integrate(tf, pieces, n, length, sIn, sOut, out);
        return;
    default:
        lanesBaseline::integrate(tf, pieces, n, length, sIn, sOut, out);
    }
}
#else
namespace {
constexpr int kWidest = 2;
int g_width = 2;
} // namespace

void integrateDataLanes(const TransferFunction& tf, const DataPieceLanes& pieces, int n,
                        const double* length, const double* sIn, const double* sOut,
                        SegmentColor* out) {
    lanesBaseline::integrate(tf, pieces, n, length, sIn, sOut, out);
}
#endif

int dataLanesWidth() {
    return g_width;
}

void setDataLanesWidth(int width) {
    g_width = std::min(width >= 8 ? 8 : width >= 4 ? 4 : 2, kWidest);
}

} // namespace dvrx::detail
