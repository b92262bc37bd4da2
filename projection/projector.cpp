#include "projection/projector.h"

#include "core/ray_box.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "core/cell_count.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/regular_samples.h"
#include "core/render_harness.h"
#include "core/render_image.h"
#include "core/segment.h"
#include "core/segment_models.h"
#include "projection/footprint.h"
#include "projection/screen_mapping.h"

namespace dvrx::projection {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kFragmentBatch = 64;
/// Relative distance of a projected vertex to a pixel-centre line that counts as on it (about
/// 500 ULP: rounding of the float64 screen mapping, far below any real offset a ray resolves).
constexpr double kCentreSnap = 1e-13;
// A pixel stops taking fragments once A ≥ 1 − kOpaqueEpsilon (core/algorithm.h, shared with
// the ray caster) and the metric condition held.
/// Conservative widening of scan bounds (pixels); the exact edge tests decide coverage.
constexpr double kScanBand = 1e-7;
/// Footprints whose pixel box is at most this many pixels wide skip the silhouette's x-range.
constexpr int kNarrowSpan = 4;

// A tile's per-pixel data is split into what every fragment reads (PixelRay, PixelState:
// 120 bytes a pixel, so that a 64² tile's stays in a core's L2 cache) and what only some models
// and the metrics read (RayExtra, PixelMeasure).

/// One pixel's primary ray, relative to the grid origin, and its chord through the volume.
struct PixelRay {
    glm::dvec3 o{0.0}, d{0.0};
    double tEntry = 0, tExit = 0, eps = 0;
};

/// The rest of a pixel's ray.
struct RayExtra {
    RegularSamples samples; ///< proj-texture: the samples on the shared planes (SPEC §4)
    /// With a cell window: the part of the chord inside it, the only part the metrics count
    /// (RenderOptions::metricFront); the whole chord otherwise.
    WindowSpan span;
    bool hit = false;
};

/// What the metric accumulator needs to replay one fragment (back-to-front mode keeps these).
struct FragmentRecord {
    double tIn = 0, tOut = 0, alpha = 0, vMin = 0, vMax = 0;
    double p0 = 0, p1 = 0; ///< model parameters of the depth query: sIn/sOut or σ_in/σ_out
    double lum = 0;        ///< luminance of the fragment's colour (the intensity condition)
    double q0 = 0, q1 = 0; ///< face-color: luminance of the classified colour at entry / exit
    int64_t cell = -1;
    int samples = 0;
    int32_t prev = -1; ///< back-to-front: the fragment behind this one
};

struct PixelState {
    Rgba acc;
    double tLast = 0; ///< end of the last fragment (front to back) / start (back to front)
    double memoT = 0; ///< planeCrossingT of plane memoPlane (axis + 3·index) on the pixel's ray
    int memoPlane = -1;
    bool done = false; ///< early exit
};

/// A pixel's metric state (only when the render measures).
struct PixelMeasure {
    PixelMeasure(double threshold, StopKind stop) : metrics(threshold, stop) {}
    MetricAccumulator metrics;
    int64_t fedCells = 0; ///< cells given to the metrics so far
    int32_t head = -1;    ///< back to front: the front-most recorded fragment
};

/// Everything the tiles share, read-only.
struct Context {
    const Grid* grid = nullptr;
    const TransferFunction* tf = nullptr;
    const Camera* camera = nullptr;
    ScreenMapping mapping;
    ProjectionOptions popt;
    const RenderOptions* opt = nullptr;
    const FragmentVisitor* visitor = nullptr;
    bool measure = false;   ///< any metric requested
    bool intensity = false; ///< the metrics stop at an intensity: fragments keep their luminance
    bool skipping = false;  ///< transparent cells are not projected
    bool earlyExit = false;
    double step = 0; ///< proj-texture sample spacing h
    glm::ivec3 cellDims{0};
    glm::dvec3 spacing{1.0}, upper{0.0};
    glm::dvec3 invSpacing{1.0};   ///< 1 / spacing, as the ray caster's (WalkBox::invSpacing)
    const WalkBox* box = nullptr; ///< the clip and tie tolerance of every pixel's ray
    /// The cells whose fragments are composited (core/volume.h); the others are not projected.
    CellWindow window;
    bool windowed = false;
    VisibilityOrder order;
    std::vector<int> brickAxis[3];
    std::vector<std::vector<int>> slabsInBrick[3];
    /// Per brick, in x-fastest order: kBrickTransparent (σ = 0 over its values), kBrickSolid
    /// (σ > 0 over all of them: no cell of it is transparent) or kBrickMixed.
    std::vector<uint8_t> brickKind;
    /// Image-only proj-face-data (no metric, no visitor, no window): bricks whose vertices all
    /// hold one value are projected as one box (TileRenderer::projectUniformBrick).
    bool uniformBricks = false;
    std::vector<float> brickUniform; ///< per brick: that value, NaN when the brick is not uniform
    std::vector<glm::dvec4> brickScreen; ///< per brick: x0, y0, x1, y1 of its projected box
    glm::ivec3 brickCount{0};
    /// Orthographic: every cell's quads, edges and ownership (CellFootprint::buildFrom).
    FootprintTemplate footprint;
    /// Orthographic: toScreen(0) and per axis a, toScreen(n·s_a·e_a) − toScreen(0) for each
    /// vertex index n (project()).
    bool affine = false;
    glm::dvec2 latticeBase{0.0};
    std::vector<glm::dvec2> latticeAxis[3];

    Context(const Camera& cam, glm::dvec3 origin) : mapping(cam, origin) {}

    /// A grid vertex on the screen. A coordinate within rounding of a pixel-centre line
    /// (x + 0.5 or y + 0.5) is put exactly on it: toScreen is the float64 inverse of the
    /// pixel → ray mapping and can land a vertex that the ray passes through a few ULP to
    /// either side of the centre; on the line the fill rule decides, as the ray caster's tie
    /// convention does (found by `dvrx stress`, off-axis/1e-7-rad-x: a box edge 4e-16 px below
    /// a row of centres dropped the row).
    ///
    /// Orthographic, toScreen is affine: the vertex is base + X[i] + Y[j] + Z[k] from per-axis
    /// tables of toScreen (latticeAxis), a few ULP from toScreen itself (far inside the snap's
    /// 500) and, as before, a function of (i, j, k) alone, so every cell, brick and tile that
    /// shares a vertex has its bits — without two divisions a vertex.
    glm::dvec2 project(int i, int j, int k) const {
        glm::dvec2 s =
            affine ? ((latticeBase + latticeAxis[0][size_t(i)]) + latticeAxis[1][size_t(j)]) +
                         latticeAxis[2][size_t(k)]
                   : mapping.toScreen(glm::dvec3(double(i) * spacing.x, double(j) * spacing.y,
                                                 double(k) * spacing.z));
        for (int a = 0; a < 2; ++a) {
            const double line = std::floor(s[a]) + 0.5;
            if (std::abs(s[a] - line) <= kCentreSnap * std::max(1.0, std::abs(s[a])))
                s[a] = line;
        }
        return s;
    }
    bool dataModel() const {
        return popt.model == SegmentModel::FaceData || popt.model == SegmentModel::Gouraud;
    }
};

/// Facing of the six faces of the box between the vertex indices lo and hi (a cell, or a
/// uniform brick), from the exact tests the walks use.
FaceFacing boxFacing(const Context& c, glm::ivec3 lo, glm::ivec3 hi) {
    FaceFacing facing;
    const glm::dvec3 eye = c.mapping.eyeRel(), f = c.mapping.forward();
    for (int a = 0; a < 3; ++a) {
        const double pLo = double(lo[a]) * c.spacing[a];
        const double pHi = double(hi[a]) * c.spacing[a];
        if (!c.mapping.perspective()) {
            facing.f[size_t(2 * a)] =
                f[a] > 0 ? Facing::Front : (f[a] < 0 ? Facing::Back : Facing::EdgeOn);
            facing.f[size_t(2 * a + 1)] =
                f[a] < 0 ? Facing::Front : (f[a] > 0 ? Facing::Back : Facing::EdgeOn);
        } else {
            facing.f[size_t(2 * a)] =
                eye[a] < pLo ? Facing::Front : (eye[a] > pLo ? Facing::Back : Facing::EdgeOn);
            facing.f[size_t(2 * a + 1)] =
                eye[a] > pHi ? Facing::Front : (eye[a] < pHi ? Facing::Back : Facing::EdgeOn);
        }
    }
    return facing;
}

constexpr uint8_t kBrickMixed = 0, kBrickTransparent = 1, kBrickSolid = 2;

/// proj-face-data's pending fragments, integrated together (SegmentBatch: the same bits at any
/// capacity): up to eight AVX-512 groups a call. marschner-lobb-dense 512², 2 threads: 0.486 s
/// at 8, 0.461 at 16, 0.449 at 32, 0.441 at 64; with σ × 200, where most rays stop early and
/// fragments pending behind an opaque one are integrated for nothing, 0.337 at 8, 0.342 at 64
/// (docs/projection.md).
using FragmentBatch = SegmentBatch<kFragmentBatch>;

/// Counters of one tile, summed at the end.
struct TileStats {
    int64_t projected = 0, skipped = 0, fragments = 0, dropped = 0, overlaps = 0, holes = 0;
    int64_t gouraudFallback = 0;
    int64_t uniformBricks = 0;     ///< uniform bricks projected as one box (per tile reached)
    int64_t uniformEdgePixels = 0; ///< their pixels left to the brick's cells (the margin)
};

/// A pixel centre within this distance (pixels) of a uniform brick's projected silhouette takes
/// the brick's cells instead of the box: there the box's long edges and its cells' short ones
/// may round to different sides (kScanBand's margin, far above the rounding of a projection).
constexpr double kUniformMargin = 1e-7;

TfSample bilinearSample(const std::array<TfSample, 8>& c, int face, double u, double v) {
    const std::array<int, 4>& k = kFaceBilinearCorners[size_t(face)];
    const TfSample s0 = lerp(c[size_t(k[0])], c[size_t(k[1])], u);
    const TfSample s1 = lerp(c[size_t(k[2])], c[size_t(k[3])], u);
    return lerp(s0, s1, v);
}

double bilinearValue(const CellCorners<double>& c, int face, double u, double v) {
    const std::array<int, 4>& k = kFaceBilinearCorners[size_t(face)];
    const std::array<double, 4> q = {c[size_t(k[0])], c[size_t(k[1])], c[size_t(k[2])],
                                     c[size_t(k[3])]};
    return bilinear(q, u, v);
}

/// One screen tile: its pixels' rays and states, the cells projected onto it, in order.
class TileRenderer {
public:
    TileRenderer(const Context& ctx, const Tile& tile)
        : m_ctx(ctx), m_tile(tile), m_classify(*ctx.tf),
          m_leanOk(!ctx.measure && !(ctx.visitor && *ctx.visitor)), m_batch(*ctx.tf) {
        const int w = tile.x1 - tile.x0, h = tile.y1 - tile.y0;
        m_w = w;
        const size_t n = size_t(w) * size_t(h);
        m_rays.resize(n);
        m_extra.resize(n);
        m_states.resize(n);
        if (ctx.measure)
            m_measure.assign(n, PixelMeasure(ctx.opt->threshold, ctx.opt->stop));
        if (ctx.uniformBricks)
            m_filter.assign(n, 0);
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x) {
                const size_t i = index(x, y);
                PixelRay& pr = m_rays[i];
                RayExtra& ex = m_extra[i];
                const Ray world = ctx.camera->pixelRay(x, y);
                pr.o = world.origin - ctx.grid->origin();
                pr.d = world.dir;
                RayChord chord;
                ex.hit = ctx.box->clip(pr.o, pr.d, chord);
                if (chord.meets) {
                    pr.tEntry = chord.t0;
                    pr.tExit = chord.t1;
                    pr.eps = chord.eps;
                }
                if (ex.hit && ctx.popt.model == SegmentModel::RegularColor)
                    ex.samples = RegularSamples(
                        ctx.step, glm::dot(world.origin - ctx.camera->eye(), ctx.camera->forward()),
                        glm::dot(world.dir, ctx.camera->forward()), pr.tEntry, pr.tExit);
                ex.span = WindowSpan{pr.tEntry, pr.tExit, true};
                if (ex.hit && ctx.windowed)
                    ex.span = windowSpan(*ctx.grid, ctx.window, pr.o, pr.d, pr.tEntry, pr.tExit);
                if (ctx.measure) {
                    PixelMeasure& pm = m_measure[i];
                    pm.metrics.beginRay(pr.tEntry);
                    if (ctx.opt->metricFront) {
                        const double* f =
                            ctx.opt->metricFront->data() +
                            2 * (size_t(y) * size_t(ctx.camera->imageWidth()) + size_t(x));
                        pm.metrics.setFront(f[0], f[1]);
                    }
                }
                PixelState& st = m_states[i];
                st.tLast = ctx.popt.order == Order::FrontToBack ? pr.tEntry : pr.tExit;
                if (!ex.hit)
                    st.done = true;
            }
    }

    /// Project the cells that reach the tile, then close its pixels. False when the render's
    /// cancel token read cancelled between two bricks: the tile is then incomplete (and the
    /// render throws Cancelled, core/render_harness.h).
    bool run() {
        const Context& c = m_ctx;
        const CancelToken* cancel = c.opt->cancel;
        const int B = c.popt.brickSize;
        for (int bz : c.brickAxis[2])
            for (int by : c.brickAxis[1])
                for (int bx : c.brickAxis[0]) {
                    const size_t bi =
                        size_t(bx) +
                        size_t(c.brickCount.x) * (size_t(by) + size_t(c.brickCount.y) * size_t(bz));
                    const glm::dvec4 sb = c.brickScreen[bi];
                    if (sb.z < m_tile.x0 + 0.5 - kScanBand || sb.x > m_tile.x1 - 0.5 + kScanBand ||
                        sb.w < m_tile.y0 + 0.5 - kScanBand || sb.y > m_tile.y1 - 0.5 + kScanBand)
                        continue;
                    m_brickSolid = c.brickKind[bi] == kBrickSolid;
                    if (c.skipping && c.brickKind[bi] == kBrickTransparent) {
                        m_stats.skipped += int64_t(c.slabsInBrick[0][size_t(bx)].size()) *
                                           int64_t(c.slabsInBrick[1][size_t(by)].size()) *
                                           int64_t(c.slabsInBrick[2][size_t(bz)].size());
                        continue;
                    }
                    (void)B;
                    // One tile of a large volume projects many bricks: a cancel stops it here.
                    if (cancel && cancel->cancelled())
                        return false;
                    const bool uniform = c.uniformBricks && !std::isnan(c.brickUniform[bi]);
                    if (uniform && projectUniformBrick({bx, by, bz}, c.brickUniform[bi]) == 0)
                        continue; // no pixel near the box's silhouette: its cells are not needed
                    // With a uniform brick: its cells for the pixels near its silhouette only.
                    m_filterActive = uniform;
                    projectLattice({bx, by, bz});
                    for (int k : c.slabsInBrick[2][size_t(bz)])
                        for (int j : c.slabsInBrick[1][size_t(by)])
                            for (int i : c.slabsInBrick[0][size_t(bx)])
                                projectCell({i, j, k});
                    if (uniform) {
                        for (const size_t i : m_filtered)
                            m_filter[i] = 0;
                        m_filtered.clear();
                        m_filterActive = false;
                    }
                }
        flushBatch();
        finish();
        return true;
    }

    const TileStats& stats() const { return m_stats; }
    /// Final colour and metrics of a pixel of the tile.
    const Rgba& rgba(int x, int y) const { return m_statesConst(x, y).acc; }
    const PixelMetrics& metrics(int x, int y) const {
        return m_metrics[size_t(y - m_tile.y0) * size_t(m_w) + size_t(x - m_tile.x0)];
    }

private:
    /// Index of pixel (x, y) in the tile's arrays.
    size_t index(int x, int y) const {
        return size_t(y - m_tile.y0) * size_t(m_w) + size_t(x - m_tile.x0);
    }
    PixelRay& ray(int x, int y) { return m_rays[index(x, y)]; }
    PixelState& state(int x, int y) { return m_states[index(x, y)]; }
    const PixelState& m_statesConst(int x, int y) const { return m_states[index(x, y)]; }

    /// The screen positions of the brick's vertices, once per brick and tile (each vertex is
    /// shared by up to 8 cells): Context::project of the integer vertex, the same bits as
    /// projecting it per cell.
    void projectLattice(glm::ivec3 brick) {
        const int B = m_ctx.popt.brickSize;
        m_latLo = brick * B;
        const glm::ivec3 hi = glm::min(m_latLo + B, m_ctx.cellDims);
        m_latDims = hi - m_latLo + 1;
        m_lattice.resize(size_t(m_latDims.x) * size_t(m_latDims.y) * size_t(m_latDims.z));
        size_t n = 0;
        for (int k = m_latLo.z; k <= hi.z; ++k)
            for (int j = m_latLo.y; j <= hi.y; ++j)
                for (int i = m_latLo.x; i <= hi.x; ++i)
                    m_lattice[n++] = m_ctx.project(i, j, k);
    }

    /// The tile's pixels whose centres may lie in the projection of `screen` (its bounding box,
    /// widened by kScanBand; the fill rule decides): rows y0…y1, columns xa…xb. False if none.
    bool pixelBox(const std::array<glm::dvec2, 8>& screen, int& y0, int& y1, int& xa,
                  int& xb) const {
        glm::dvec2 smin = screen[0], smax = screen[0];
        for (const auto& p : screen) {
            smin = glm::min(smin, p);
            smax = glm::max(smax, p);
        }
        return pixelRange(smin, smax, y0, y1, xa, xb);
    }
    /// pixelBox of the screen box [smin, smax].
    bool pixelRange(glm::dvec2 smin, glm::dvec2 smax, int& y0, int& y1, int& xa, int& xb) const {
        y0 = std::max(m_tile.y0, int(std::ceil(smin.y - 0.5 - kScanBand)));
        y1 = std::min(m_tile.y1 - 1, int(std::floor(smax.y - 0.5 + kScanBand)));
        xa = std::max(m_tile.x0, int(std::ceil(smin.x - 0.5 - kScanBand)));
        xb = std::min(m_tile.x1 - 1, int(std::floor(smax.x - 0.5 + kScanBand)));
        return y0 <= y1 && xa <= xb;
    }

    FaceFacing facingOf(glm::ivec3 lo, glm::ivec3 hi) const { return boxFacing(m_ctx, lo, hi); }

    /// A fragment's depths on the pixel's own ray: the exact plane-crossing expression every
    /// walk uses, so that adjacent cells share their boundary bit for bit, snapped to the
    /// chord's ends within its tie tolerance. The crossing of the plane the next box in the
    /// compositing order shares with this one is kept with the pixel (memoPlane, memoT): that
    /// box reads it instead of dividing again (the same value). False, counted as dropped, when
    /// the fragment is not longer than the tolerance.
    [[gnu::always_inline]] bool fragmentDepths(PixelState& st, const PixelRay& pr, int inAxis,
                                               int inIndex, int outAxis, int outIndex, double& tIn,
                                               double& tOut) {
        const int inPlane = inAxis + 3 * inIndex, outPlane = outAxis + 3 * outIndex;
        tIn = st.memoPlane == inPlane ? st.memoT : planeT(pr, inAxis, inIndex);
        tOut = st.memoPlane == outPlane ? st.memoT : planeT(pr, outAxis, outIndex);
        if (m_ctx.popt.order == Order::FrontToBack) {
            st.memoPlane = outPlane;
            st.memoT = tOut;
        } else {
            st.memoPlane = inPlane;
            st.memoT = tIn;
        }
        if (std::abs(tIn - pr.tEntry) <= pr.eps)
            tIn = pr.tEntry;
        if (std::abs(tOut - pr.tExit) <= pr.eps)
            tOut = pr.tExit;
        if (!(tOut - tIn > pr.eps)) {
            ++m_stats.dropped;
            return false;
        }
        return true;
    }

    /// planeCrossingT on the pixel's ray (the same expression), its vectors read by index without
    /// glm's per-component switch.
    [[gnu::always_inline]] double planeT(const PixelRay& pr, int axis, int index) const {
        return (double(index) * (&m_ctx.spacing.x)[axis] - (&pr.o.x)[axis]) / (&pr.d.x)[axis];
    }

    /// Project one cell onto the tile and hand each covered pixel its fragment.
    void projectCell(glm::ivec3 cell) {
        const Context& c = m_ctx;
        const Grid& g = *c.grid;
        if (c.windowed && !c.window.contains(cell))
            return; // another region's cell (a distributed render's partial)
        // Footprint: the 8 corners on the screen (the same bits in every cell sharing them),
        // from the brick's lattice; a cell whose box holds no pixel centre of the tile is left
        // before its data are read.
        std::array<glm::dvec2, 8> screen;
        {
            const glm::ivec3 l = cell - m_latLo;
            const size_t sx = 1, sy = size_t(m_latDims.x), sz = sy * size_t(m_latDims.y);
            const size_t base = size_t(l.x) + sy * size_t(l.y) + sz * size_t(l.z);
            for (int n = 0; n < 8; ++n)
                screen[size_t(n)] =
                    m_lattice[base + ((n & 1) ? sx : 0) + ((n & 2) ? sy : 0) + ((n & 4) ? sz : 0)];
        }
        int y0, y1, xa, xb;
        // Orthographic: the box's sides are the template's extreme corners (another corner may
        // lie beyond by rounding, far inside kScanBand's margin: the same pixels).
        const FootprintTemplate& t = c.footprint;
        if (!(t.usable()
                  ? pixelRange({screen[size_t(t.boxCorner(0))].x, screen[size_t(t.boxCorner(1))].y},
                               {screen[size_t(t.boxCorner(2))].x, screen[size_t(t.boxCorner(3))].y},
                               y0, y1, xa, xb)
                  : pixelBox(screen, y0, y1, xa, xb)))
            return;

        // Transparent cells give α = 0 fragments: not projected (the metrics count them).
        const CellCorners<double> data = g.corners<double>(cell);
        std::array<TfSample, 8>& classified = m_classified;
        const bool colorModel = !c.dataModel();
        if (colorModel) {
            classified = classifyCorners(m_classify, data);
            bool anySigma = false;
            for (const TfSample& s : classified)
                anySigma = anySigma || s.sigma > 0.0;
            if (c.skipping && !anySigma) {
                ++m_stats.skipped;
                return;
            }
        } else if (c.skipping && !m_brickSolid) {
            // σ(lo) > 0 already rules out transparency (maxSigma ≥ σ(lo)): most dense cells.
            // (A solid brick, σ > 0 over all its values, has no transparent cell to look for.)
            double lo = data[0], hi = data[0];
            for (double v : data) {
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
            if (!((*c.tf)(lo).sigma > 0.0) && c.tf->transparentOver(lo, hi)) {
                ++m_stats.skipped;
                return;
            }
        }
        ++m_stats.projected;

        CellFootprint& fp = m_footprint; // build() sets every part it reads later
        if (!c.footprint.usable() || !fp.buildFrom(c.footprint, screen)) {
            const FaceFacing facing = facingOf(cell, cell + 1);
            const std::array<bool, 3> ownsUpper = {
                cell.x == c.cellDims.x - 1, cell.y == c.cellDims.y - 1, cell.z == c.cellDims.z - 1};
            fp.build(screen, facing, ownsUpper);
        }

        // proj-gouraud: (C, α) integrated through the cell at every polygon vertex.
        // (Tile-lifetime scratch: zeroing them per cell cost more than the face models' work.)
        std::array<FootprintPolygon, 9>& polys = m_polys;
        std::array<std::array<SegmentColor, 12>, 9>& vertexColor = m_vertexColor;
        int polyCount = 0;
        if (c.popt.model == SegmentModel::Gouraud) {
            polyCount = fp.buildPolygons(polys);
            for (int p = 0; p < polyCount; ++p) {
                const FootprintPolygon& P = polys[size_t(p)];
                const int ff = fp.front(P.front).face, bf = fp.back(P.back).face;
                for (int v = 0; v < P.count; ++v) {
                    const Ray r = c.mapping.rayRel(P.v[size_t(v)].x, P.v[size_t(v)].y);
                    vertexColor[size_t(p)][size_t(v)] =
                        integrateAt(cell, data, ff, bf, r.origin, r.dir);
                }
            }
        }

        const int64_t cellId = g.cellId(cell);
        // A narrow footprint's rows are scanned over its box: the silhouette's x-range only
        // narrows the candidates the exact fill rule (frontAt) tests, and for a few pixels the
        // range costs more than the tests it saves.
        const bool narrow = xb - xa < kNarrowSpan;
        // An exclusive footprint (orthographic template) is searched from the quads that held
        // the previous pixel: the same quads, fewer edge functions.
        const bool hinted = fp.exclusive();
        int frontHint = 0, backHint = 0;
        for (int y = y0; y <= y1; ++y) {
            const double yc = y + 0.5;
            int x0 = xa, x1 = xb;
            if (!narrow) {
                double xl = 0, xr = 0;
                if (!fp.silhouetteSpan(yc, kScanBand, xl, xr))
                    continue;
                x0 = std::max(xa, int(std::ceil(xl - 0.5 - kScanBand)));
                x1 = std::min(xb, int(std::floor(xr - 0.5 + kScanBand)));
                if (x0 > x1)
                    continue;
            }
            const bool batched = c.popt.model == SegmentModel::FaceData;
            const bool lean = batched && m_leanOk;
            const bool leanTexture = c.popt.model == SegmentModel::RegularColor && m_leanOk;
            for (int x = x0; x <= x1; ++x) {
                PixelState& st = state(x, y);
                if (st.done || (m_filterActive && !m_filter[index(x, y)]))
                    continue;
                const glm::dvec2 pc(x + 0.5, yc);
                const int fi = hinted ? fp.frontFrom(pc, frontHint) : fp.frontAt(pc);
                if (fi < 0)
                    continue;
                const int bi = hinted ? fp.backFrom(pc, backHint) : fp.backAt(pc);
                if (bi < 0) {
                    ++m_stats.holes; // a front quad without a back quad: broken footprint
                    continue;
                }
                frontHint = fi;
                backHint = bi;
                const int ff = fp.front(fi).face, bf = fp.back(bi).face;
                const PixelRay& pr = ray(x, y);
                const int inAxis = ff >> 1, outAxis = bf >> 1;
                double tIn = 0, tOut = 0;
                if (!fragmentDepths(st, pr, inAxis, (&cell.x)[inAxis] + (ff & 1), outAxis,
                                    (&cell.x)[outAxis] + (bf & 1), tIn, tOut))
                    continue;
                if (leanTexture) {
                    // Image only: the samples' colour is all a pixel takes (no face parameters,
                    // no data values, no fragment or record), what accept() would composite.
                    const SegmentColor seg = textureFragment<false>(
                        pr, m_extra[index(x, y)], cell, data, classified, tIn, tOut, nullptr);
                    ++m_stats.fragments;
                    composite(index(x, y), tIn, tOut, seg.alpha, seg.color);
                    continue;
                }
                // Bilinear face parameters where the pixel's own ray crosses the faces.
                const glm::dvec2 uvIn = faceLocal(cell, ff, pr.o, pr.d, tIn);
                const glm::dvec2 uvOut = faceLocal(cell, bf, pr.o, pr.d, tOut);

                const double sIn = bilinearValue(data, ff, uvIn.x, uvIn.y);
                const double sOut = bilinearValue(data, bf, uvOut.x, uvOut.y);
                const double len = tOut - tIn;
                if (lean) {
                    // Image only (no metric, no visitor): the batch's result is all a pixel
                    // takes; the fragment and its record are not built.
                    LeanPending& lp = m_lean[size_t(m_pendingCount++)];
                    lp.at = uint32_t(index(x, y));
                    lp.tIn = tIn;
                    lp.tOut = tOut;
                    lp.slot = m_batch.add(len, sIn, sOut) ? m_batch.size() - 1 : -1;
                    if (m_pendingCount == FragmentBatch::kCapacity)
                        flushBatch();
                    continue;
                }
                Fragment frag;
                frag.x = x;
                frag.y = y;
                frag.cell = cellId;
                frag.tIn = tIn;
                frag.tOut = tOut;
                frag.frontFace = ff;
                frag.backFace = bf;
                frag.sIn = sIn;
                frag.sOut = sOut;
                FragmentRecord rec;
                rec.tIn = tIn;
                rec.tOut = tOut;
                rec.cell = cellId;
                rec.vMin = std::min(frag.sIn, frag.sOut);
                rec.vMax = std::max(frag.sIn, frag.sOut);
                rec.samples = 1;
                SegmentColor seg;
                if (batched) {
                    // proj-face-data: the cell's fragments are integrated eight at a time
                    // (DataSegmentBatch: the same bits as integrateDataSegment, the series in
                    // vector lanes) and accepted in scan order when the batch is flushed (full,
                    // or at the end of the cell). Each pixel takes one fragment of a cell, so
                    // the delay changes no pixel's order nor its early exit.
                    rec.p0 = frag.sIn;
                    rec.p1 = frag.sOut;
                    Pending& pend = m_pending[size_t(m_pendingCount++)];
                    pend.slot = m_batch.add(len, frag.sIn, frag.sOut) ? m_batch.size() - 1 : -1;
                    pend.frag = frag;
                    pend.rec = rec;
                    if (m_pendingCount == FragmentBatch::kCapacity)
                        flushBatch();
                    continue;
                }
                switch (c.popt.model) {
                case SegmentModel::FaceData:
                    seg = integrateDataSegment(*c.tf, len, frag.sIn, frag.sOut);
                    rec.p0 = frag.sIn;
                    rec.p1 = frag.sOut;
                    break;
                case SegmentModel::FaceColor: {
                    const TfSample in = bilinearSample(classified, ff, uvIn.x, uvIn.y);
                    const TfSample out = bilinearSample(classified, bf, uvOut.x, uvOut.y);
                    seg = integrateColorSegment(len, in, out);
                    rec.p0 = in.sigma;
                    rec.p1 = out.sigma;
                    if (c.intensity) {
                        rec.q0 = luminance(in.r, in.g, in.b);
                        rec.q1 = luminance(out.r, out.g, out.b);
                    }
                    break;
                }
                case SegmentModel::RegularColor:
                    seg = textureFragment<true>(pr, m_extra[index(x, y)], cell, data, classified,
                                                tIn, tOut, &rec);
                    break;
                case SegmentModel::Exact:
                case SegmentModel::Regular:
                    break; // not the projector's (checked in renderProjection)
                case SegmentModel::Gouraud:
                    seg = gouraudAt(fp, polys, vertexColor, polyCount, fi, bi, pc);
                    if (seg.tau < 0) {
                        ++m_stats.gouraudFallback;
                        seg = integrateDataSegment(*c.tf, len, frag.sIn, frag.sOut);
                    }
                    break;
                }
                frag.alpha = seg.alpha;
                frag.color = seg.color;
                rec.alpha = seg.alpha;
                if (c.intensity)
                    rec.lum = luminance(seg.color);
                accept(x, y, frag, rec);
            }
        }
        // Image only, the pending fragments stay for the next cells (full batches, one flush
        // per eight); measured, they are accepted at the end of their cell.
        if (!m_leanOk)
            flushBatch();
    }

    /// Image-only proj-face-data / proj-face-color of a brick whose vertices all hold the value v
    /// (for face-color: the one classified colour at every corner): the field is v
    /// in every cell, so each pixel that sees the brick takes one constant segment through the
    /// whole box (what the ray caster's uniform bricks give, docs/raycast.md) instead of one per
    /// cell: the same image up to rounding. The box's faces are lattice planes, crossed with
    /// planeCrossingT as every cell's are. Pixels whose centre lies within kUniformMargin of
    /// the box's silhouette are marked in m_filter instead, for the brick's cells (the exact
    /// fill rule against the neighbours); returns how many.
    int projectUniformBrick(glm::ivec3 brick, float v) {
        const Context& c = m_ctx;
        const int B = c.popt.brickSize;
        const glm::ivec3 lo = brick * B, hi = glm::min(lo + B, c.cellDims);
        std::array<glm::dvec2, 8> screen;
        for (int n = 0; n < 8; ++n)
            screen[size_t(n)] =
                c.project((n & 1) ? hi.x : lo.x, (n & 2) ? hi.y : lo.y, (n & 4) ? hi.z : lo.z);
        int y0, y1, xa, xb;
        if (!pixelBox(screen, y0, y1, xa, xb))
            return 0;
        ++m_stats.uniformBricks;

        const FaceFacing facing = facingOf(lo, hi);
        const std::array<bool, 3> ownsUpper = {hi.x == c.cellDims.x, hi.y == c.cellDims.y,
                                               hi.z == c.cellDims.z};
        CellFootprint& fp = m_footprint;
        fp.build(screen, facing, ownsUpper);

        // The silhouette (convex: a box's projection): the front quads' edges that no other
        // front quad shares, with the quad's inside direction and the edge's length.
        struct Edge {
            glm::dvec2 a, d;
            double margin;
        };
        std::array<Edge, 12> sil;
        int nSil = 0;
        for (int i = 0; i < fp.frontCount(); ++i) {
            const FaceQuad& q = fp.front(i);
            for (int k = 0; k < 4; ++k) {
                const int ca = q.corner[size_t(k)], cb = q.corner[size_t((k + 1) % 4)];
                bool shared = false;
                for (int j = 0; j < fp.frontCount() && !shared; ++j) {
                    if (j == i)
                        continue;
                    const FaceQuad& o = fp.front(j);
                    for (int m = 0; m < 4 && !shared; ++m) {
                        const int oa = o.corner[size_t(m)], ob = o.corner[size_t((m + 1) % 4)];
                        shared = (oa == ca && ob == cb) || (oa == cb && ob == ca);
                    }
                }
                if (shared)
                    continue;
                const glm::dvec2 d = q.insideVector[size_t(k)];
                sil[size_t(nSil++)] = {q.edgeStart[size_t(k)], d, kUniformMargin * glm::length(d)};
            }
        }

        const bool batched = c.popt.model == SegmentModel::FaceData;
        const bool texture = c.popt.model == SegmentModel::RegularColor;
        // proj-face-color's and proj-texture's classified corners (all eight the same)
        const TfSample sample = (*c.tf)(double(v));
        int marked = 0;
        for (int y = y0; y <= y1; ++y) {
            const double yc = y + 0.5;
            double xl = 0, xr = 0;
            if (!fp.silhouetteSpan(yc, kScanBand, xl, xr))
                continue;
            const int x0 = std::max(xa, int(std::ceil(xl - 0.5 - kScanBand)));
            const int x1 = std::min(xb, int(std::floor(xr - 0.5 + kScanBand)));
            for (int x = x0; x <= x1; ++x) {
                const size_t i = index(x, y);
                PixelState& st = m_states[i];
                if (st.done)
                    continue;
                const glm::dvec2 pc(x + 0.5, yc);
                bool inside = true, near = false;
                for (int e = 0; e < nSil; ++e) {
                    const Edge& E = sil[size_t(e)];
                    const double w = E.d.x * (pc.y - E.a.y) - E.d.y * (pc.x - E.a.x);
                    if (w < -E.margin) {
                        inside = near = false;
                        break; // outside the silhouette by more than the margin
                    }
                    if (w <= E.margin)
                        near = true;
                    inside = inside && w > E.margin;
                }
                const int fi = inside ? fp.frontAt(pc) : -1;
                const int bi = inside ? fp.backAt(pc) : -1;
                if (near || (inside && (fi < 0 || bi < 0))) {
                    m_filter[i] = 1;
                    m_filtered.push_back(i);
                    ++marked;
                    continue;
                }
                if (!inside)
                    continue;
                const int ff = fp.front(fi).face, bf = fp.back(bi).face;
                const PixelRay& pr = m_rays[i];
                const int inAxis = ff >> 1, outAxis = bf >> 1;
                double tIn = 0, tOut = 0;
                if (!fragmentDepths(st, pr, inAxis, (ff & 1) ? hi[inAxis] : lo[inAxis], outAxis,
                                    (bf & 1) ? hi[outAxis] : lo[outAxis], tIn, tOut))
                    continue;
                if (texture) {
                    // proj-texture: the samples the box owns (the ownership rule on its
                    // [t_in, t_out)) all have the one classified colour, and their parts are
                    // contiguous: one constant piece from the first one's part to the last
                    // one's (as the ray caster's uniform bricks, docs/raycast.md).
                    const RegularSamples& rs = m_extra[i].samples;
                    const int64_t first = rs.firstAtOrAfter(rs.first(), tIn);
                    const int64_t end =
                        tOut == pr.tExit ? rs.last() + 1 : rs.firstAtOrAfter(first, tOut);
                    ++m_stats.fragments;
                    if (end <= first) {
                        composite(i, tIn, tOut, 0.0, glm::dvec3(0.0));
                        continue;
                    }
                    double partLo = 0, partHi = 0, unused = 0;
                    rs.part(first, partLo, unused);
                    rs.part(end - 1, unused, partHi);
                    const SegmentColor seg = sampleSegment(partHi - partLo, sample);
                    composite(i, tIn, tOut, seg.alpha, seg.color);
                    continue;
                }
                if (!batched) { // proj-face-color: the one classified colour, a constant piece
                    const SegmentColor seg = integrateColorSegment(tOut - tIn, sample, sample);
                    ++m_stats.fragments;
                    composite(i, tIn, tOut, seg.alpha, seg.color);
                    continue;
                }
                LeanPending& lp = m_lean[size_t(m_pendingCount++)];
                lp.at = uint32_t(i);
                lp.tIn = tIn;
                lp.tOut = tOut;
                lp.slot = m_batch.add(tOut - tIn, double(v), double(v)) ? m_batch.size() - 1 : -1;
                if (m_pendingCount == FragmentBatch::kCapacity)
                    flushBatch();
            }
        }
        if (!m_leanOk)
            flushBatch();
        m_stats.uniformEdgePixels += marked;
        return marked;
    }

    /// Integrate the deferred proj-face-data fragments and accept them in order.
    void flushBatch() {
        if (m_pendingCount == 0)
            return;
        m_batch.finish();
        if (m_leanOk) {
            // Pending fragments may come from several cells, a pixel's in front-to-back order;
            // one behind a fragment that made its pixel opaque (early exit) is dropped, as it
            // would not have been made had that one been composited at once.
            for (int i = 0; i < m_pendingCount; ++i) {
                const LeanPending& p = m_lean[size_t(i)];
                const size_t at = p.at;
                if (m_states[at].done)
                    continue;
                const SegmentColor seg = p.slot >= 0 ? m_batch[p.slot] : SegmentColor{};
                ++m_stats.fragments;
                composite(at, p.tIn, p.tOut, seg.alpha, seg.color);
            }
        } else {
            for (int i = 0; i < m_pendingCount; ++i) {
                Pending& p = m_pending[size_t(i)];
                const SegmentColor seg = p.slot >= 0 ? m_batch[p.slot] : SegmentColor{};
                p.frag.alpha = seg.alpha;
                p.frag.color = seg.color;
                p.rec.alpha = seg.alpha;
                if (m_ctx.intensity)
                    p.rec.lum = luminance(seg.color);
                accept(p.frag.x, p.frag.y, p.frag, p.rec);
            }
        }
        m_batch.clear();
        m_pendingCount = 0;
    }

    /// (u, v) of face `face` at depth t of the ray o + t·d (a pixel's, or a proj-gouraud
    /// polygon vertex's), clamped to [0, 1]²: the ray caster's own local coordinates there
    /// (CellWalk::localAt: (o + d·t)·(1/s) − cell), so that at the fragment's depths, which are
    /// the walk's, the face values are the walk's too. No division: t is already computed.
    /// Inlined always: it runs twice per fragment.
    [[gnu::always_inline]] glm::dvec2 faceLocal(glm::ivec3 cell, int face, const glm::dvec3& ro,
                                                const glm::dvec3& rd, double t) const {
        const int a = face >> 1, b = kAxisU[a], cc = kAxisV[a];
        const double* o = &ro.x;
        const double* d = &rd.x;
        const double* inv = &m_ctx.invSpacing.x;
        const int* n = &cell.x;
        const double u = (o[b] + d[b] * t) * inv[b] - double(n[b]);
        const double v = (o[cc] + d[cc] * t) * inv[cc] - double(n[cc]);
        return {std::clamp(u, 0.0, 1.0), std::clamp(v, 0.0, 1.0)};
    }

    /// The data-model integral through the cell along an arbitrary ray (proj-gouraud vertices).
    SegmentColor integrateAt(glm::ivec3 cell, const CellCorners<double>& data, int ff, int bf,
                             glm::dvec3 o, glm::dvec3 d) const {
        const Grid& g = *m_ctx.grid;
        const double tIn = planeCrossingT(g, o, d, ff / 2, cell[ff / 2] + ff % 2);
        const double tOut = planeCrossingT(g, o, d, bf / 2, cell[bf / 2] + bf % 2);
        const glm::dvec2 uvIn = faceLocal(cell, ff, o, d, tIn);
        const glm::dvec2 uvOut = faceLocal(cell, bf, o, d, tOut);
        const double len = std::max(0.0, tOut - tIn);
        return integrateDataSegment(*m_ctx.tf, len, bilinearValue(data, ff, uvIn.x, uvIn.y),
                                    bilinearValue(data, bf, uvOut.x, uvOut.y));
    }

    /// Gouraud interpolation of the polygon's vertex colours at pixel centre c: the polygon is
    /// a fan of triangles from its first vertex, interpolated linearly in screen space. tau < 0
    /// in the result: no triangle holds c (degenerate polygon), the caller falls back.
    SegmentColor gouraudAt(const CellFootprint&, const std::array<FootprintPolygon, 9>& polys,
                           const std::array<std::array<SegmentColor, 12>, 9>& vc, int polyCount,
                           int fi, int bi, glm::dvec2 c) const {
        SegmentColor out;
        out.tau = -1;
        for (int p = 0; p < polyCount; ++p) {
            const FootprintPolygon& P = polys[size_t(p)];
            if (P.front != fi || P.back != bi)
                continue;
            double best = -kInf;
            for (int t = 1; t + 1 < P.count; ++t) {
                const glm::dvec2 a = P.v[0], b = P.v[size_t(t)], d = P.v[size_t(t + 1)];
                const double area = (b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x);
                if (area == 0.0)
                    continue;
                const double wb = ((c.x - a.x) * (d.y - a.y) - (c.y - a.y) * (d.x - a.x)) / area;
                const double wd = ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)) / area;
                const double wa = 1.0 - wb - wd;
                const double minW = std::min(wa, std::min(wb, wd));
                if (minW < best)
                    continue;
                // Keep the triangle that holds c best (c may sit on a shared diagonal).
                best = minW;
                const SegmentColor &A = vc[size_t(p)][0], &Bc = vc[size_t(p)][size_t(t)],
                                   &Dc = vc[size_t(p)][size_t(t + 1)];
                out.alpha = std::clamp(wa * A.alpha + wb * Bc.alpha + wd * Dc.alpha, 0.0, 1.0);
                out.color = glm::max(wa * A.color + wb * Bc.color + wd * Dc.color, glm::dvec3(0.0));
                out.tau = -std::log1p(-std::min(out.alpha, 1.0 - 1e-16));
            }
            if (best < -1e-6)
                out.tau = -1;
            return out;
        }
        return out;
    }

    /// proj-texture: the fragment's samples composited front to back into one (C_k, α_k); with
    /// kRecord also their count and data range in *rec (the metrics').
    template <bool kRecord>
    SegmentColor textureFragment(const PixelRay& pr, const RayExtra& ex, glm::ivec3 cell,
                                 const CellCorners<double>& data,
                                 const std::array<TfSample, 8>& classified, double tIn, double tOut,
                                 FragmentRecord* rec) const {
        SegmentColor out;
        Rgba acc;
        int n = 0;
        double vmin = kInf, vmax = -kInf;
        const bool last = tOut == pr.tExit;
        ex.samples.forEachOwned(tIn, tOut, last, [&](double t, double lo, double hi) {
            const glm::dvec3 l = glm::clamp((pr.o + t * pr.d) / m_ctx.spacing - glm::dvec3(cell),
                                            glm::dvec3(0.0), glm::dvec3(1.0));
            const SegmentColor s = sampleSegment(hi - lo, trilinearSample(classified, l));
            compositeFrontToBack(acc, s.alpha, s.color);
            if constexpr (kRecord) {
                const double v = trilinear(data, l.x, l.y, l.z);
                vmin = std::min(vmin, v);
                vmax = std::max(vmax, v);
                ++n;
            }
        });
        out.alpha = acc.alpha;
        out.color = acc.color;
        if constexpr (kRecord) {
            rec->samples = n;
            rec->vMin = vmin;
            rec->vMax = vmax;
        }
        return out;
    }

    /// The depth inside a fragment where its own opacity (kind Opacity) or the luminance of its
    /// own partial colour (Intensity) reaches x (pdepth; core/metrics.h).
    double depthAt(const PixelRay& pr, const RayExtra& ex, const FragmentRecord& r, StopKind kind,
                   double x) const {
        const double len = r.tOut - r.tIn;
        const bool opacity = kind == StopKind::Opacity;
        switch (m_ctx.popt.model) {
        case SegmentModel::FaceData:
            return r.tIn + (opacity ? dataSegmentDepthAtOpacity(*m_ctx.tf, len, r.p0, r.p1, x)
                                    : dataSegmentDepthAtLuminance(*m_ctx.tf, len, r.p0, r.p1, x));
        case SegmentModel::FaceColor:
            return r.tIn + (opacity ? linearSigmaDepthAtOpacity(len, r.p0, r.p1, x)
                                    : linearPieceDepthAtLuminance(len, r.q0, r.p0, r.q1, r.p1, x));
        case SegmentModel::Gouraud:
            return opacity ? constantSigmaDepth(r.tIn, r.tOut, r.alpha, x)
                           : constantSigmaDepthAtLuminance(r.tIn, r.tOut, r.alpha, r.lum, x);
        case SegmentModel::Exact:
        case SegmentModel::Regular:
            break; // not the projector's (checked in renderProjection)
        case SegmentModel::RegularColor: {
            // Through the fragment's samples: each part has constant σ and colour, composited
            // front to back inside the fragment (a: opacity, l: luminance so far).
            const glm::ivec3 cell = m_ctx.grid->cellCoords(r.cell);
            const std::array<TfSample, 8> classified =
                classifyCorners(*m_ctx.tf, m_ctx.grid->corners<double>(cell));
            double a = 0.0, l = 0.0, result = r.tOut;
            bool found = false;
            ex.samples.forEachOwned(
                r.tIn, r.tOut, r.tOut == pr.tExit, [&](double t, double partStart, double partEnd) {
                    if (found)
                        return;
                    const glm::dvec3 lc =
                        glm::clamp((pr.o + t * pr.d) / m_ctx.spacing - glm::dvec3(cell),
                                   glm::dvec3(0.0), glm::dvec3(1.0));
                    const SegmentColor s =
                        sampleSegment(partEnd - partStart, trilinearSample(classified, lc));
                    const double aAfter = a + (1.0 - a) * s.alpha;
                    if (opacity) {
                        if (aAfter >= x && s.alpha > 0.0) {
                            const double need = 1.0 - (1.0 - x) / (1.0 - a);
                            result = constantSigmaDepth(
                                partStart, partStart + (partEnd - partStart), s.alpha, need);
                            found = true;
                        }
                    } else {
                        const double lum = luminance(s.color);
                        const double lAfter = l + (1.0 - a) * lum;
                        if (lAfter >= x && lum > 0.0) {
                            result = constantSigmaDepthAtLuminance(
                                partStart, partStart + (partEnd - partStart), s.alpha, lum,
                                (x - l) / (1.0 - a));
                            found = true;
                        }
                        l = lAfter;
                    }
                    a = aAfter;
                });
            return result;
        }
        }
        return r.tOut;
    }

    /// Whether the next cell given to the metrics is the ray's first (its entry face is a sample
    /// too); with a window, only when the window's part of the chord starts at the entry.
    static bool firstOfRay(const PixelMeasure& pm, const RayExtra& ex) {
        return pm.fedCells == 0 && ex.span.atEntry;
    }

    /// Cells skipped as transparent between two fragment boundaries, given to pixel i's metrics.
    void feedGap(size_t i, double t0, double t1) {
        const PixelRay& pr = m_rays[i];
        const RayExtra& ex = m_extra[i];
        PixelMeasure& pm = m_measure[i];
        if (m_ctx.windowed) { // only the window's share of the gap (RenderOptions::metricFront)
            t0 = std::max(t0, ex.span.lo);
            t1 = std::min(t1, ex.span.hi);
        }
        if (!(t1 - t0 > pr.eps) || pm.metrics.conditionHeld())
            return;
        if (!m_ctx.skipping) {
            ++m_stats.holes;
            return;
        }
        const double aBefore = m_states[i].acc.alpha;
        const CellCrossing cc = countCellsBetween(*m_ctx.grid, pr.o, pr.d, t0, t1, pr.eps);
        const bool texture = m_ctx.popt.model == SegmentModel::RegularColor;
        SegmentMetricInput s;
        s.alpha = 0;
        s.vMin = kInf;
        s.vMax = -kInf;
        // All but the last skipped cell only count; the last one also places vdist.
        for (int64_t n = 0; n + 1 < cc.cells; ++n) {
            s.tIn = s.tOut = t0;
            s.samples = texture ? 0 : (firstOfRay(pm, ex) ? 2 : 1);
            pm.metrics.addSegment(s, aBefore);
            ++pm.fedCells;
        }
        s.tIn = cc.tLastIn;
        s.tOut = t1;
        s.samples =
            texture ? ex.samples.countOwned(t0, t1, t1 == pr.tExit) : (firstOfRay(pm, ex) ? 2 : 1);
        pm.metrics.addSegment(s, aBefore);
        ++pm.fedCells;
    }

    /// Give one fragment to pixel i's metrics, front to back.
    void feedMetrics(size_t i, const FragmentRecord& r, double aBefore) {
        const PixelRay& pr = m_rays[i];
        const RayExtra& ex = m_extra[i];
        PixelMeasure& pm = m_measure[i];
        SegmentMetricInput s;
        s.tIn = r.tIn;
        s.tOut = r.tOut;
        s.alpha = r.alpha;
        s.luminance = r.lum;
        s.vMin = r.vMin;
        s.vMax = r.vMax;
        s.samples = m_ctx.popt.model == SegmentModel::RegularColor ? r.samples
                                                                   : (firstOfRay(pm, ex) ? 2 : 1);
        pm.metrics.addSegment(s, aBefore,
                              [&](StopKind kind, double x) { return depthAt(pr, ex, r, kind, x); });
        ++pm.fedCells;
    }

    void accept(int x, int y, const Fragment& frag, FragmentRecord& rec) {
        const size_t i = index(x, y);
        PixelState& st = m_states[i];
        ++m_stats.fragments;
        const bool frontToBack = m_ctx.popt.order == Order::FrontToBack;
        if (frontToBack && m_ctx.measure) {
            feedGap(i, st.tLast, frag.tIn);
            feedMetrics(i, rec, st.acc.alpha);
        }
        composite(i, frag.tIn, frag.tOut, frag.alpha, frag.color);
        if (!frontToBack && m_ctx.measure) {
            PixelMeasure& pm = m_measure[i];
            rec.prev = pm.head;
            pm.head = int32_t(m_records.size());
            m_records.push_back(rec);
        }
        if (m_ctx.visitor && *m_ctx.visitor)
            (*m_ctx.visitor)(frag);
    }

    /// Composite one fragment [tIn, tOut] into pixel i in the render's order, with the
    /// overlap and hole counters and early exit (after the metrics took it, accept()).
    void composite(size_t i, double tIn, double tOut, double alpha, glm::dvec3 color) {
        PixelState& st = m_states[i];
        const double eps = m_rays[i].eps;
        if (m_ctx.popt.order == Order::FrontToBack) {
            if (tIn < st.tLast - eps)
                ++m_stats.overlaps;
            compositeFrontToBack(st.acc, alpha, color);
            st.tLast = tOut;
            if (m_ctx.earlyExit && st.acc.alpha >= 1.0 - kOpaqueEpsilon &&
                (!m_ctx.measure || m_measure[i].metrics.conditionHeld()))
                st.done = true;
        } else {
            if (tOut > st.tLast + eps)
                ++m_stats.overlaps;
            if (!m_ctx.skipping && tOut < st.tLast - eps)
                ++m_stats.holes;
            compositeBackToFront(st.acc, alpha, color);
            st.tLast = tIn;
        }
    }

    /// Close every pixel: trailing skipped cells, back-to-front replay, the metric values.
    void finish() {
        m_metrics.assign(m_states.size(), PixelMetrics::miss());
        if (!m_ctx.measure)
            return;
        for (int y = m_tile.y0; y < m_tile.y1; ++y)
            for (int x = m_tile.x0; x < m_tile.x1; ++x) {
                const size_t i = index(x, y);
                PixelState& st = m_states[i];
                const PixelRay& pr = m_rays[i];
                PixelMeasure& pm = m_measure[i];
                if (!m_extra[i].hit)
                    continue;
                if (m_ctx.popt.order == Order::FrontToBack) {
                    feedGap(i, st.tLast, pr.tExit);
                } else {
                    // Replay front to back: the metrics need the ray's order. The colour is
                    // already composited back to front; the opacity before each fragment is
                    // rebuilt here.
                    double a = 0.0, tLast = pr.tEntry;
                    const Rgba keep = st.acc;
                    st.acc = Rgba{};
                    for (int32_t r = pm.head; r >= 0; r = m_records[size_t(r)].prev) {
                        const FragmentRecord& rec = m_records[size_t(r)];
                        feedGap(i, tLast, rec.tIn);
                        feedMetrics(i, rec, a);
                        a += (1.0 - a) * rec.alpha;
                        st.acc.alpha = a;
                        tLast = rec.tOut;
                    }
                    feedGap(i, tLast, pr.tExit);
                    st.acc = keep;
                }
                m_metrics[i] = pm.metrics.finish(pr.tExit);
            }
    }

    const Context& m_ctx;
    Tile m_tile;
    int m_w = 0;
    std::vector<PixelRay> m_rays;
    std::vector<RayExtra> m_extra;
    std::vector<PixelState> m_states;
    std::vector<PixelMeasure> m_measure; ///< empty unless the render measures
    // Pixels of a uniform brick left to its cells (projectUniformBrick), and whether
    // projectCell is limited to them.
    std::vector<uint8_t> m_filter;
    std::vector<size_t> m_filtered;
    bool m_filterActive = false;
    bool m_brickSolid = false; ///< the brick being projected has σ > 0 over all its values
    std::vector<PixelMetrics> m_metrics;
    std::vector<FragmentRecord> m_records;
    TileStats m_stats;
    // The current brick's projected vertices (projectLattice).
    std::vector<glm::dvec2> m_lattice;
    glm::ivec3 m_latLo{0}, m_latDims{0};
    // Per-cell scratch that lives with the tile.
    std::array<TfSample, 8> m_classified{};
    TfCursor m_classify; ///< the colour models' corner classification
    CellFootprint m_footprint;
    std::array<FootprintPolygon, 9> m_polys{};
    std::array<std::array<SegmentColor, 12>, 9> m_vertexColor{};
    // proj-face-data fragments of the current cell waiting for their batch (flushBatch).
    struct Pending {
        Fragment frag;
        FragmentRecord rec;
        int slot = -1; ///< index in m_batch, −1: transparent or empty, {} (not added)
    };
    // Image-only renders (no metric, no fragment visitor) keep just what compositing needs.
    struct LeanPending {
        uint32_t at = 0; ///< the pixel's index in the tile
        double tIn = 0, tOut = 0;
        int slot = -1;
    };
    bool m_leanOk = false;
    FragmentBatch m_batch;
    std::array<Pending, FragmentBatch::kCapacity> m_pending{};
    std::array<LeanPending, FragmentBatch::kCapacity> m_lean{};
    int m_pendingCount = 0;
};

std::string vec3(glm::dvec3 v) {
    std::ostringstream os;
    os.precision(10);
    os << "[" << v.x << ", " << v.y << ", " << v.z << "]";
    return os.str();
}

} // namespace

const char* modelName(SegmentModel m) {
    const AlgorithmInfo* a = findAlgorithm(Basis::CellProjection, m);
    return a ? a->name.c_str() : "?";
}

RenderResult renderProjection(const Volume& volume, const Camera& camera, const RenderOptions& opt,
                              const ProjectionOptions& popt, const FragmentVisitor& visitor) {
    const auto start = std::chrono::steady_clock::now();
    DVRX_CHECK(projectorModel(popt.model));
    throwIfCancelled(opt);
    const Grid& grid = volume.grid;
    const int width = camera.imageWidth(), height = camera.imageHeight();

    Context ctx(camera, grid.origin());
    ctx.grid = &grid;
    ctx.tf = &volume.tf;
    ctx.camera = &camera;
    ctx.popt = popt;
    ctx.popt.tileSize = std::max(1, popt.tileSize);
    ctx.popt.brickSize = std::max(1, popt.brickSize);
    ctx.opt = &opt;
    ctx.visitor = &visitor;
    ctx.measure = !opt.metrics.empty();
    ctx.intensity = ctx.measure && opt.stop == StopKind::Intensity;
    // vmin/vmax need every data value met: transparent cells are projected then.
    ctx.skipping = opt.emptySpaceSkipping && !opt.metrics.contains(Metric::VMin) &&
                   !opt.metrics.contains(Metric::VMax);
    ctx.earlyExit = opt.earlyExit && popt.order == Order::FrontToBack;
    ctx.step = opt.step > 0 ? opt.step : defaultRegularStep(grid);
    ctx.cellDims = grid.cellDims();
    ctx.spacing = grid.spacing();
    ctx.upper = glm::dvec3(grid.dims() - 1) * grid.spacing();
    const WalkBox box(grid);
    ctx.box = &box;
    ctx.invSpacing = box.invSpacing();
    ctx.window = volume.window;
    ctx.windowed = !volume.window.coversAll(grid);

    // Perspective: every vertex must lie in front of the eye for the perspective divide. An eye
    // inside the volume, or beside it within its depth range, is refused.
    if (ctx.mapping.perspective()) {
        double zMin = kInf;
        for (int n = 0; n < 8; ++n) {
            const glm::dvec3 p((n & 1) ? ctx.upper.x : 0.0, (n & 2) ? ctx.upper.y : 0.0,
                               (n & 4) ? ctx.upper.z : 0.0);
            zMin = std::min(zMin, ctx.mapping.depth(p));
        }
        if (!(zMin > 0.0))
            throw InputError("", "camera", vec3(camera.eye()),
                             std::string(modelName(popt.model)) +
                                 ": the perspective eye must see the whole volume in front of it "
                                 "(an eye inside the volume or level with it is not supported by "
                                 "the cell projector; use a ray-* algorithm or move the eye)");
    }

    // Orthographic: every cell's faces face the view alike (no edge-on face: the edge-on faces'
    // ownership depends on the cell), so its footprint is the template's with its own corners.
    if (!ctx.mapping.perspective()) {
        const glm::dvec2 s0 = ctx.mapping.toScreen(glm::dvec3(0.0));
        std::array<glm::dvec2, 3> axes;
        for (int a = 0; a < 3; ++a) {
            glm::dvec3 e(0.0);
            e[a] = ctx.spacing[a];
            axes[size_t(a)] = ctx.mapping.toScreen(e) - s0;
        }
        ctx.footprint.build(boxFacing(ctx, glm::ivec3(0), glm::ivec3(1)), axes);
        ctx.latticeBase = s0;
        for (int a = 0; a < 3; ++a) {
            ctx.latticeAxis[a].resize(size_t(grid.dims()[a]));
            for (int n = 0; n < grid.dims()[a]; ++n) {
                glm::dvec3 e(0.0);
                e[a] = double(n) * ctx.spacing[a];
                ctx.latticeAxis[a][size_t(n)] = ctx.mapping.toScreen(e) - s0;
            }
        }
        ctx.affine = true;
    }

    // Visibility order of cells and bricks.
    ctx.order = ctx.mapping.perspective()
                    ? VisibilityOrder::perspective(grid, ctx.mapping.eyeRel(), popt.order)
                    : VisibilityOrder::orthographic(ctx.cellDims, camera.forward(), popt.order);
    const int B = ctx.popt.brickSize;
    for (int a = 0; a < 3; ++a) {
        ctx.brickAxis[a] = ctx.order.brickAxis(a, B);
        ctx.brickCount[a] = (ctx.cellDims[a] + B - 1) / B;
        ctx.slabsInBrick[a].resize(size_t(ctx.brickCount[a]));
        for (int b = 0; b < ctx.brickCount[a]; ++b)
            ctx.slabsInBrick[a][size_t(b)] = ctx.order.slabsInBrick(a, b, B);
    }

    // Per brick: transparency under the TF (data range) and the screen box of its corners (a
    // pass over every vertex; a cancelled render stops before it, renderTiles after it).
    throwIfCancelled(opt);
    const size_t nBricks =
        size_t(ctx.brickCount.x) * size_t(ctx.brickCount.y) * size_t(ctx.brickCount.z);
    ctx.brickKind.assign(nBricks, kBrickMixed);
    ctx.brickScreen.assign(nBricks, glm::dvec4(0.0));
    ctx.uniformBricks =
        (popt.model == SegmentModel::FaceData || popt.model == SegmentModel::FaceColor ||
         popt.model == SegmentModel::RegularColor) &&
        !ctx.measure && !(visitor && *ctx.visitor) && !ctx.windowed && popt.uniformBricks;
    if (ctx.uniformBricks)
        ctx.brickUniform.assign(nBricks, std::numeric_limits<float>::quiet_NaN());
    parallelFor(int64_t(nBricks), opt.threads, [&](int64_t id) {
        const int bx = int(id % ctx.brickCount.x);
        const int by = int((id / ctx.brickCount.x) % ctx.brickCount.y);
        const int bz = int(id / (int64_t(ctx.brickCount.x) * ctx.brickCount.y));
        const glm::ivec3 lo(bx * B, by * B, bz * B);
        const glm::ivec3 hi = glm::min(lo + B, ctx.cellDims); // vertex index of the far corner
        // A brick with no cell in the window is not projected (nor its values read); one across
        // the window's boundary is judged by the vertices of its cells inside (the only ones
        // projected, and all a region grid stores).
        const bool outside = ctx.windowed && !ctx.window.meets(lo, hi);
        const glm::ivec3 v0 = glm::max(lo, ctx.window.lo), v1 = glm::min(hi, ctx.window.hi);
        float vmin = std::numeric_limits<float>::infinity(), vmax = -vmin;
        for (int k = v0.z; k <= v1.z && !outside; ++k)
            for (int j = v0.y; j <= v1.y; ++j)
                for (int i = v0.x; i <= v1.x; ++i) {
                    const float v = grid.value(i, j, k);
                    vmin = std::min(vmin, v);
                    vmax = std::max(vmax, v);
                }
        ctx.brickKind[size_t(id)] = outside || volume.tf.transparentOver(vmin, vmax)
                                        ? kBrickTransparent
                                    : volume.tf.minSigma(vmin, vmax) > 0.0 ? kBrickSolid
                                                                           : kBrickMixed;
        if (ctx.uniformBricks && vmin == vmax)
            ctx.brickUniform[size_t(id)] = vmin;
        glm::dvec2 smin(kInf), smax(-kInf);
        for (int n = 0; n < 8; ++n) {
            const glm::dvec2 p =
                ctx.project((n & 1) ? hi.x : lo.x, (n & 2) ? hi.y : lo.y, (n & 4) ? hi.z : lo.z);
            smin = glm::min(smin, p);
            smax = glm::max(smax, p);
        }
        ctx.brickScreen[size_t(id)] = glm::dvec4(smin.x, smin.y, smax.x, smax.y);
    });

    // Output channels: R, G, B, A, then one per requested metric (core/render_image.h).
    RenderResult result;
    result.image = LayeredImage(width, height);
    const RenderImageWriter output(result.image, opt.metrics, opt.exactAlphaOut);

    // Screen tiles in parallel; each projects, in visibility order, the cells that reach it, so
    // every pixel composites its fragments in the same order whatever the thread count.
    enum {
        kProjected,
        kSkipped,
        kFragments,
        kDropped,
        kOverlaps,
        kHoles,
        kFallback,
        kUniform,
        kUniformEdge,
        kCounts
    };
    const auto counts = renderTiles<kCounts>(
        width, height, ctx.popt.tileSize, opt,
        [&](const Tile& tile, std::array<int64_t, kCounts>& tileCounts) {
            TileRenderer tr(ctx, tile);
            if (!tr.run())
                return; // cancelled: renderTiles throws
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x)
                    output.store(x, y, tr.rgba(x, y), tr.metrics(x, y));
            const TileStats& s = tr.stats();
            tileCounts = {s.projected,       s.skipped,       s.fragments,
                          s.dropped,         s.overlaps,      s.holes,
                          s.gouraudFallback, s.uniformBricks, s.uniformEdgePixels};
        });

    result.stats["cells_projected"] = double(counts[kProjected]);
    result.stats["cells_skipped"] = double(counts[kSkipped]);
    result.stats["fragments"] = double(counts[kFragments]);
    result.stats["fragments_dropped"] = double(counts[kDropped]);
    result.stats["overlaps"] = double(counts[kOverlaps]);
    result.stats["holes"] = double(counts[kHoles]);
    if (popt.model == SegmentModel::Gouraud)
        result.stats["gouraud_fallback"] = double(counts[kFallback]);
    if (popt.model == SegmentModel::RegularColor)
        result.stats["step"] = ctx.step;
    if (ctx.uniformBricks) {
        result.stats["bricks_uniform"] = double(counts[kUniform]);
        result.stats["uniform_edge_pixels"] = double(counts[kUniformEdge]);
    }
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace dvrx::projection
