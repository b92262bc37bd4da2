#pragma once
/// \file projector.h
/// The scanline cell projector (SPEC §4 "cell projection"): every cell is projected onto the
/// screen in visibility order, its silhouette split into the ≤ 7 polygons where one front face
/// and one back face overlap (Kim & Pang, Figure 4.1), and each covered pixel receives one
/// *fragment* — the ray's segment through that cell — whose (C_k, α_k) comes from the chosen
/// segment model. docs/projection.md describes the fill rule, the incremental face parameters
/// and the parallel scheme.
///
/// Contract of the fragments of one pixel (the tests check every point): they arrive in the
/// compositing order (front to back, or back to front with Order::BackToFront); their
/// intervals [tIn, tOut] are disjoint, each of positive length, and together with the cells
/// skipped as transparent they tile the pixel ray's chord through the volume, cell for cell
/// the list a float64 cell walk of the same ray produces (core/cell_count.h).

#include <cstdint>
#include <functional>

#include <glm/glm.hpp>

#include "core/algorithm.h"
#include "core/volume.h"
#include "projection/visibility_order.h"

namespace dvrx::projection {

/// How a fragment's (C_k, α_k) is computed (SPEC §4).
/// The projector renders the face, regular-colour (proj-texture) and Gouraud models of
/// core/segment_models.h.
inline bool projectorModel(SegmentModel m) {
    return m == SegmentModel::FaceData || m == SegmentModel::FaceColor ||
           m == SegmentModel::RegularColor || m == SegmentModel::Gouraud;
}

/// The --algo name of a cell-projection model ("proj-face-data", ...), from the catalogue.
const char* modelName(SegmentModel m);

struct ProjectionOptions {
    SegmentModel model = SegmentModel::FaceData;
    Order order = Order::FrontToBack; ///< compositing order; both give the same image
    int tileSize = 64;                ///< screen tiles processed in parallel (pixels)
    int brickSize = 8;                ///< cells per brick edge for empty-space skipping
    /// Image-only proj-face-data and proj-face-color project a brick whose vertices hold one
    /// value as one box
    /// (docs/projection.md, "Uniform bricks"); false: cell by cell, as with metrics.
    bool uniformBricks = true;
};

/// One (cell, pixel) fragment: the projection basis of SPEC §5.
struct Fragment {
    int x = 0, y = 0;                  ///< pixel
    int64_t cell = -1;                 ///< cell id (SPEC §1)
    double tIn = 0, tOut = 0;          ///< world distance along the pixel's ray (Camera::pixelRay)
    double sIn = 0, sOut = 0;          ///< data value on the front / back face
    double alpha = 0;                  ///< α_k
    glm::dvec3 color{0.0};             ///< C_k, premultiplied
    int frontFace = -1, backFace = -1; ///< faces 2·axis + side (side 1: the upper face)
};

/// Called for every fragment a render produces, from the worker threads: it must be safe to
/// call concurrently for different pixels (the fragments of one pixel come from one thread, in
/// the order of the contract above).
using FragmentVisitor = std::function<void(const Fragment&)>;

/// Render `volume` through `camera`. RenderResult holds R,G,B,A and the requested metric
/// channels (row y = 0 on top, index y·W + x) and stats: "cells_projected",
/// "cells_skipped", "fragments", "fragments_dropped" (shorter than the tie tolerance),
/// "overlaps" (a fragment starting before the previous one ended: must be 0), "holes" (a gap
/// in a pixel's fragments not explained by skipped cells: must be 0).
/// Throws InputError("", "camera", ...) for a perspective eye that does not see the whole
/// volume in front of it (an eye inside the volume or beside it).
RenderResult renderProjection(const Volume& volume, const Camera& camera, const RenderOptions& opt,
                              const ProjectionOptions& popt, const FragmentVisitor& visitor = {});

} // namespace dvrx::projection
