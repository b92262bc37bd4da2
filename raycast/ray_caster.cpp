#include "raycast/ray_caster.h"
#include "raycast/infinity.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>

#include "core/cell_count.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/ray_box.h"
#include "core/regular_samples.h"
#include "core/render_harness.h"
#include "core/render_image.h"
#include "core/segment_models.h"
#include "raycast/face_packets.h"
#include "raycast/sample_cells.h"
#include "raycast/sample_packets.h"
#include "raycast/sample_pairs.h"

namespace dvrx::raycast {

using detail::CellInterpolant;
using detail::SampleCells;

std::string_view algorithmName(SegmentModel model) {
    const AlgorithmInfo* a = findAlgorithm(Basis::Ray, model);
    return a ? std::string_view(a->name) : std::string_view("?");
}

RayCaster::RayCaster(const Volume& volume, const Camera& camera, const RenderOptions& opt,
                     SegmentModel model, int brickCells)
    : m_volume(volume), m_camera(camera), m_opt(opt), m_model(model), m_box(volume.grid) {
    m_step = opt.step > 0.0 ? opt.step : defaultRegularStep(volume.grid);
    m_measure = !opt.metrics.empty();
    m_needValues = opt.metrics.contains(Metric::VMin) || opt.metrics.contains(Metric::VMax);
    m_intensity = m_measure && opt.stop == StopKind::Intensity;
    m_windowed = !volume.window.coversAll(volume.grid);
    DVRX_CHECK(rayCasterModel(model));
    // The face mesh, the brick ranges and the brick BVH each take a pass over the volume: a
    // cancelled render stops before and between them.
    throwIfCancelled(opt);
    if (opt.traversal == RayTraversal::EmbreeFaces) {
        m_faces = std::make_unique<FaceMesh>(volume.grid);
        m_faceMs = m_faces->buildMs();
    } else if (opt.emptySpaceSkipping) {
        m_bricks = std::make_unique<BrickMap>(volume.grid, brickCells, opt.threads, volume.window);
        throwIfCancelled(opt);
        m_bvhMs = m_bricks->rebuild(volume.tf, opt.threads, volume.window);
    }
    throwIfCancelled(opt);
}

RayCaster::~RayCaster() = default;

CasterRayResult RayCaster::trace(const Ray& ray, CasterScratch& scratch,
                                 std::vector<Segment>* segments, std::vector<WalkStep>* steps,
                                 const double* front) const {
    if (samplesDirectly() && !segments && !steps)
        return m_model == SegmentModel::RegularColor ? traceSamples<true>(ray)
                                                     : traceSamples<false>(ray);
    const glm::dvec3 o = ray.origin - m_volume.grid.origin();
    const bool measured = m_measure || segments || steps;
    if (m_faces) {
        FaceMeshWalk walk(*m_faces, m_volume.grid, o, ray.dir, scratch.faces);
        return measured ? traceWith<true>(walk, ray, scratch, segments, steps, front)
                        : traceWith<false>(walk, ray, scratch, nullptr, nullptr, nullptr);
    }
    // Without an empty brick there is nothing to skip: the walk need not ask (the same steps).
    CellWalk walk(m_volume.grid, m_box, o, ray.dir,
                  m_bricks && m_bricks->anyEmpty() ? m_bricks.get() : nullptr);
    if (m_model == SegmentModel::FaceData && !measured && !countsSkipped() && !m_windowed) {
        walk.setCounting(false);
        walk.setEntrySamples(false); // traceDataImage carries the entry value (prevValue)
        return traceDataImage(walk);
    }
    walk.setCounting(countsSkipped() || segments || steps);
    // The regular models sample at their own planes; the face samples are only for probes.
    walk.setFaceSamples(
        !(m_model == SegmentModel::Regular || m_model == SegmentModel::RegularColor) || steps);
    return measured ? traceWith<true>(walk, ray, scratch, segments, steps, front)
                    : traceWith<false>(walk, ray, scratch, nullptr, nullptr, nullptr);
}

bool RayCaster::tracesFacePackets() const {
    // trace()'s condition for traceDataImage, with nothing asked per ray.
    return m_opt.rayPackets && m_model == SegmentModel::FaceData && !m_faces && !m_measure &&
           !m_opt.segmentVisitor && !countsSkipped() && !m_windowed &&
           detail::faceDataPacketsFit(m_volume.grid);
}

bool RayCaster::tracesPackets() const {
#if defined(__SSE2__)
    // Empty bricks are skipped lane by lane as traceSamples skips them; uniform bricks are
    // sampled (the packets beat their one-segment shortcut: lidc2-dense 0.63× the time).
    return m_opt.rayPackets && m_model == SegmentModel::Regular && samplesDirectly() &&
           detail::packetLanes() > 0;
#else
    return false;
#endif
}

RegularSamples RayCaster::samplePlanes(const Ray& ray, const RayChord& chord) const {
    return RegularSamples(m_step, glm::dot(ray.origin - m_camera.eye(), m_camera.forward()),
                          glm::dot(ray.dir, m_camera.forward()), chord.t0, chord.t1);
}

CasterRayResult RayCaster::culledRay(const Ray& ray) const {
    CasterRayResult r;
    RayChord chord;
    r.hit = m_box.clip(ray.origin - m_volume.grid.origin(), ray.dir, chord);
    return r;
}

void RayCaster::tracePacket(const Ray* rays, int n, CasterRayResult* out) const {
    // traceSamples' set-up per ray; the rays with samples go to the packet loop together.
    const Grid& grid = m_volume.grid;
    detail::PacketRay lanes[detail::kPacketRays];
    CasterRayResult traced[detail::kPacketRays];
    int slot[detail::kPacketRays], count = 0;
    for (int i = 0; i < n; ++i) {
        out[i] = CasterRayResult{};
        const glm::dvec3 o = rays[i].origin - grid.origin();
        RayChord chord;
        if (!m_box.clip(o, rays[i].dir, chord))
            continue;
        out[i].hit = true;
        const RegularSamples planes = samplePlanes(rays[i], chord);
        if (planes.first() > planes.last())
            continue;
        lanes[count] = {o, rays[i].dir, planes, chord.eps};
        slot[count++] = i;
    }
    if (count == 0)
        return;
    const BrickMap* empty = m_bricks && m_bricks->anyEmpty() ? m_bricks.get() : nullptr;
    detail::denseSamplePacket(grid, m_volume.tf, empty, lanes, count, m_opt.earlyExit, traced);
    for (int k = 0; k < count; ++k)
        out[slot[k]] = traced[k];
}

template <bool kColor> CasterRayResult RayCaster::traceSamples(const Ray& ray) const {
    CasterRayResult out;
    const Grid& grid = m_volume.grid;
    const TransferFunction& tf = m_volume.tf;
    const glm::dvec3 o = ray.origin - grid.origin();
    const glm::dvec3 d = ray.dir;
    // The walk's clip and tie tolerance, so that the same rays hit.
    RayChord chord;
    if (!m_box.clip(o, d, chord))
        return out;
    const double t1 = chord.t1, eps = chord.eps;
    out.hit = true;
    const RegularSamples planes = samplePlanes(ray, chord);
    const glm::dvec3 invSpacing = 1.0 / grid.spacing();
    // A sample's local coordinates in its cell, (o + d·t)/s − cell, as base + dIndex·t with
    // base = o/s − cell set per cell (the walked path's expression to rounding).
    const glm::dvec3 oIndex = o * invSpacing;
    const float* values = grid.values().data();
    const size_t rowStride = grid.rowStride(), sliceStride = grid.sliceStride();
    // Bricks matter only when some are empty or uniform (a dense volume has neither).
    const BrickMap* bricks = m_bricks && !m_bricks->allVarying() ? m_bricks.get() : nullptr;
#if defined(__SSE2__)
    if constexpr (!kColor) {
        if (!bricks)
            return detail::denseSamplePairs(grid, tf, o, d, planes, m_opt.earlyExit);
    }
#endif
    CellInterpolant field;
    field.setDirection(d * invSpacing);
    const bool earlyExit = m_opt.earlyExit;
    TfCursor classify(tf);
    CellCorners<TfSample> classified;
    SampleCells cells(grid, o, d, oIndex);
    RegularSamples::Cursor s = planes.cursor(planes.first());
    bool fresh = true; // the cell is not loaded (first sample, or after a jump)
    auto jumpTo = [&](int64_t k) {
        s = planes.cursor(k);
        fresh = true;
    };
    while (s.m <= planes.last()) {
        const double tp = s.point;
        if (fresh)
            cells.restart((o + d * tp) * invSpacing);
        if (cells.moveTo(tp) || fresh) {
            fresh = false;
            const glm::ivec3 cell = cells.cell();
            const BrickMap::State state =
                bricks ? bricks->cellState(cell) : BrickMap::State::Varying;
            if (state == BrickMap::State::Empty) {
                // Empty space: σ = 0 at every point of the brick. Jump to the first sample at
                // or after the next non-empty brick (Embree), or just past this one when that
                // brick begins at this very point.
                ++out.queries;
                const double tNext = m_bricks->nextNonEmpty(o, d, tp, t1, eps);
                if (!(tNext <= t1))
                    break;
                jumpTo(tNext > tp ? planes.firstAtOrAfter(s.m, tNext) : s.m + 1);
                continue;
            }
            if (state == BrickMap::State::Uniform) {
                // One value in the whole brick: every sample up to where the ray leaves it has
                // the same σ and colour, and their parts are contiguous, so together they are
                // one constant piece from this sample's part's start to the last one's end
                // (exact emission–absorption; compositing them one by one differs only by
                // rounding).
                const double tLeave = m_bricks->brickExit(cell, o, d);
                const int64_t k =
                    tLeave >= t1 ? planes.last() + 1 : planes.firstAtOrAfter(s.m, tLeave);
                if (k > s.m) {
                    const RegularSamples::Cursor after = planes.cursor(k);
                    const double end = k > planes.last() ? t1 : after.lo;
                    const TfSample ts = classify(m_bricks->uniformValue(cell));
                    out.samples += k - s.m;
                    ++out.cellsVisited;
                    const SegmentColor sc = sampleSegment(end - s.lo, ts);
                    compositeFrontToBack(out.rgba, sc.alpha, sc.color);
                    if (earlyExit && out.rgba.alpha >= 1.0 - kOpaqueEpsilon) {
                        out.terminatedEarly = k <= planes.last();
                        break;
                    }
                    s = after;
                    fresh = true;
                    continue;
                }
            }
            if constexpr (kColor) {
                const CellCorners<double> corners = grid.corners<double>(cell);
                for (int c = 0; c < 8; ++c)
                    classified[size_t(c)] = classify(corners[size_t(c)]);
            }
            field.set(values + cells.vertex, rowStride, sliceStride, cells.base);
            ++out.cellsVisited;
        }
        TfSample ts;
        if constexpr (kColor) {
            glm::dvec3 p;
            field.at(tp, p);
            ts = trilinearSample(classified, p);
        } else {
            ts = classify(field.at(tp));
        }
        ++out.samples;
        if (ts.sigma > 0.0) {
            const SegmentColor sc = sampleSegment(s.hi - s.lo, ts);
            compositeFrontToBack(out.rgba, sc.alpha, sc.color);
            if (earlyExit && out.rgba.alpha >= 1.0 - kOpaqueEpsilon) {
                out.terminatedEarly = s.m < planes.last();
                break;
            }
        }
        planes.advance(s);
    }
    return out;
}

CasterRayResult RayCaster::traceDataImage(CellWalk& walk) const {
    CasterRayResult out;
    if (!walk.hit())
        return out;
    out.hit = true;
    const Grid& grid = m_volume.grid;
    // The segments go to a DataSegmentBatch and are composited in order once it is full: the
    // same results as traceWith's one at a time (bit for bit), with their series interleaved.
    // The walk may run up to kCapacity − 1 cells past an early exit; those are not composited.
    // The counts are those up to the segment that made the ray opaque (as the packets count,
    // raycast/face_packets.h), not those of the cells walked past it.
    DataSegmentBatch batch(m_volume.tf);
    std::array<double, DataSegmentBatch::kCapacity> tOut{};
    std::array<int64_t, DataSegmentBatch::kCapacity> visitedAt{}, queriesAt{};
    auto composite = [&] {
        batch.finish();
        for (int i = 0; i < batch.size(); ++i) {
            compositeFrontToBack(out.rgba, batch[i].alpha, batch[i].color);
            if (m_opt.earlyExit && out.rgba.alpha >= 1.0 - kOpaqueEpsilon) {
                out.terminatedEarly = tOut[size_t(i)] < walk.tExit();
                out.cellsVisited = visitedAt[size_t(i)];
                out.queries = queriesAt[size_t(i)];
                return true;
            }
        }
        batch.clear();
        return false;
    };
    bool opaque = false;
    double prevValue = 0;
    // Uniform bricks (one value at all their vertices): the field is that constant along the
    // whole chord through the brick, so the chord is one constant segment — the exact
    // emission–absorption of the cells' segments composited, which differ from it only by
    // rounding. The walk then continues where the ray leaves the brick (a plane crossing, the
    // walk's own boundary bit for bit).
    const BrickMap* uniform = m_bricks && m_bricks->anyUniform() ? m_bricks.get() : nullptr;
    const glm::dvec3 o = walk.origin(), d = walk.direction();
    // The walk keeps its state in registers across cells (forEachCell); a fresh cell (the
    // first, or after a gap or a uniform brick) interpolates its entry value, every other one
    // takes the previous cell's exit value.
    walk.forEachCell([&](const CellVisit& c) {
        ++out.cellsVisited;
        if (uniform && uniform->cellState(c.cell) == BrickMap::State::Uniform) {
            double tLeave = uniform->brickExit(c.cell, o, d);
            if (tLeave >= walk.tExit() - walk.tieTolerance())
                tLeave = walk.tExit(); // as the walk snaps its last boundary
            if (tLeave > c.tOut) {
                const double v = uniform->uniformValue(c.cell);
                if (batch.add(tLeave - c.tIn, v, v)) {
                    tOut[size_t(batch.size() - 1)] = tLeave;
                    visitedAt[size_t(batch.size() - 1)] = out.cellsVisited;
                    queriesAt[size_t(batch.size() - 1)] = walk.queries();
                    if (batch.full() && (opaque = composite()))
                        return CellAction::stop();
                }
                return CellAction::skipTo(tLeave);
            }
        }
        const CellCorners<double> corners = grid.corners<double>(c.cell);
        const double sIn =
            c.fresh ? trilinear(corners, c.localIn.x, c.localIn.y, c.localIn.z) : prevValue;
        const double sOut = trilinear(corners, c.localOut.x, c.localOut.y, c.localOut.z);
        prevValue = sOut;
        // A segment in the TF's transparent ends is {} and is not kept: compositing it would
        // change nothing.
        if (!batch.add(c.tOut - c.tIn, sIn, sOut))
            return CellAction::next();
        tOut[size_t(batch.size() - 1)] = c.tOut;
        visitedAt[size_t(batch.size() - 1)] = out.cellsVisited;
        queriesAt[size_t(batch.size() - 1)] = walk.queries();
        if (batch.full() && (opaque = composite()))
            return CellAction::stop();
        return CellAction::next();
    });
    if (!opaque && batch.size() > 0)
        opaque = composite();
    if (!opaque)
        out.queries = walk.queries();
    return out;
}

std::vector<uint8_t> RayCaster::coverage() const {
    if (!m_bricks || countsSkipped() || m_faces || m_opt.segmentVisitor)
        return {};
    // Without an empty brick the mask is the box's projection, whose misses the clip finds
    // as cheaply; projecting every brick (135 168 on a 256×256×133 CT) would only cost.
    if (!m_bricks->anyEmpty())
        return {};
    const Grid& grid = m_volume.grid;
    const int width = m_camera.imageWidth(), height = m_camera.imageHeight();
    const glm::ivec3 cells = grid.cellDims();
    const std::vector<uint32_t>& bricks = m_bricks->nonEmptyBricks();
    // Each brick's pixel rectangle (in parallel), then the mask filled by bands of rows (in
    // parallel): the render's serial part stays small.
    struct Rect {
        int x0, x1, y0, y1; // inclusive; x0 > x1 when off screen
    };
    std::vector<Rect> rects(bricks.size());
    std::atomic<bool> behindEye{false};
    parallelFor(int64_t(bricks.size()), m_opt.threads, [&](int64_t b) {
        const glm::ivec3 lo = m_bricks->brickCoords(bricks[size_t(b)]) * m_bricks->brickCells();
        const glm::ivec3 hi = glm::min(lo + m_bricks->brickCells(), cells);
        double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
        for (int c = 0; c < 8; ++c) {
            const glm::ivec3 v((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
            double sx = 0, sy = 0;
            if (!m_camera.screenPosition(grid.origin() + glm::dvec3(v) * grid.spacing(), sx, sy)) {
                behindEye = true;
                return;
            }
            x0 = std::min(x0, sx);
            x1 = std::max(x1, sx);
            y0 = std::min(y0, sy);
            y1 = std::max(y1, sy);
        }
        // Pixel centres x + 0.5 within [x0 − 1, x1 + 1] (one pixel of slack for rounding).
        auto first = [](double a, int n) {
            return int(std::clamp(std::floor(a - 1.5), 0.0, double(n)));
        };
        auto last = [](double e, int n) {
            return int(std::clamp(std::ceil(e + 0.5), -1.0, double(n - 1)));
        };
        rects[size_t(b)] = {first(x0, width), last(x1, width), first(y0, height), last(y1, height)};
    });
    if (behindEye)
        return {}; // a brick at or behind a perspective eye: trace every pixel
    std::vector<uint8_t> mask(size_t(width) * size_t(height), 0);
    constexpr int kBand = 16;
    parallelFor((height + kBand - 1) / kBand, m_opt.threads, [&](int64_t band) {
        const int r0 = int(band) * kBand, r1 = std::min(height, r0 + kBand) - 1;
        for (const Rect& r : rects) {
            if (r.x0 > r.x1 || r.y0 > r.y1 || r.y1 < r0 || r.y0 > r1)
                continue; // off screen or outside this band
            for (int y = std::max(r.y0, r0); y <= std::min(r.y1, r1); ++y)
                std::fill(mask.begin() + ptrdiff_t(size_t(y) * size_t(width) + size_t(r.x0)),
                          mask.begin() + ptrdiff_t(size_t(y) * size_t(width) + size_t(r.x1) + 1),
                          1);
        }
    });
    return mask;
}

template <bool kMeasured, class Walk>
CasterRayResult RayCaster::traceWith(Walk& walk, const Ray& ray, CasterScratch& scratch,
                                     std::vector<Segment>* segments, std::vector<WalkStep>* steps,
                                     const double* front) const {
    // kMeasured = false: no metric, no segment list, no step list (the image alone); the
    // metric code is then compiled out of the loop.
    assert(kMeasured || (!m_measure && !segments && !steps));
    CasterRayResult out;
    if (!walk.hit())
        return out;
    out.hit = true;
    const Grid& grid = m_volume.grid;
    const TransferFunction& tf = m_volume.tf;
    MetricAccumulator acc(m_opt.threshold, m_opt.stop);
    acc.beginRay(walk.tEntry());
    if (front)
        acc.setFront(front[0], front[1]);
    const bool regular = m_model == SegmentModel::Regular || m_model == SegmentModel::RegularColor;
    RegularSamples planes;
    RegularSamples::Cursor sample;
    if (regular) {
        planes = RegularSamples(m_step, glm::dot(ray.origin - m_camera.eye(), m_camera.forward()),
                                glm::dot(ray.dir, m_camera.forward()), walk.tEntry(), walk.tExit());
        sample = planes.cursor(planes.first());
    }
    const glm::dvec3 o = ray.origin - grid.origin();
    const glm::dvec3 invSpacing = 1.0 / grid.spacing();
    // With a cell window the metrics count only its part of the chord (a distributed render's
    // share: the other regions' ranks count theirs, mpi/).
    WindowSpan span{walk.tEntry(), walk.tExit(), true};
    if (kMeasured && m_windowed)
        span = windowSpan(grid, m_volume.window, o, ray.dir, walk.tEntry(), walk.tExit());

    // Face samples carried from one cell's exit to the next cell's entry (the field and the
    // classified colour are continuous across faces); reset after a gap.
    bool havePrev = false, firstStep = true;
    double prevValue = 0;
    TfSample prevSample;
    WalkStep step;
    // ray-regular-color's classified corners (an optional: nothing to zero for the other models).
    std::optional<CellCorners<TfSample>> regularCorners;
    for (;;) {
        if constexpr (kMeasured)
            walk.setSkipping(!m_needValues || !m_measure || acc.conditionHeld());
        if (!walk.next(step))
            break;
        if (m_windowed && step.kind == WalkStep::Kind::Cell &&
            !m_volume.window.contains(step.cell)) {
            // Another region's cell (a distributed render's partial, core/volume.h): its own
            // rank composites it; here it is crossed like skipped space.
            step.kind = WalkStep::Kind::Gap;
            step.cells = 1;
            step.tLastIn = step.tIn;
        }
        if (kMeasured && steps)
            steps->push_back(step);
        const double aBefore = out.rgba.alpha;
        const bool feedMetrics = kMeasured && m_measure && !acc.conditionHeld();

        if (step.kind == WalkStep::Kind::Gap) {
            // Skipped empty space: α = 0, so only the counting metrics move.
            out.cellsSkipped += step.cells;
            int64_t samples = step.cells + (firstStep ? 1 : 0);
            const int64_t k0Gap = regular ? sample.m : 0; // the gap's first sample
            if (regular) {
                const int64_t k = step.tOut >= walk.tExit()
                                      ? planes.last() + 1
                                      : planes.firstAtOrAfter(sample.m, step.tOut);
                samples = k - sample.m;
                sample = planes.cursor(k);
            }
            if (feedMetrics && m_windowed) {
                // The window's part of the gap only (its cells outside belong to other ranks).
                const double c0 = std::max(step.tIn, span.lo), c1 = std::min(step.tOut, span.hi);
                const double eps = m_box.tieTolerance(walk.tExit()); // the walk's
                if (c1 - c0 > eps) {
                    const CellCrossing cc = countCellsBetween(grid, o, ray.dir, c0, c1, eps);
                    int64_t own = cc.cells + (firstStep && c0 == step.tIn ? 1 : 0);
                    if (regular) {
                        const int64_t k0 =
                            c0 == step.tIn ? k0Gap : planes.firstAtOrAfter(k0Gap, c0);
                        const int64_t k1 = c1 >= walk.tExit() ? planes.last() + 1
                                                              : planes.firstAtOrAfter(k0Gap, c1);
                        own = k1 - k0;
                    }
                    SegmentMetricInput in;
                    in.vMin = kInf;
                    in.vMax = -kInf;
                    in.tIn = in.tOut = c0;
                    for (int64_t c = 0; c + 1 < cc.cells; ++c)
                        acc.addSegment(in, aBefore);
                    in.tIn = cc.tLastIn;
                    in.tOut = c1;
                    in.samples = int(own);
                    acc.addSegment(in, aBefore);
                }
            } else if (feedMetrics) {
                SegmentMetricInput in;
                in.vMin = kInf;
                in.vMax = -kInf;
                in.tIn = in.tOut = step.tIn;
                for (int64_t c = 0; c + 1 < step.cells; ++c)
                    acc.addSegment(in, aBefore);
                in.tIn = step.tLastIn;
                in.tOut = step.tOut;
                in.samples = int(samples);
                acc.addSegment(in, aBefore);
            }
            havePrev = false;
            firstStep = false;
            continue;
        }

        ++out.cellsVisited;
        const double len = step.tOut - step.tIn;
        const CellCorners<double> corners = grid.corners<double>(step.cell);
        SegmentColor seg;
        SegmentMetricInput in;
        in.tIn = step.tIn;
        in.tOut = step.tOut;
        double sIn = 0, sOut = 0, sigmaIn = 0, sigmaOut = 0, lumIn = 0, lumOut = 0;
        switch (m_model) {
        case SegmentModel::FaceData: {
            sIn = havePrev ? prevValue
                           : trilinear(corners, step.localIn.x, step.localIn.y, step.localIn.z);
            sOut = trilinear(corners, step.localOut.x, step.localOut.y, step.localOut.z);
            seg = integrateDataSegment(tf, len, sIn, sOut);
            in.samples = firstStep ? 2 : 1;
            in.vMin = std::min(sIn, sOut);
            in.vMax = std::max(sIn, sOut);
            break;
        }
        case SegmentModel::FaceColor: {
            const CellCorners<TfSample> cc = classifyCorners(tf, corners);
            const TfSample a = havePrev ? prevSample : trilinearSample(cc, step.localIn);
            const TfSample b = trilinearSample(cc, step.localOut);
            sIn = havePrev ? prevValue
                           : trilinear(corners, step.localIn.x, step.localIn.y, step.localIn.z);
            sOut = trilinear(corners, step.localOut.x, step.localOut.y, step.localOut.z);
            seg = integrateColorSegment(len, a, b);
            prevSample = b;
            sigmaIn = a.sigma;
            sigmaOut = b.sigma;
            if (kMeasured && m_intensity) {
                lumIn = luminance(a.r, a.g, a.b);
                lumOut = luminance(b.r, b.g, b.b);
            }
            in.samples = firstStep ? 2 : 1;
            in.vMin = std::min(sIn, sOut);
            in.vMax = std::max(sIn, sOut);
            break;
        }
        case SegmentModel::Exact:
        case SegmentModel::Gouraud:
            break; // not the ray caster's (checked in the constructor)
        case SegmentModel::Regular:
        case SegmentModel::RegularColor: {
            // The samples whose point lies in [tIn, tOut) (the last cell takes the rest).
            const bool lastCell = step.tOut >= walk.tExit();
            Rgba cell;
            in.vMin = kInf;
            in.vMax = -kInf;
            scratch.pieces.clear();
            if (m_model == SegmentModel::RegularColor)
                regularCorners.emplace(classifyCorners(tf, corners));
            int samples = 0;
            for (; sample.m <= planes.last(); planes.advance(sample)) {
                const double tp = sample.point;
                if (!lastCell && tp >= step.tOut)
                    break;
                const double lo = sample.lo, hi = sample.hi;
                const glm::dvec3 p =
                    glm::clamp((o + ray.dir * tp) * invSpacing - glm::dvec3(step.cell),
                               glm::dvec3(0.0), glm::dvec3(1.0));
                const double v = trilinear(corners, p.x, p.y, p.z);
                const TfSample s =
                    m_model == SegmentModel::Regular ? tf(v) : trilinearSample(*regularCorners, p);
                const SegmentColor sc = sampleSegment(hi - lo, s);
                compositeFrontToBack(cell, sc.alpha, sc.color);
                seg.tau += sc.tau;
                if (feedMetrics)
                    scratch.pieces.push_back(
                        {lo, hi, sc.alpha, m_intensity ? luminance(sc.color) : 0.0});
                in.vMin = std::min(in.vMin, v);
                in.vMax = std::max(in.vMax, v);
                ++samples;
                ++out.samples;
            }
            seg.alpha = cell.alpha;
            seg.color = cell.color;
            in.samples = samples;
            if (samples > 0) {
                sIn = in.vMin;
                sOut = in.vMax;
            }
            break;
        }
        }
        prevValue = sOut;
        havePrev = !regular;
        firstStep = false;

        if (kMeasured && feedMetrics) {
            in.alpha = seg.alpha;
            if (m_intensity)
                in.luminance = luminance(seg.color);
            acc.addSegment(in, aBefore, [&](StopKind kind, double x) {
                const bool opacity = kind == StopKind::Opacity;
                if (m_model == SegmentModel::FaceData)
                    return step.tIn + (opacity
                                           ? dataSegmentDepthAtOpacity(tf, len, sIn, sOut, x)
                                           : dataSegmentDepthAtLuminance(tf, len, sIn, sOut, x));
                if (m_model == SegmentModel::FaceColor)
                    return step.tIn + (opacity
                                           ? linearSigmaDepthAtOpacity(len, sigmaIn, sigmaOut, x)
                                           : linearPieceDepthAtLuminance(len, lumIn, sigmaIn,
                                                                         lumOut, sigmaOut, x));
                // Regular samples: constant σ and colour over each sample's part of the ray,
                // composited front to back inside the cell (a: opacity, l: luminance so far).
                double a = 0.0, l = 0.0;
                for (const RegularPiece& piece : scratch.pieces) {
                    if (opacity) {
                        const double after = a + (1.0 - a) * piece.alpha;
                        if (after >= x) {
                            const double y = 1.0 - (1.0 - x) / (1.0 - a);
                            return constantSigmaDepth(piece.tLo, piece.tHi, piece.alpha, y);
                        }
                        a = after;
                    } else {
                        const double after = l + (1.0 - a) * piece.luminance;
                        if (after >= x && piece.luminance > 0.0)
                            return constantSigmaDepthAtLuminance(piece.tLo, piece.tHi, piece.alpha,
                                                                 piece.luminance,
                                                                 (x - l) / (1.0 - a));
                        l = after;
                        a += (1.0 - a) * piece.alpha;
                    }
                }
                return step.tOut;
            });
        }
        compositeFrontToBack(out.rgba, seg.alpha, seg.color);
        if (kMeasured && segments)
            segments->push_back(Segment{grid.cellId(step.cell), step.tIn, step.tOut, sIn, sOut,
                                        seg.alpha, seg.color});

        // Colour needs the whole ray, metrics only up to the condition.
        if (m_opt.earlyExit && out.rgba.alpha >= 1.0 - kOpaqueEpsilon &&
            (!m_measure || acc.conditionHeld())) {
            out.terminatedEarly = step.tOut < walk.tExit();
            break;
        }
    }
    out.queries = walk.queries();
    if constexpr (kMeasured)
        out.metrics = acc.finish(walk.tExit());
    return out;
}

RenderResult RayCaster::render() const {
    const auto start = std::chrono::steady_clock::now();
    throwIfCancelled(m_opt);
    const int width = m_camera.imageWidth(), height = m_camera.imageHeight();
    RenderResult result;
    result.image = LayeredImage(width, height);
    const RenderImageWriter output(result.image, m_opt.metrics, m_opt.exactAlphaOut);

    // The coverage mask (two parallel passes); renderTiles checks the token again after it.
    const std::vector<uint8_t> mask = coverage();
    int64_t culled = 0;
    for (const uint8_t m : mask)
        culled += m ? 0 : 1;
    enum { kVisited, kSkipped, kEarly, kHits, kQueries, kSamples, kPacketRays, kCounts };
    const bool packets = tracesPackets();
    const bool facePackets = tracesFacePackets();
    constexpr size_t kTileRays = 16 * 16; // renderTiles' tile below
    // ray-face-data's packets: the TF's piece table for core/lanes.h once per render, and the
    // bricks as trace() gives them to the walk and traceDataImage.
    std::optional<dvrx::detail::DataPieceLanes> pieces;
    detail::FaceDataScene faceScene;
    if (facePackets) {
        pieces.emplace(m_volume.tf);
        faceScene.grid = &m_volume.grid;
        faceScene.box = &m_box;
        faceScene.skip = m_bricks && m_bricks->anyEmpty() ? m_bricks.get() : nullptr;
        faceScene.tf = &m_volume.tf;
        faceScene.pieces = &*pieces;
        faceScene.earlyExit = m_opt.earlyExit;
    }
    auto makeScratch = [&] {
        // Reused by the tile's rays; reserved only for the paths that fill it (an image render
        // with skipping allocates nothing per tile).
        CasterScratch scratch;
        if (m_measure)
            scratch.pieces.reserve(256);
        if (m_faces) {
            scratch.faces.hits.reserve(1024);
            scratch.faces.bounds.reserve(1024);
        }
        if (facePackets) {
            scratch.origins.resize(kTileRays);
            scratch.dirs.resize(kTileRays);
            scratch.pixels.resize(kTileRays);
            scratch.results.resize(kTileRays);
        }
        return scratch;
    };
    const auto counts = renderTiles<kCounts>(
        width, height, 16, m_opt, makeScratch,
        [&](const Tile& tile, CasterScratch& scratch, std::array<int64_t, kCounts>& tileCounts) {
            int64_t tVisited = 0, tSkipped = 0, tEarly = 0, tHits = 0, tQueries = 0, tSamples = 0,
                    tPacketRays = 0;
            auto count = [&](const CasterRayResult& r) {
                tVisited += r.cellsVisited;
                tSkipped += r.cellsSkipped;
                tEarly += r.terminatedEarly ? 1 : 0;
                tHits += r.hit ? 1 : 0;
                tQueries += r.queries;
                tSamples += r.samples;
            };
            // A pixel the coverage mask drops: stored and counted here (the packet loops).
            auto culledPixel = [&](int x, int y, const Ray& ray) {
                if (mask.empty() || mask[size_t(y) * size_t(width) + size_t(x)])
                    return false;
                const CasterRayResult c = culledRay(ray);
                output.store(x, y, c.rgba, c.metrics);
                count(c);
                return true;
            };
            if (facePackets) {
                // The tile's traced pixels streamed through the lanes; the same results as the
                // per-pixel loop below.
                DVRX_CHECK(size_t(tile.x1 - tile.x0) * size_t(tile.y1 - tile.y0) <= kTileRays);
                int n = 0;
                for (int y = tile.y0; y < tile.y1; ++y)
                    for (int x = tile.x0; x < tile.x1; ++x) {
                        const Ray ray = m_camera.pixelRay(x, y);
                        if (culledPixel(x, y, ray))
                            continue;
                        scratch.origins[size_t(n)] = ray.origin - m_volume.grid.origin();
                        scratch.dirs[size_t(n)] = ray.dir;
                        scratch.pixels[size_t(n++)] = {x, y};
                    }
                detail::faceDataPackets(faceScene, scratch.origins.data(), scratch.dirs.data(), n,
                                        scratch.results.data());
                tPacketRays += n;
                for (int i = 0; i < n; ++i) {
                    const CasterRayResult& r = scratch.results[size_t(i)];
                    const glm::ivec2 p = scratch.pixels[size_t(i)];
                    output.store(p.x, p.y, r.rgba, r.metrics);
                    count(r);
                }
                tileCounts = {tVisited, tSkipped, tEarly, tHits, tQueries, tSamples, tPacketRays};
                return;
            }
            if (packets) {
                // The row's traced pixels packetLanes() at a time; the same results as the
                // per-pixel loop below.
                constexpr int kMaxLanes = detail::kPacketRays;
                const int lanes = detail::packetLanes();
                for (int y = tile.y0; y < tile.y1; ++y)
                    for (int x0 = tile.x0; x0 < tile.x1;) {
                        Ray rays[kMaxLanes];
                        CasterRayResult r[kMaxLanes];
                        int xs[kMaxLanes], n = 0;
                        for (; x0 < tile.x1 && n < lanes; ++x0) {
                            const Ray ray = m_camera.pixelRay(x0, y);
                            if (culledPixel(x0, y, ray))
                                continue;
                            rays[n] = ray;
                            xs[n++] = x0;
                        }
                        tracePacket(rays, n, r);
                        tPacketRays += n;
                        for (int l = 0; l < n; ++l) {
                            output.store(xs[l], y, r[l].rgba, r[l].metrics);
                            count(r[l]);
                        }
                    }
                tileCounts = {tVisited, tSkipped, tEarly, tHits, tQueries, tSamples, tPacketRays};
                return;
            }
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    // Segment lists only when a visitor asks for them (SPEC §5 Memory).
                    std::vector<Segment> raySegments;
                    const Ray ray = m_camera.pixelRay(x, y);
                    CasterRayResult r;
                    if (!mask.empty() && !mask[size_t(y) * size_t(width) + size_t(x)]) {
                        r = culledRay(ray);
                    } else {
                        r = trace(
                            ray, scratch, m_opt.segmentVisitor ? &raySegments : nullptr, nullptr,
                            m_opt.metricFront ? m_opt.metricFront->data() +
                                                    2 * (size_t(y) * size_t(width) + size_t(x))
                                              : nullptr);
                    }
                    for (const Segment& s : raySegments)
                        m_opt.segmentVisitor(SegmentRecord{x, y, s});
                    output.store(x, y, r.rgba, r.metrics);
                    count(r);
                }
            tileCounts = {tVisited, tSkipped, tEarly, tHits, tQueries, tSamples, tPacketRays};
        });
    const double visited = double(counts[kVisited]);

    auto& st = result.stats;
    st["cells_visited"] = visited;
    if (countsSkipped())
        st["cells_skipped"] = double(counts[kSkipped]);
    st["segments"] = visited;
    st["rays_hit"] = double(counts[kHits]);
    st["rays_terminated_early"] = double(counts[kEarly]);
    st["embree_queries"] = double(counts[kQueries]);
    if (!mask.empty())
        st["pixels_culled"] = double(culled); // rays no non-empty brick projects onto
    if (m_bricks) {
        st["bricks_total"] = double(m_bricks->brickCount());
        st["bricks_nonempty"] = double(m_bricks->nonEmptyCount());
        st["brick_runs"] = double(m_bricks->runs().size()); // Embree primitives
        st["brick_size"] = double(m_bricks->brickCells());
        st["bvh_build_ms"] = m_bvhMs;
        st["brick_ranges_ms"] = m_bricks->rangeMs();
    }
    if (m_faces) {
        st["face_quads"] = double(m_faces->quadCount());
        st["face_mesh_build_ms"] = m_faceMs;
    }
    if (m_model == SegmentModel::Regular || m_model == SegmentModel::RegularColor) {
        st["step"] = m_step;
        st["samples"] = double(counts[kSamples]);
        if (packets)
            st["packet_rays"] = double(counts[kPacketRays]); // rays traced in vector lanes
    }
    if (facePackets)
        st["packet_rays"] = double(counts[kPacketRays]);
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

RenderResult renderRayCaster(const Volume& volume, const Camera& camera, const RenderOptions& opt,
                             SegmentModel model) {
    const auto start = std::chrono::steady_clock::now();
    const RayCaster caster(volume, camera, opt, model);
    RenderResult r = caster.render();
    // Wall time includes the brick map / face mesh build.
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

} // namespace dvrx::raycast
