#pragma once
/// \file segment.h
/// Segments of a ray (SPEC §2, §5) and the compositing helpers every algorithm uses.
///
/// A ray's path through the volume is cut by cell faces into segments, one per cell traversed
/// with positive length. Colours are premultiplied by opacity everywhere.

#include <cstdint>

#include <glm/glm.hpp>

namespace dvrx {

/// One segment of the ray basis: (cell, t_in, t_out, s_in, s_out, α_k, C_k).
/// t is world distance along the ray from its origin; s the data value at entry and exit.
struct Segment {
    int64_t cell = -1;
    double tIn = 0, tOut = 0;
    double sIn = 0, sOut = 0;
    double alpha = 0;      ///< opacity of the segment, 1 − exp(−∫σ)
    glm::dvec3 color{0.0}; ///< premultiplied colour of the segment alone
};

/// A segment as an algorithm streams it to a visitor: the pixel it belongs to and the segment
/// itself. Ray algorithms stream a pixel's segments front to back (the ray basis); projection
/// algorithms stream cell by cell in visibility order (the projection basis).
struct SegmentRecord {
    int x = 0, y = 0;
    Segment segment;
};

/// Accumulated premultiplied colour and opacity.
struct Rgba {
    glm::dvec3 color{0.0};
    double alpha = 0;
};

/// Front-to-back: C += (1−A)·C_k, A += (1−A)·α_k.
inline void compositeFrontToBack(Rgba& acc, double alphaK, glm::dvec3 colorK) {
    const double t = 1.0 - acc.alpha;
    acc.color += t * colorK;
    acc.alpha += t * alphaK;
}

/// Back-to-front with the over operator: C = C_k + (1−α_k)·C, A = α_k + (1−α_k)·A.
/// Segments must be given from the back of the ray to the front.
inline void compositeBackToFront(Rgba& acc, double alphaK, glm::dvec3 colorK) {
    const double t = 1.0 - alphaK;
    acc.color = colorK + t * acc.color;
    acc.alpha = alphaK + t * acc.alpha;
}

} // namespace dvrx
