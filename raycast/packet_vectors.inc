// The vector types and helpers of the ray-packet kernels (sample_packets_kernel.inc,
// face_packets_kernel.inc), included inside each one's instruction-set namespace with
// DVRX_PK_LANES (rays per vector) and the DVRX_PK function marker defined. Internal to raycast/.

constexpr int N = DVRX_PK_LANES;
using VD = double __attribute__((vector_size(8 * N)));
using VM = decltype(VD{} < VD{}); // a comparison's lanes: all bits set where true

DVRX_PK VD splat(double x) {
    return VD{} + x;
}
DVRX_PK VD pick(VM m, VD a, VD b) {
    return m ? a : b; // lane by lane (GCC's vector conditional: a blend)
}
#if DVRX_PK_LANES == 8
DVRX_PK unsigned laneBits(VM m) {
    return _mm512_test_epi64_mask(__m512i(m), __m512i(m));
}
#else
DVRX_PK unsigned laneBits(VM m) {
    return unsigned(_mm256_movemask_pd(__m256d(m)));
}
#endif
/// Whether any lane is set; laneBits: bit l for lane l.
DVRX_PK bool any(VM m) {
    return laneBits(m) != 0;
}

/// One pair of corners (c0 c1, c2 c3, …) of the moved lanes, gathered as one 8-byte element a
/// lane at float index `index`: `first` the lower corner, `diff` the upper minus the lower, as
/// loadCorners has them; the other lanes keep theirs.
#if DVRX_PK_LANES == 8
using Index = __m256i;
DVRX_PK Index vertexIndex(VD vertex) {
    return _mm512_cvtpd_epi32(__m512d(vertex));
}
DVRX_PK Index plus(Index i, int k) {
    return _mm256_add_epi32(i, _mm256_set1_epi32(k));
}
DVRX_PK void gatherPair(const float* values, Index index, VM moved, VD& first, VD& diff) {
    const __mmask8 k = _mm512_test_epi64_mask(__m512i(moved), __m512i(moved));
    const __m512d g = _mm512_mask_i32gather_pd(_mm512_setzero_pd(), k, index, values, 4);
    // Lane l's two floats sit at 2l, 2l + 1: the eight lower floats, then the eight upper.
    const __m512 f = _mm512_permutexvar_ps(
        _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15),
        _mm512_castpd_ps(g));
    const VD lo = VD(_mm512_cvtps_pd(_mm512_castps512_ps256(f)));
    const VD hi = VD(_mm512_cvtps_pd(_mm512_extractf32x8_ps(f, 1)));
    first = pick(moved, lo, first);
    diff = pick(moved, hi - lo, diff);
}
#else
using Index = __m128i;
DVRX_PK Index vertexIndex(VD vertex) {
    return _mm256_cvtpd_epi32(__m256d(vertex));
}
DVRX_PK Index plus(Index i, int k) {
    return _mm_add_epi32(i, _mm_set1_epi32(k));
}
DVRX_PK void gatherPair(const float* values, Index index, VM moved, VD& first, VD& diff) {
    const __m256d g = _mm256_mask_i32gather_pd(
        _mm256_setzero_pd(), reinterpret_cast<const double*>(values), index, __m256d(moved), 4);
    // Lane l's two floats sit at 2l, 2l + 1: the four lower floats, then the four upper.
    const __m256 f =
        _mm256_permutevar8x32_ps(_mm256_castpd_ps(g), _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7));
    const VD lo = VD(_mm256_cvtps_pd(_mm256_castps256_ps128(f)));
    const VD hi = VD(_mm256_cvtps_pd(_mm256_extractf128_ps(f, 1)));
    first = pick(moved, lo, first);
    diff = pick(moved, hi - lo, diff);
}
#endif

/// floor, lane by lane.
#if DVRX_PK_LANES == 8
DVRX_PK VD floorLanes(VD x) {
    return VD(_mm512_roundscale_pd(__m512d(x), _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
}
#else
DVRX_PK VD floorLanes(VD x) {
    return VD(_mm256_floor_pd(__m256d(x)));
}
#endif
