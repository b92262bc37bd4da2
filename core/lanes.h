#pragma once
/// \file lanes.h
/// Data segments integrated eight at a time in vector lanes, each lane with the scalar code's
/// operations in its order (the same bits): DataSegmentBatch's finish(); core/segment_models.h
/// is the interface. Run-time dispatch to AVX-512F, AVX2 or the build's baseline
/// (core/lanes_kernel.inc).

#include <cstdint>

#include "core/transfer_function.h"

namespace dvrx {
struct SegmentColor;
}

namespace dvrx::detail {

/// A TF's control values and interior pieces as flat arrays the lanes index: piece i (as
/// TransferFunction::pieceIndex numbers them, 0 ≤ i ≤ points − 2) is [v[i], v1[i]) with
/// width = v1 − v, base sample a = point i and slope d = point i+1 − point i, per channel —
/// evalPiece's own operands, so the same bits.
struct DataPieceLanes {
    static constexpr int kMaxPoints = 32;
    /// The TF's points when 2 … kMaxPoints, else 0: no segment is taken by the lanes.
    int points = 0;
    double clearBelow = 0, clearAbove = 0; ///< TransferFunction::clearOver's bounds
    double v[kMaxPoints], v1[kMaxPoints], width[kMaxPoints];
    double ar[kMaxPoints], ag[kMaxPoints], ab[kMaxPoints], as[kMaxPoints];
    double dr[kMaxPoints], dg[kMaxPoints], db[kMaxPoints], ds[kMaxPoints];
    explicit DataPieceLanes(const TransferFunction& tf);
};

/// out[i] = integrateDataSegment(tf, length[i], sIn[i], sOut[i]) for i < n ≤ 8; the three
/// inputs have 8 readable entries each (those past n are ignored).
void integrateDataLanes(const TransferFunction& tf, const DataPieceLanes& pieces, int n,
                        const double* length, const double* sIn, const double* sOut,
                        SegmentColor* out);

/// The lanes' instruction set: 8 (AVX-512F), 4 (AVX2) or 2 (the build's baseline; SSE2 on
/// x86-64), by default the widest the CPU has (detected once per process).
int dataLanesWidth();
void setDataLanesWidth(int width);

} // namespace dvrx::detail
