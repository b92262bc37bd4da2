#pragma once
/// \file ray_caster.h
/// The Embree ray caster of SPEC §4: `ray-face-data`, `ray-face-color`, `ray-regular` and
/// `ray-regular-color`. One traversal (cell_walk.h, or the face mesh of face_mesh.h with
/// `--traversal embree-faces`) and four segment models (core/segment_models.h); empty-space
/// skipping through brick_map.h; early ray termination; the §6 metrics through the one
/// MetricAccumulator. docs/raycast.md describes the contracts, defaults and counters.

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "core/algorithm.h"
#include "core/cell_count.h"
#include "core/metrics.h"
#include "core/regular_samples.h"
#include "core/segment.h"
#include "core/volume.h"
#include "raycast/cell_walk.h"
#include "raycast/face_mesh.h"

namespace dvrx::raycast {

/// The ray caster renders the face and regular models of core/segment_models.h (ray-exact has
/// its own tracer, raycast/ray_exact.h).
inline bool rayCasterModel(SegmentModel m) {
    return m == SegmentModel::FaceData || m == SegmentModel::FaceColor ||
           m == SegmentModel::Regular || m == SegmentModel::RegularColor;
}

/// The --algo name of a ray-order model ("ray-face-data", ...), from the catalogue.
std::string_view algorithmName(SegmentModel model);

// Early termination: dvrx::kOpaqueEpsilon (core/algorithm.h), shared with the projector.

/// One sample of the regular models, kept for the pdepth query of its cell.
struct RegularPiece {
    double tLo = 0, tHi = 0, alpha = 0;
    double luminance = 0; ///< of the sample's premultiplied colour (the intensity condition)
};

struct CasterRayResult {
    Rgba rgba;
    PixelMetrics metrics = PixelMetrics::miss();
    bool hit = false;
    bool terminatedEarly = false;
    int64_t cellsVisited = 0; ///< cells whose segment was integrated
    int64_t cellsSkipped = 0; ///< cells inside reported gaps
    int64_t queries = 0;      ///< Embree queries
    int64_t samples = 0;      ///< regular models: samples classified
};

/// Per-thread buffers (reused by every ray of a tile; no allocation per ray once warm).
struct CasterScratch {
    FaceScratch faces;
    std::vector<RegularPiece> pieces;
    /// ray-face-data's packets: a tile's traced rays (origin relative to the grid, direction,
    /// pixel) and their results, sized once per thread (not built again per tile).
    std::vector<glm::dvec3> origins, dirs;
    std::vector<glm::ivec2> pixels;
    std::vector<CasterRayResult> results;
};

class RayCaster {
public:
    /// Builds the brick map (skipping on) or the face mesh (`traversal == "embree-faces"`,
    /// which throws InputError above kFaceMeshMaxCells cells or for an unknown traversal).
    /// Keeps references to the volume's grid and TF and to the camera, which must outlive it.
    /// `brickCells`: brick edge for skipping (0: defaultBrickCells, the measured choice; the
    /// benchmark sweeps it).
    RayCaster(const Volume& volume, const Camera& camera, const RenderOptions& opt,
              SegmentModel model, int brickCells = 0);
    ~RayCaster();

    /// Trace one ray. `segments` receives every integrated cell segment (cell, t, s at the
    /// ends for the data models, α_k, C_k); `steps` every traversal step, gaps included.
    /// `front`: the pixel's A and I in front of the volume's cell window
    /// (RenderOptions::metricFront), or null.
    CasterRayResult trace(const Ray& ray, CasterScratch& scratch,
                          std::vector<Segment>* segments = nullptr,
                          std::vector<WalkStep>* steps = nullptr,
                          const double* front = nullptr) const;

    /// The whole image, TBB-parallel over 16×16 tiles; independent of the thread count.
    RenderResult render() const;

    /// The regular models' step h: RenderOptions::step, or when 0 defaultRegularStep(grid)
    /// (core/regular_samples.h, the rule proj-texture uses too).
    double step() const { return m_step; }
    const BrickMap* bricks() const { return m_bricks.get(); }
    double bvhBuildMs() const { return m_bvhMs; }

private:
    /// Gaps count their cells when a metric or RenderOptions::fullStats needs the count.
    bool countsSkipped() const { return m_measure || m_opt.fullStats; }

    /// ray-regular / ray-regular-color when neither a metric, a segment list nor the exact
    /// counters are asked for: the samples are taken straight from their points (each sample's
    /// cell from its coordinates, the bricks' flags and Embree for empty space), no cell walk.
    /// The image equals the walked one to rounding (docs/raycast.md, "Direct sampling").
    bool samplesDirectly() const {
        return (m_model == SegmentModel::Regular || m_model == SegmentModel::RegularColor) &&
               !m_measure && !m_opt.fullStats && !m_faces && !m_opt.segmentVisitor && !m_windowed;
    }
    /// kColor: ray-regular-color (classified corners interpolated), else ray-regular.
    template <bool kColor> CasterRayResult traceSamples(const Ray& ray) const;
    /// ray-regular's image render (samplesDirectly) with RenderOptions::rayPackets, on a CPU
    /// with vector lanes: the rays of a row go packetLanes() at a time through
    /// sample_packets.cpp's lanes, each skipping empty bricks as traceSamples does and
    /// sampling uniform ones. Without uniform bricks the image and counts are traceSamples'
    /// bit for bit; with them the image equals it to rounding (docs/raycast.md, "Ray
    /// packets").
    bool tracesPackets() const;
    /// ray-face-data's image render (traceDataImage's case, nothing asked per ray) with
    /// RenderOptions::rayPackets, on a CPU with AVX2 or AVX-512: the tile's rays streamed
    /// through vector lanes (raycast/face_packets.h), the same results bit for bit.
    bool tracesFacePackets() const;
    /// The regular models' sample planes of a ray clipped to `chord` (RegularSamples).
    RegularSamples samplePlanes(const Ray& ray, const RayChord& chord) const;
    /// A pixel the coverage mask drops (it meets no non-empty brick): transparent, only the
    /// hit counted.
    CasterRayResult culledRay(const Ray& ray) const;
    /// traceSamples<false> for n ≤ kPacketRays rays, out[l] for rays[l].
    void tracePacket(const Ray* rays, int n, CasterRayResult* out) const;
    /// ray-face-data when only the image is asked for (no metric, segment list or exact
    /// counters): the walk's segments are integrated in batches (core DataSegmentBatch), the
    /// image bit for bit traceWith's (docs/raycast.md, "Batched segments").
    CasterRayResult traceDataImage(CellWalk& walk) const;

    /// Image renders with skipping and no counted gaps: which pixels' rays can meet a
    /// non-empty brick (row-major, 1 = trace). A pixel is dropped when its centre lies more
    /// than one pixel outside the bounding rectangle of every non-empty brick's projected
    /// corners, so its ray, which would be one gap, is never walked. Empty (trace every
    /// pixel) otherwise, and when a brick corner is not in front of a perspective eye.
    std::vector<uint8_t> coverage() const;

    template <bool kMeasured, class Walk>
    CasterRayResult traceWith(Walk& walk, const Ray& ray, CasterScratch& scratch,
                              std::vector<Segment>* segments, std::vector<WalkStep>* steps,
                              const double* front) const;

    const Volume m_volume;
    const Camera& m_camera;
    RenderOptions m_opt;
    SegmentModel m_model;
    WalkBox m_box; ///< the clip and tie tolerance every ray shares
    double m_step = 0;
    bool m_measure = false;    ///< some metric requested
    bool m_needValues = false; ///< vmin / vmax requested: no skipping before the condition
    bool m_intensity = false;  ///< metrics stop at an intensity: segments need their luminance
    /// The volume has a cell window (core/volume.h): the cells outside it are walked as gaps,
    /// and the image paths that composite without a cell walk (direct sampling, batches) are off.
    bool m_windowed = false;
    std::unique_ptr<BrickMap> m_bricks;
    std::unique_ptr<FaceMesh> m_faces;
    double m_bvhMs = 0, m_faceMs = 0;
};

/// Render with one of the four models (the registry's entry points).
RenderResult renderRayCaster(const Volume& volume, const Camera& camera, const RenderOptions& opt,
                             SegmentModel model);

} // namespace dvrx::raycast
