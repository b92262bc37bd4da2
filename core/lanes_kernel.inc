// integrateDataLanes for one instruction set, included by core/lanes.cpp
// once per set with DVRX_SL_NS (the namespace), DVRX_SL_ATTR (the functions' attributes: the
// GCC target, or none for the build's baseline) and DVRX_SL_ISA (512, 256 or 0) defined. The
// lanes are GCC's generic vectors one register wide: eight doubles with AVX-512, four with
// AVX2, two with SSE2 (wider generic vectors are split badly: 8 lanes on AVX2 took four times
// the instructions); the eight entries of a call run as 8 / L groups. The file compiles with
// -ffp-contract=off (core/CMakeLists.txt): AVX-512F has fused multiply-adds, and no lane may
// fuse what the scalar code rounds twice.

namespace DVRX_SL_NS {

#define DVRX_SL DVRX_SL_ATTR [[gnu::always_inline]] inline

#if DVRX_SL_ISA == 512
constexpr int L = 8;
#elif DVRX_SL_ISA == 256
constexpr int L = 4;
#else
constexpr int L = 2;
#endif
using VD = double __attribute__((vector_size(8 * L)));
using VM = decltype(VD{} < VD{}); // a comparison's lanes: all bits set where true
using VI = int32_t __attribute__((vector_size(4 * L)));

/// x in every lane (x − 0 is x, −0 included).
DVRX_SL VD splat(double x) {
    return x - VD{};
}
DVRX_SL VD iota() {
    VD r;
    for (int l = 0; l < L; ++l)
        r[l] = l;
    return r;
}
DVRX_SL VD pick(VM m, VD a, VD b) {
    return (VD)(((VM)a & m) | ((VM)b & ~m));
}
/// std::clamp(x, 0, 1): x < 0 → 0, else 1 < x → 1, else x.
DVRX_SL VD clamp01(VD x) {
    return pick(x < 0.0, splat(0.0), pick(x > 1.0, splat(1.0), x));
}
DVRX_SL VD absolute(VD x) {
    return (VD)((VM)x & (VM)splat(__builtin_bit_cast(double, INT64_MAX)));
}
template <class V> DVRX_SL V load(const void* p) {
    V v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
}

// Per instruction set: whether any lane of a mask is set; a table's entries at L indices.
#if DVRX_SL_ISA == 512
DVRX_SL bool any(VM m) {
    return _mm512_test_epi64_mask(__m512i(m), __m512i(m)) != 0;
}
DVRX_SL VD lookup(const double* table, VI i) {
    // The masked form with a zeroed source: the plain one leaves GCC 12 warning of its
    // uninitialised source operand.
    return VD(_mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xff, __m256i(i), table, 8));
}
#elif DVRX_SL_ISA == 256
DVRX_SL bool any(VM m) {
    return _mm256_movemask_pd(__m256d(m)) != 0;
}
DVRX_SL VD lookup(const double* table, VI i) {
    const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    return VD(_mm256_mask_i32gather_pd(_mm256_setzero_pd(), table, __m128i(i), all, 8));
}
#else
DVRX_SL bool any(VM m) {
    int64_t bits = 0;
    for (int l = 0; l < L; ++l)
        bits |= m[l];
    return bits != 0;
}
DVRX_SL VD lookup(const double* table, VI i) {
    VD out;
    for (int l = 0; l < L; ++l)
        out[l] = table[i[l]];
    return out;
}
#endif

/// seriesOneMinusTransmittance in L lanes: per lane its operations in its order; a lane
/// whose two terms of a round are both within its bound adds +0 from then on (the scalar loop
/// stops there), so every lane gives the scalar mean and α bit for bit.
DVRX_SL void series(VD x, VD y, VD& mean, VD& alpha) {
    const VD sum = x + y;
    const VD tiny = splat(1e-17 * 0.25) * absolute(sum);
    const VD p = splat(0.5) * sum, minus2y = splat(-0.5) * y; // p', −2y'
    const VD minusP = -p;
    const VD pp = p * p, pm = p * minus2y;
    VD dPrev = splat(1.0), d = minusP, sOdd = minusP, sEven = splat(0.0), j = splat(0.0);
    VM active = splat(0.0) == splat(0.0);
    double k = 1.0;
    for (size_t r = 0; r < size_t(kSeriesRounds); ++r) {
        const size_t i = 2 * r + 1; // == k
        const VD kv = splat(k), k1 = splat(k + 1.0);
        const VD f1 = splat(kSeriesInvFact[i + 1]), f2 = splat(kSeriesInvFact[i + 2]);
        const VD even = minusP * d + minus2y * kv * dPrev;
        const VD odd = (pp + minus2y * k1) * d - pm * kv * dPrev;
        const VD cEven = even * f1, cOdd = odd * f2;
        sEven += pick(active, cEven, splat(0.0));
        j += pick(active, even * f2, splat(0.0));
        sOdd += pick(active, cOdd, splat(0.0));
        dPrev = even;
        d = odd;
        active &= ~((absolute(cEven) <= tiny) & (absolute(cOdd) <= tiny));
        k += 2.0;
        if (!any(active))
            break;
    }
    const VD fPlus = sEven + sOdd, fMinus = sEven - sOdd; // F₊ − 1, F₋ − 1
    const VD e = -fMinus / (splat(1.0) + fMinus);         // e^{−τ½} − 1
    mean = -e - j - e * j;
    alpha = -e - fPlus - e * fPlus;
}

/// oneMinusExpNeg where τ ≤ ¼: its Taylor polynomial by Estrin's scheme up to τ = 1/16, by
/// Horner's above; per lane its operations in its order.
DVRX_SL VD oneMinusExpNegSmall(VD tau) {
    constexpr const auto& c = kOneMinusExpNegTerms;
    const VD x = -tau;
    const VD x2 = x * x, x4 = x2 * x2;
    const VD p01 = splat(c[0]) + splat(c[1]) * x, p23 = splat(c[2]) + splat(c[3]) * x;
    const VD p45 = splat(c[4]) + splat(c[5]) * x, p67 = splat(c[6]) + splat(c[7]) * x;
    const VD p03 = p01 + p23 * x2, p47 = p45 + p67 * x2;
    const VD estrin = tau * ((p03 + p47 * x4) + splat(c[8]) * (x4 * x4));
    VD r = splat(c[11]);
    for (int k = 10; k >= 0; --k)
        r = splat(c[k]) + x * r;
    return pick(tau <= 0.0625, estrin, tau * r);
}

/// integrateDataLanes for entries [0, n) of one group (n ≤ L; L entries readable).
DVRX_SL void integrateGroup(const TransferFunction& tf, const DataPieceLanes& t, int n,
                            const double* length, const double* sIn, const double* sOut,
                            SegmentColor* out) {
    const VD len = load<VD>(length), a = load<VD>(sIn), b = load<VD>(sOut);
    // dataSegmentShape's one-piece cases: positive length, not in the TF's transparent ends
    // (clearOver), and either sIn = sOut (both samples tf(sIn)) or the piece of the lower value
    // (pieceIndex: the control values at or below it, less one) interior and also holding the
    // upper one.
    const VD lo = pick(b < a, b, a), hi = pick(a < b, b, a); // std::min, std::max
    const VM valid = (iota() < splat(double(n))) & (len > 0.0) & ~(hi < splat(t.clearBelow)) &
                     ~(lo > splat(t.clearAbove));
    VD piece = splat(-1.0);
    for (int k = 0; k < t.points; ++k)
        piece += pick(lo >= splat(t.v[k]), splat(1.0), splat(0.0));
    const VM interior = (piece >= 0.0) & (piece <= splat(double(t.points - 2)));
    // The table's entry: the piece, or for a constant end its point (entry 0 or points − 1,
    // whose sample is taken with weight 0).
    const VI index = __builtin_convertvector(
        pick(piece < 0.0, splat(0.0), pick(interior, piece, splat(double(t.points - 1)))), VI);
    const VM same = valid & (a == b);
    VM take = same | (valid & (a != b) & interior & (lookup(t.v1, index) >= hi));
    VM series = take & ~take, closed = series, transparent = series;
    VD tau = splat(0.0), mean = tau, alpha = tau;
    VD inR = tau, inG = tau, inB = tau, outR = tau, outG = tau, outB = tau;
    if (any(take)) {
        // evalPiece at both ends (tf(v) where sIn = sOut: the same bits): a + d·clamp((v −
        // v0)/width, 0, 1) per channel inside a piece, the point itself at a constant end.
        const VD v0 = lookup(t.v, index), width = lookup(t.width, index);
        const VD wIn = pick(interior, clamp01((a - v0) / width), splat(0.0));
        const VD wOut = pick(interior, clamp01((b - v0) / width), splat(0.0));
        const VD ar = lookup(t.ar, index), ag = lookup(t.ag, index), ab = lookup(t.ab, index);
        const VD as = lookup(t.as, index), dr = lookup(t.dr, index), dg = lookup(t.dg, index);
        const VD db = lookup(t.db, index), ds = lookup(t.ds, index);
        inR = ar + dr * wIn, inG = ag + dg * wIn, inB = ab + db * wIn;
        outR = ar + dr * wOut, outG = ag + dg * wOut, outB = ab + db * wOut;
        const VD inS = as + ds * wIn, outS = as + ds * wOut;
        // integrateLinearPiece: {} without σ > 0; where the colour varies and τ ≤ kSeriesTau
        // the series; where it does not, c·(1 − e^{−τ}) (in lanes while τ ≤ ¼); the other
        // lanes go to the scalar code.
        transparent = take & (inS <= 0.0) & (outS <= 0.0);
        tau = splat(0.5) * (inS + outS) * len;
        const VM varies = (inR != outR) | (inG != outG) | (inB != outB);
        series = take & ~transparent & varies & (tau <= kSeriesTau);
        closed = take & ~transparent & ~varies & (tau <= 0.25);
        if (any(series))
            DVRX_SL_NS::series(pick(series, inS * len, splat(0.0)),
                               pick(series, splat(0.5) * (outS - inS) * len, splat(0.0)), mean,
                               alpha);
    }
    // fromSeries: C = c0·mean + c1·(α − mean); for the closed lanes c0·α.
    const VD rest = alpha - mean;
    VD r = inR * mean + outR * rest, g = inG * mean + outG * rest, bl = inB * mean + outB * rest;
    if (any(closed)) {
        alpha = pick(closed, oneMinusExpNegSmall(pick(closed, tau, splat(0.0))), alpha);
        r = pick(closed, inR * alpha, r);
        g = pick(closed, inG * alpha, g);
        bl = pick(closed, inB * alpha, bl);
    }
    const VM done = series | closed;
    for (int l = 0; l < n; ++l) {
        SegmentColor& o = out[l];
        if (done[l]) {
            o.alpha = alpha[l];
            o.color = {r[l], g[l], bl[l]};
            o.tau = tau[l];
        } else if (transparent[l]) {
            o = SegmentColor{};
        } else {
            // The few others (several TF pieces, larger τ, a TF of many points): one at a
            // time. (Their parts in lanes, collected over the batch, took as many
            // instructions as they saved: about two parts a segment.)
            o = integrateDataSegment(tf, length[l], sIn[l], sOut[l]);
        }
    }
}

DVRX_SL_ATTR void integrate(const TransferFunction& tf, const DataPieceLanes& t, int n,
                            const double* length, const double* sIn, const double* sOut,
                            SegmentColor* out) {
    if (t.points == 0) { // a TF of more points than the tables hold
        for (int i = 0; i < n; ++i)
            out[i] = integrateDataSegment(tf, length[i], sIn[i], sOut[i]);
        return;
    }
    for (int g = 0; g < n; g += L)
        integrateGroup(tf, t, std::min(L, n - g), length + g, sIn + g, sOut + g, out + g);
}

#undef DVRX_SL

} // namespace DVRX_SL_NS
