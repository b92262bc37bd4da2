#pragma once
/// \file decomposition.h
/// The k-d decomposition of a grid's cells into N regions for data-parallel rendering
/// (docs/distributed.md), and the one visibility order of its regions for a view.
///
/// Regions are boxes of cells [lo, hi) (core/volume.h's CellWindow): every cell belongs to
/// exactly one region, and two neighbouring regions share the vertex layer on their common
/// plane (the ghost vertices each needs for its own boundary cells). Built from the cell
/// dimensions alone, so every rank computes the same decomposition before reading any data.

#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/layered_image.h"
#include "core/metrics.h"
#include "core/volume.h"

namespace dvrx::mpi {

/// One node of the k-d tree: a leaf (region ≥ 0) or a split of its box at cell plane `plane`
/// on `axis` (cells with index < plane go to `low`, the others to `high`).
struct KdNode {
    int region = -1; ///< leaf: the region (rank); −1 for a split
    int axis = 0;
    int plane = 0; ///< cell index of the split plane (vertex layer shared by both children)
    int low = -1, high = -1;
};

struct Decomposition {
    std::vector<CellWindow> regions; ///< by region index (the rank that renders it)
    std::vector<KdNode> nodes;       ///< nodes[0] is the root

    /// The regions front to back for `camera`, the same for every pixel: at each split, the
    /// child on the eye's side first (orthographic: the sign of the view direction on the
    /// split axis; perspective: the eye against the split plane). Rays that never cross a split
    /// plane (parallel to it) may take either order; both give the same image.
    std::vector<int> visibilityOrder(const Grid& grid, const Camera& camera) const;
};

/// Split `cellDims` into `n` ≥ 1 regions: recursively, the longest axis of the box (in cells;
/// the first of equals) at the plane that gives the low child ⌊n/2⌋/n of its cells (rounded
/// down), ⌊n/2⌋ regions to the low child and the rest to the high one. Uneven n work; with more
/// regions than cells along the way a region can be empty (lo == hi on an axis).
Decomposition decompose(glm::ivec3 cellDims, int n);

/// Front-to-back over of premultiplied RGBA pixels, interleaved (4 floats a pixel): back =
/// front ∘ back, in float64, stored as float32. The one compositing of partial images, at the
/// MPI root (gather), in the MPI reduction operator and in the tests.
void overInto(const float* front, float* back, size_t pixels);

/// The R, G, B, A channels of `image` interleaved (4 floats a pixel), and back.
std::vector<float> interleavedRgba(const LayeredImage& image);
LayeredImage rgbaImage(const std::vector<float>& rgba, int width, int height);

/// The opacity and intensity in front, per pixel (A, I: 2 doubles a pixel), of a region behind
/// `front`: back = front ∘ back, A = A_f + (1 − A_f)·A_b, I = I_f + (1 − A_f)·I_b.
void frontInto(const double* front, double* back, size_t pixels);

/// The metric channels of one region's render as records of kMetricCount floats a pixel
/// (indexed by Metric; absent channels 0), and back into `image` for the metrics of `set`.
std::vector<float> metricRecords(const LayeredImage& image, const MetricSet& set);
void addMetricChannels(LayeredImage& image, const std::vector<float>& records,
                       const MetricSet& set);
/// Combine the metric records of two regions, `front` before `back` along every ray (a
/// region's record: its own cells' share, RenderOptions::metricFront): back = front ∘ back.
/// A region with no counted cell (ncells 0) is neutral; otherwise ncells and nsamples add,
/// vdist and pdepth are the back one's (the last region with cells holds the condition's cell,
/// or the ray's last), reached is either, vmin/vmax the least/largest, first the front one's
/// when it has one.
void metricsInto(const float* front, float* back, size_t pixels);

/// Number of cells of a window (0 when empty).
int64_t windowCells(const CellWindow& w);

} // namespace dvrx::mpi
