#include "raycast/brick_map.h"
#include "raycast/infinity.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <embree3/rtcore.h>

#include "core/cell_count.h"
#include "core/error.h"
#include "core/parallel.h"
#include "raycast/embree_support.h"

namespace dvrx::raycast {
namespace {

/// What the user-geometry callbacks need: Embree passes our context pointer through, so the
/// exact float64 ray travels with the float32 one (Embree's float ray only drives the BVH).
struct QueryContext {
    RTCIntersectContext embree; ///< must come first: Embree sees only this part
    const BrickMap* map = nullptr;
    const BrickMap::Run* runs = nullptr;
    glm::dvec3 o{0.0}, d{0.0};
    double tFrom = 0, tTo = 0, eps = 0;
    double best = kInf;
};

} // namespace

struct BrickGeometryData {
    const BrickMap* map;
    const BrickMap::Run* runs;
    glm::ivec3 brickGrid;
    glm::dvec3 brickSize; ///< world extent of a full brick
    glm::dvec3 upper;     ///< box of the vertices, relative to the origin
    float pad;
};

namespace {

void brickBounds(const RTCBoundsFunctionArguments* args) {
    const auto* g = static_cast<const BrickGeometryData*>(args->geometryUserPtr);
    const BrickMap::Run run = g->runs[args->primID];
    const uint32_t flat = run.first;
    const glm::ivec3 b(int(flat % uint32_t(g->brickGrid.x)),
                       int((flat / uint32_t(g->brickGrid.x)) % uint32_t(g->brickGrid.y)),
                       int(flat / (uint32_t(g->brickGrid.x) * uint32_t(g->brickGrid.y))));
    const glm::dvec3 lo = glm::dvec3(b) * g->brickSize;
    const glm::dvec3 hi =
        glm::min(lo + g->brickSize * glm::dvec3(double(run.count), 1.0, 1.0), g->upper);
    // Padded so that the float32 BVH never culls a brick the float64 ray meets.
    args->bounds_o->lower_x = float(lo.x) - g->pad;
    args->bounds_o->lower_y = float(lo.y) - g->pad;
    args->bounds_o->lower_z = float(lo.z) - g->pad;
    args->bounds_o->upper_x = float(hi.x) + g->pad;
    args->bounds_o->upper_y = float(hi.y) + g->pad;
    args->bounds_o->upper_z = float(hi.z) + g->pad;
}

void brickIntersect(const RTCIntersectFunctionNArguments* args) {
    auto* q = reinterpret_cast<QueryContext*>(args->context);
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1)
            continue;
        double tEnter = 0, tExit = 0;
        if (!q->map->runInterval(q->runs[args->primID], q->o, q->d, tEnter, tExit))
            continue;
        if (!(tExit > q->tFrom + q->eps) || !(tEnter < q->tTo - q->eps) || !(tExit > tEnter))
            continue;
        const double e = std::max(tEnter, q->tFrom);
        if (e < q->best) {
            q->best = e;
            // Let the BVH cull what lies farther; rounded up so nothing nearer is culled.
            RTCRayN_tfar(ray, args->N, i) = std::nextafter(float(e) * (1.0f + 1e-6f) + 1e-30f,
                                                           std::numeric_limits<float>::max());
        }
    }
}

} // namespace

BrickMap::BrickMap(const Grid& grid, int brickCells, int threads, const CellWindow& window)
    : m_grid(grid), m_brickCells(brickCells > 0 ? brickCells : defaultBrickCells(grid)) {
    const auto start = std::chrono::steady_clock::now();
    brickCells = m_brickCells;
    for (int s = 0; s < 31; ++s)
        if ((1 << s) == brickCells)
            m_brickShift = s;
    const glm::ivec3 cells = grid.cellDims();
    m_bricks = (cells + brickCells - 1) / brickCells;
    const size_t n = size_t(brickCount());
    m_min.assign(n, 0.0f);
    m_max.assign(n, 0.0f);
    m_nonEmpty.assign(n, 1);
    // Value range over the brick's vertices, boundary vertices included (a ray on a shared
    // face sees values of both bricks; each range holds them). With a window: over the
    // vertices of its cells only ([wlo, whi] per axis).
    const glm::ivec3 wlo = glm::max(window.lo, glm::ivec3(0));
    const glm::ivec3 whi = glm::min(window.hi, cells);
    parallelFor(int64_t(m_bricks.z) * m_bricks.y, threads, [&](int64_t zy) {
        const int bz = int(zy / m_bricks.y), by = int(zy % m_bricks.y);
        for (int bx = 0; bx < m_bricks.x; ++bx) {
            float lo = std::numeric_limits<float>::infinity(), hi = -lo;
            const glm::ivec3 cellLo = glm::ivec3(bx, by, bz) * brickCells;
            const glm::ivec3 cellHi = glm::min(cellLo + brickCells, cells);
            const size_t f = flatIndex({bx, by, bz});
            if (!window.meets(cellLo, cellHi)) {
                m_min[f] = m_max[f] = 0.0f; // no cell inside: Empty in rebuild(), never read
                continue;
            }
            const glm::ivec3 v0 = glm::max(cellLo, wlo), v1 = glm::min(cellHi, whi);
            for (int k = v0.z; k <= v1.z; ++k)
                for (int j = v0.y; j <= v1.y; ++j) {
                    const float* row = grid.values().data() + grid.vertexIndex(v0.x, j, k);
                    for (int i = 0; i <= v1.x - v0.x; ++i) {
                        lo = std::min(lo, row[i]);
                        hi = std::max(hi, row[i]);
                    }
                }
            m_min[f] = lo;
            m_max[f] = hi;
        }
    });
    m_rangeMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    // One device per map; no "threads=" config: it would install a process-wide TBB limit.
    m_device = newEmbreeDevice();
}

BrickMap::~BrickMap() {
    if (m_scene)
        rtcReleaseScene(m_scene);
    if (m_device)
        rtcReleaseDevice(m_device);
}

bool BrickMap::runInterval(Run run, glm::dvec3 o, glm::dvec3 d, double& tEnter,
                           double& tExit) const {
    const glm::ivec3 b = brickCoords(run.first);
    const glm::ivec3 n = m_grid.dims();
    const glm::ivec3 extent(int(run.count) * m_brickCells, m_brickCells, m_brickCells);
    tEnter = -kInf;
    tExit = kInf;
    for (int a = 0; a < 3; ++a) {
        const int lo = b[a] * m_brickCells, hi = std::min(n[a] - 1, lo + extent[a]);
        if (d[a] == 0.0) {
            const double s = m_grid.spacing()[a];
            if (!(o[a] >= lo * s && o[a] <= hi * s))
                return false;
            continue;
        }
        double ta = planeCrossingT(m_grid, o, d, a, lo), tb = planeCrossingT(m_grid, o, d, a, hi);
        if (ta > tb)
            std::swap(ta, tb);
        tEnter = std::max(tEnter, ta);
        tExit = std::min(tExit, tb);
    }
    return tExit >= tEnter;
}

double BrickMap::brickExit(glm::ivec3 cell, glm::dvec3 o, glm::dvec3 d) const {
    const glm::ivec3 b = brickOf(cell);
    const glm::ivec3 n = m_grid.dims();
    double t = kInf;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0)
            continue;
        const int lo = b[a] * m_brickCells, hi = std::min(n[a] - 1, lo + m_brickCells);
        t = std::min(t, planeCrossingT(m_grid, o, d, a, d[a] > 0.0 ? hi : lo));
    }
    return t;
}

double BrickMap::rebuild(const TransferFunction& tf, int threads, const CellWindow& window) {
    const auto start = std::chrono::steady_clock::now();
    const bool windowed = !window.coversAll(m_grid);
    // Flag, then list the non-empty bricks in index order (deterministic primitive ids).
    parallelFor(int64_t(m_nonEmpty.size()), threads, [&](int64_t i) {
        const float lo = m_min[size_t(i)], hi = m_max[size_t(i)];
        State state = !(tf.maxSigma(lo, hi) > 0.0) ? State::Empty
                      : lo == hi                   ? State::Uniform
                                                   : State::Varying;
        if (windowed && state != State::Empty) {
            const glm::ivec3 cellLo = brickCoords(i) * m_brickCells;
            const glm::ivec3 cellHi = glm::min(cellLo + m_brickCells, m_grid.cellDims());
            if (!window.meets(cellLo, cellHi))
                state = State::Empty;
            else if (state == State::Uniform &&
                     !(window.contains(cellLo) && window.contains(cellHi - 1)))
                state = State::Varying;
        }
        m_nonEmpty[size_t(i)] = uint8_t(state);
    });
    m_nonEmptyList.clear();
    m_runs.clear();
    m_anyEmpty = m_anyUniform = false;
    for (size_t i = 0; i < m_nonEmpty.size(); ++i) {
        m_anyEmpty = m_anyEmpty || State(m_nonEmpty[i]) == State::Empty;
        m_anyUniform = m_anyUniform || State(m_nonEmpty[i]) == State::Uniform;
        if (m_nonEmpty[i]) {
            m_nonEmptyList.push_back(uint32_t(i));
            // Runs along x within one row of bricks: the union of adjacent boxes is a box, and
            // the ray's interval in it is the union of its intervals in the bricks, so the
            // nearest entry is the same boundary (docs/raycast.md); fewer primitives make the
            // BVH quicker to build (2³ bricks on blobs: 2 768 bricks, 6xx runs).
            if (!m_runs.empty() && m_runs.back().first + m_runs.back().count == uint32_t(i) &&
                i % size_t(m_bricks.x) != 0)
                ++m_runs.back().count;
            else
                m_runs.push_back({uint32_t(i), 1});
        }
    }

    if (m_scene)
        rtcReleaseScene(m_scene);
    m_scene = rtcNewScene(m_device);
    rtcSetSceneBuildQuality(m_scene, RTC_BUILD_QUALITY_MEDIUM);
    if (!m_runs.empty()) {
        RTCGeometry geom = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_USER);
        const glm::dvec3 upper = glm::dvec3(m_grid.dims() - 1) * m_grid.spacing();
        m_geometry = std::make_unique<BrickGeometryData>(BrickGeometryData{
            this, m_runs.data(), m_bricks, glm::dvec3(m_brickCells) * m_grid.spacing(), upper,
            float(1e-5 * glm::length(upper) + 1e-30)});
        rtcSetGeometryUserPrimitiveCount(geom, unsigned(m_runs.size()));
        rtcSetGeometryUserData(geom, m_geometry.get());
        rtcSetGeometryBoundsFunction(geom, brickBounds, m_geometry.get());
        rtcSetGeometryIntersectFunction(geom, brickIntersect);
        rtcCommitGeometry(geom);
        rtcAttachGeometry(m_scene, geom);
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(m_scene);
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
}

double BrickMap::nextNonEmpty(glm::dvec3 o, glm::dvec3 d, double tFrom, double tTo,
                              double eps) const {
    if (m_runs.empty() || !(tTo > tFrom))
        return kInf;
    QueryContext q;
    rtcInitIntersectContext(&q.embree);
    q.map = this;
    q.runs = m_runs.data();
    q.o = o;
    q.d = d;
    q.tFrom = tFrom;
    q.tTo = tTo;
    q.eps = eps;
    // Generous float bounds: the callback decides exactly in float64.
    RTCRayHit rh = embreeRayHit(
        o, d, std::max(0.0f, float(tFrom) * (1.0f - 1e-5f) - 1e-5f * float(tTo - tFrom)),
        float(tTo) * (1.0f + 1e-5f) + 1e-5f);
    rtcIntersect1(m_scene, &q.embree, &rh);
    return q.best;
}

} // namespace dvrx::raycast
