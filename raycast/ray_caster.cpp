#include "raycast/ray_caster.h"
#include "raycast/infinity.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/regular_samples.h"
#include "core/render_image.h"
#include "core/segment_models.h"

namespace dvrx::raycast {
namespace {

/// Trilinear interpolation of classified corner samples (colour and σ separately).
TfSample trilinearSample(const CellCorners<TfSample>& c, glm::dvec3 p) {
    CellCorners<double> r, g, b, s;
    for (int i = 0; i < 8; ++i) {
        r[size_t(i)] = c[size_t(i)].r;
        g[size_t(i)] = c[size_t(i)].g;
        b[size_t(i)] = c[size_t(i)].b;
        s[size_t(i)] = c[size_t(i)].sigma;
    }
    return {trilinear(r, p.x, p.y, p.z), trilinear(g, p.x, p.y, p.z), trilinear(b, p.x, p.y, p.z),
            trilinear(s, p.x, p.y, p.z)};
}

CellCorners<TfSample> classify(const TransferFunction& tf, const CellCorners<double>& v) {
    // Built in place (a default-constructed array would first be zeroed, once per cell).
    return {tf(v[0]), tf(v[1]), tf(v[2]), tf(v[3]), tf(v[4]), tf(v[5]), tf(v[6]), tf(v[7])};
}

} // namespace

std::string_view algorithmName(SegmentModel model) {
    switch (model) {
    case SegmentModel::FaceData:
        return "ray-face-data";
    case SegmentModel::FaceColor:
        return "ray-face-color";
    case SegmentModel::Regular:
        return "ray-regular";
    case SegmentModel::RegularColor:
        return "ray-regular-color";
    }
    return "?";
}

RayCaster::RayCaster(const Scene& scene, const Camera& camera, const RenderOptions& opt,
                     SegmentModel model, int brickCells)
    : m_scene(scene), m_camera(camera), m_opt(opt), m_model(model) {
    m_step = opt.step > 0.0 ? opt.step : defaultRegularStep(scene.grid);
    m_measure = !opt.metrics.empty();
    m_needValues = opt.metrics.contains(Metric::VMin) || opt.metrics.contains(Metric::VMax);
    if (opt.traversal == "embree-faces") {
        m_faces = std::make_unique<FaceMesh>(scene.grid);
        m_faceMs = m_faces->buildMs();
    } else if (!opt.traversal.empty() && opt.traversal != "cell-walk") {
        throw InputError("", "--traversal", opt.traversal, "expected cell-walk or embree-faces");
    } else if (opt.emptySpaceSkipping) {
        m_bricks = std::make_unique<BrickMap>(scene.grid, brickCells, opt.threads);
        m_bvhMs = m_bricks->rebuild(scene.tf, opt.threads);
    }
}

RayCaster::~RayCaster() = default;

CasterRayResult RayCaster::trace(const Ray& ray, CasterScratch& scratch,
                                 std::vector<Segment>* segments,
                                 std::vector<WalkStep>* steps) const {
    const glm::dvec3 o = ray.origin - m_scene.grid.origin();
    if (m_faces) {
        FaceMeshWalk walk(*m_faces, m_scene.grid, o, ray.dir, scratch.faces);
        return traceWith(walk, ray, scratch, segments, steps);
    }
    CellWalk walk(m_scene.grid, o, ray.dir, m_bricks.get());
    walk.setCounting(countsSkipped() || segments || steps);
    // The regular models sample at their own planes; the face samples are only for probes.
    walk.setFaceSamples(
        !(m_model == SegmentModel::Regular || m_model == SegmentModel::RegularColor) || steps);
    return traceWith(walk, ray, scratch, segments, steps);
}

template <class Walk>
CasterRayResult RayCaster::traceWith(Walk& walk, const Ray& ray, CasterScratch& scratch,
                                     std::vector<Segment>* segments,
                                     std::vector<WalkStep>* steps) const {
    CasterRayResult out;
    if (!walk.hit())
        return out;
    out.hit = true;
    const Grid& grid = m_scene.grid;
    const TransferFunction& tf = m_scene.tf;
    MetricAccumulator acc(m_opt.threshold);
    acc.beginRay(walk.tEntry());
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

    // Face samples carried from one cell's exit to the next cell's entry (the field and the
    // classified colour are continuous across faces); reset after a gap.
    bool havePrev = false, firstStep = true;
    double prevValue = 0;
    TfSample prevSample;
    WalkStep step;
    // ray-regular-color's classified corners (an optional: nothing to zero for the other models).
    std::optional<CellCorners<TfSample>> regularCorners;
    for (;;) {
        walk.setSkipping(!m_needValues || !m_measure || acc.conditionHeld());
        if (!walk.next(step))
            break;
        if (steps)
            steps->push_back(step);
        const double aBefore = out.rgba.alpha;
        const bool feedMetrics = m_measure && !acc.conditionHeld();

        if (step.kind == WalkStep::Kind::Gap) {
            // Skipped empty space: α = 0, so only the counting metrics move.
            out.cellsSkipped += step.cells;
            int64_t samples = step.cells + (firstStep ? 1 : 0);
            if (regular) {
                const int64_t k = step.tOut >= walk.tExit()
                                      ? planes.last() + 1
                                      : planes.firstAtOrAfter(sample.m, step.tOut);
                samples = k - sample.m;
                sample = planes.cursor(k);
            }
            if (feedMetrics) {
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
        double sIn = 0, sOut = 0, sigmaIn = 0, sigmaOut = 0;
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
            const CellCorners<TfSample> cc = classify(tf, corners);
            const TfSample a = havePrev ? prevSample : trilinearSample(cc, step.localIn);
            const TfSample b = trilinearSample(cc, step.localOut);
            sIn = havePrev ? prevValue
                           : trilinear(corners, step.localIn.x, step.localIn.y, step.localIn.z);
            sOut = trilinear(corners, step.localOut.x, step.localOut.y, step.localOut.z);
            seg = integrateColorSegment(len, a, b);
            prevSample = b;
            sigmaIn = a.sigma;
            sigmaOut = b.sigma;
            in.samples = firstStep ? 2 : 1;
            in.vMin = std::min(sIn, sOut);
            in.vMax = std::max(sIn, sOut);
            break;
        }
        case SegmentModel::Regular:
        case SegmentModel::RegularColor: {
            // The samples whose point lies in [tIn, tOut) (the last cell takes the rest).
            const bool lastCell = step.tOut >= walk.tExit();
            Rgba cell;
            in.vMin = kInf;
            in.vMax = -kInf;
            scratch.pieces.clear();
            if (m_model == SegmentModel::RegularColor)
                regularCorners.emplace(classify(tf, corners));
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
                    scratch.pieces.push_back({lo, hi, sc.alpha});
                in.vMin = std::min(in.vMin, v);
                in.vMax = std::max(in.vMax, v);
                ++samples;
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

        if (feedMetrics) {
            in.alpha = seg.alpha;
            acc.addSegment(in, aBefore, [&](double x) {
                if (m_model == SegmentModel::FaceData)
                    return step.tIn + dataSegmentDepthAtOpacity(tf, len, sIn, sOut, x);
                if (m_model == SegmentModel::FaceColor)
                    return step.tIn + linearSigmaDepthAtOpacity(len, sigmaIn, sigmaOut, x);
                // Regular samples: constant σ over each sample's part of the ray.
                double a = 0.0;
                for (const RegularPiece& piece : scratch.pieces) {
                    const double after = a + (1.0 - a) * piece.alpha;
                    if (after >= x) {
                        const double y = 1.0 - (1.0 - x) / (1.0 - a);
                        return constantSigmaDepth(piece.tLo, piece.tHi, piece.alpha, y);
                    }
                    a = after;
                }
                return step.tOut;
            });
        }
        compositeFrontToBack(out.rgba, seg.alpha, seg.color);
        if (segments)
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
    out.metrics = acc.finish(walk.tExit());
    return out;
}

RenderResult RayCaster::render() const {
    const auto start = std::chrono::steady_clock::now();
    const int width = m_camera.imageWidth(), height = m_camera.imageHeight();
    RenderResult result;
    result.image = LayeredImage(width, height);
    const RenderImageWriter output(result.image, m_opt.metrics);

    std::atomic<int64_t> visited{0}, skipped{0}, early{0}, hits{0}, queries{0};
    parallelFor2D(width, height, 16, m_opt.threads, [&](const Tile& tile) {
        CasterScratch scratch;
        scratch.pieces.reserve(256);
        scratch.faces.hits.reserve(1024);
        scratch.faces.bounds.reserve(1024);
        int64_t tVisited = 0, tSkipped = 0, tEarly = 0, tHits = 0, tQueries = 0;
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x) {
                // Segment lists only when a visitor asks for them (SPEC §5 Memory).
                std::vector<Segment> raySegments;
                const CasterRayResult r = trace(m_camera.pixelRay(x, y), scratch,
                                                m_opt.segmentVisitor ? &raySegments : nullptr);
                for (const Segment& s : raySegments)
                    m_opt.segmentVisitor(SegmentRecord{x, y, s});
                output.store(x, y, r.rgba, r.metrics);
                tVisited += r.cellsVisited;
                tSkipped += r.cellsSkipped;
                tEarly += r.terminatedEarly ? 1 : 0;
                tHits += r.hit ? 1 : 0;
                tQueries += r.queries;
            }
        visited += tVisited;
        skipped += tSkipped;
        early += tEarly;
        hits += tHits;
        queries += tQueries;
        if (m_opt.progress)
            m_opt.progress->add(int64_t(tile.x1 - tile.x0) * (tile.y1 - tile.y0));
    });

    auto& st = result.stats;
    st["cells_visited"] = double(visited.load());
    if (countsSkipped())
        st["cells_skipped"] = double(skipped.load());
    st["segments"] = double(visited.load());
    st["rays_hit"] = double(hits.load());
    st["rays_terminated_early"] = double(early.load());
    st["embree_queries"] = double(queries.load());
    if (m_bricks) {
        st["bricks_total"] = double(m_bricks->brickCount());
        st["bricks_nonempty"] = double(m_bricks->nonEmptyCount());
        st["brick_size"] = double(m_bricks->brickCells());
        st["bvh_build_ms"] = m_bvhMs;
        st["brick_ranges_ms"] = m_bricks->rangeMs();
    }
    if (m_faces) {
        st["face_quads"] = double(m_faces->quadCount());
        st["face_mesh_build_ms"] = m_faceMs;
    }
    if (m_model == SegmentModel::Regular || m_model == SegmentModel::RegularColor)
        st["step"] = m_step;
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

RenderResult renderRayCaster(const Scene& scene, const Camera& camera, const RenderOptions& opt,
                             SegmentModel model) {
    const auto start = std::chrono::steady_clock::now();
    const RayCaster caster(scene, camera, opt, model);
    RenderResult r = caster.render();
    // Wall time includes the brick map / face mesh build.
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

} // namespace dvrx::raycast
