#include "crossval/comparison.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "io/reproduction.h"

namespace dvrx::crossval {

namespace {

const AlgorithmInfo& requireBuilt(const AlgorithmRegistry& registry, const std::string& name,
                                  const std::string& option) {
    const AlgorithmInfo* info = registry.find(name);
    if (!info)
        throw InputError("", option, name, "unknown algorithm (see `dvrx list`)");
    if (!info->built())
        throw InputError("", option, name, "this algorithm is not built yet (see `dvrx list`)");
    return *info;
}

/// Does this algorithm stream each pixel's segments front to back?
bool streamsFrontToBack(const AlgorithmInfo& info, const RenderOptions& opt) {
    return info.basis == Basis::Ray || !opt.backToFront;
}

AlgorithmRun runOne(const AlgorithmInfo& info, const Scene& scene, const Camera& camera,
                    const RenderOptions& base, const StreamRequest& request) {
    AlgorithmRun run;
    run.name = info.name;
    run.options = base;
    run.streams = std::make_unique<SegmentStreams>(camera.imageWidth(), camera.imageHeight(),
                                                   request, streamsFrontToBack(info, base));
    const bool wantStream = request.keepSegments || request.contributions ||
                            request.contributionVolume || request.contributionColor ||
                            request.probeCell >= 0;
    RenderOptions opt = base;
    if (wantStream)
        opt.segmentVisitor = run.streams->visitor();
    run.result = info.render(scene.volume(), camera, opt);
    run.streams->finish();
    return run;
}

/// ssim.R, ssim.G, ssim.B and flip.error of a against b (CompareRequest::imageMetrics), on both
/// renders composited over the request's background; the maps move into the layers.
void addImageMetrics(CompareResult& r, const CompareRequest& req) {
    const auto wants = [&](const char* m) {
        return std::find(req.imageMetrics.begin(), req.imageMetrics.end(), m) !=
               req.imageMetrics.end();
    };
    if (!wants("ssim") && !wants("flip"))
        return;
    r.background = req.background;
    const int threads = req.options.threads;
    const RgbImage a = compositeOver(r.layers, "a.", req.background);
    const RgbImage b = compositeOver(r.layers, "b.", req.background);
    if (wants("ssim")) {
        r.ssim = ssim(a, b, threads);
        for (size_t c = 0; c < 3; ++c)
            r.layers.addChannel(std::string("ssim.") + "RGB"[c]) = std::move(r.ssim->map[c]);
    }
    if (wants("flip")) {
        r.flip = flip(a, b, req.flipPixelsPerDegree, threads);
        r.layers.addChannel("flip.error") = std::move(r.flip->map);
    }
}

/// The parameters and means of the image metrics, for the JSON and the EXR header.
nlohmann::json imageMetricsJson(const CompareResult& r) {
    nlohmann::json j = {{"background", r.background}};
    if (r.ssim)
        j["ssim"] = {{"R", r.ssim->mean[0]},          {"G", r.ssim->mean[1]},
                     {"B", r.ssim->mean[2]},          {"mean", r.ssim->meanAll},
                     {"window", 2 * kSsimRadius + 1}, {"sigma", kSsimSigma},
                     {"border", kSsimRadius}};
    if (r.flip)
        j["flip"] = {{"mean", r.flip->mean}, {"pixels_per_degree", r.flip->pixelsPerDegree}};
    return j;
}

} // namespace

CompareResult runComparison(const AlgorithmRegistry& registry, const Scene& scene,
                            const Camera& camera, const CompareRequest& request) {
    const AlgorithmInfo& infoA = requireBuilt(registry, request.a, "--a");
    const AlgorithmInfo& infoB = requireBuilt(registry, request.b, "--b");
    const Grid& grid = scene.grid;
    const int width = camera.imageWidth(), height = camera.imageHeight();

    // What each stream is reduced to.
    StreamRequest sr;
    sr.threshold = request.options.threshold;
    sr.stop = request.options.stop;
    sr.cellCount = grid.cellCount();
    sr.contributions = request.similarity;
    sr.contributionVolume = request.contributionVolume;
    sr.contributionColor = request.contributionColor;
    for (const TfPoint& p : scene.tf.points())
        sr.maxColor = std::max({sr.maxColor, p.r, p.g, p.b});
    sr.keepSegments = request.agreement;
    RenderOptions opt = request.options;
    opt.segmentVisitor = nullptr;
    if (request.agreement) {
        // The whole cell sequence of every ray: a ray crosses at most nx+ny+nz−3 cells.
        const glm::ivec3 d = grid.dims();
        const int64_t perRay = int64_t(d.x) + d.y + d.z - 3;
        const int64_t bound = int64_t(width) * height * perRay;
        if (bound > request.maxSegments)
            throw InputError("", "--size", std::to_string(width) + "x" + std::to_string(height),
                             "agreement keeps every segment: up to " + std::to_string(bound) +
                                 " per algorithm, more than the limit of " +
                                 std::to_string(request.maxSegments) +
                                 "; choose a smaller --size (or raise --max-segments)");
        opt.earlyExit = false;
        opt.emptySpaceSkipping = request.agreementSkipping;
    }

    CompareResult out;
    out.a = runOne(infoA, scene, camera, opt, sr);
    out.b = runOne(infoB, scene, camera, opt, sr);
    out.layers = LayeredImage(width, height);
    addPairLayers(out.layers, out.a.result.image, out.b.result.image, opt.metrics);
    if (request.similarity)
        addSimilarityLayers(out.layers, *out.a.streams, *out.b.streams);

    if (request.agreement) {
        const double diagonal = glm::length(grid.boundsUpper() - grid.boundsLower());
        const RayBasis* ra = &out.a.streams->rays();
        const RayBasis* rb = &out.b.streams->rays();
        RayBasis fa, fb;
        if (request.agreementSkipping) {
            fa = contributingSegments(*ra);
            fb = contributingSegments(*rb);
            ra = &fa;
            rb = &fb;
        }
        out.agreement =
            addAgreementLayers(out.layers, *ra, *rb, diagonal, request.agreementTolerances);
        if (request.footprints)
            out.footprints =
                compareFootprints(toFootprints(*ra), toFootprints(*rb),
                                  out.agreement->depthTolerance, request.agreementTolerances.rgba);
    }

    if (request.reference) {
        const AlgorithmInfo& exact = requireBuilt(registry, "ray-exact", "--reference");
        RenderOptions ro = request.options;
        ro.segmentVisitor = nullptr;
        ro.metrics = MetricSet::none();
        out.reference = exact.render(scene.volume(), camera, ro);
        const LayeredImage& ref = out.reference->image;
        for (const char* role : {"a", "b"}) {
            std::vector<float>& err = out.layers.addChannel(roleChannel(role, "err"));
            for (const char* c : {"R", "G", "B", "A"}) {
                const std::vector<float>& v = out.layers.channel(std::string(role) + "." + c);
                const std::vector<float>& r = ref.channel(c);
                for (size_t i = 0; i < err.size(); ++i)
                    err[i] = std::max(err[i], std::abs(v[i] - r[i]));
            }
        }
    }
    return out;
}

std::vector<ChannelDiff> summarize(const LayeredImage& layers, const MetricSet& metrics,
                                   const Tolerances& tolerances) {
    std::vector<ChannelDiff> rows;
    const int w = layers.width();
    for (const char* c : {"R", "G", "B", "A"})
        rows.push_back(compareChannel(std::string("diff.") + c,
                                      layers.channel(std::string("a.") + c),
                                      layers.channel(std::string("b.") + c), w, tolerances));
    for (Metric m : metrics.list()) {
        const std::string name(metricName(m));
        const std::string ca = roleChannel("a", name), cb = roleChannel("b", name);
        if (layers.find(ca) && layers.find(cb))
            rows.push_back(compareChannel(roleChannel("diff", name), layers.channel(ca),
                                          layers.channel(cb), w, tolerances));
    }
    for (const char* e : {"a.err", "b.err"})
        if (const auto* v = layers.find(e)) {
            const std::vector<float> zero(v->size(), 0.0f);
            rows.push_back(compareChannel(e, *v, zero, w, tolerances));
        }
    return rows;
}

Verdict judgeImage(const std::vector<ChannelDiff>& summary, const Tolerances& tolerances) {
    for (const ChannelDiff& d : summary)
        if (d.channel.rfind("diff.", 0) == 0 && d.channel.size() == 6 &&
            judge(d, tolerances) == Verdict::Fail)
            return Verdict::Fail;
    return Verdict::Pass;
}

CompareRequest defaultCompareRequest(const Scene& scene) {
    CompareRequest req;
    req.a = scene.compareA;
    req.b = scene.compareB;
    req.options = scene.render;
    req.similarity = true;
    req.agreementIfReciprocal = true;
    return req;
}

CompareResult compare(const AlgorithmRegistry& registry, const Scene& scene,
                      const CompareRequest& request) {
    CompareRequest req = request;
    const Camera camera = scene.makeCamera();
    std::vector<std::string> notes;
    // Probes are checked before any work.
    if (req.probeXY) {
        const auto [x, y] = *req.probeXY;
        if (x < 0 || x >= scene.width || y < 0 || y >= scene.height)
            throw InputError("", "--pixel", std::to_string(x) + "," + std::to_string(y),
                             "outside the image (" + std::to_string(scene.width) + "x" +
                                 std::to_string(scene.height) + ")");
    }
    if (req.probeCell && (*req.probeCell < 0 || *req.probeCell >= scene.grid.cellCount()))
        throw InputError("", "--cell", std::to_string(*req.probeCell), "not a cell of the grid");
    for (const std::string& m : req.imageMetrics) {
        if (m != "ssim" && m != "flip")
            throw InputError("", "--image-metrics", m, "unknown image metric (ssim, flip)");
        if (m == "ssim" &&
            (scene.width < 2 * kSsimRadius + 1 || scene.height < 2 * kSsimRadius + 1))
            throw InputError("", "--image-metrics", m,
                             "SSIM needs an image of at least 11x11 pixels (its window), not " +
                                 std::to_string(scene.width) + "x" + std::to_string(scene.height));
    }
    // agree.* for reciprocal pairs, when both ray bases fit in memory.
    if (req.agreementIfReciprocal && isReciprocal(req.a, req.b)) {
        const glm::ivec3 d = scene.grid.dims();
        const int64_t bound = int64_t(scene.width) * scene.height * (int64_t(d.x) + d.y + d.z - 3);
        req.agreement = bound <= req.maxSegments;
        if (!req.agreement)
            notes.push_back("agree.* skipped: up to " + std::to_string(bound) +
                            " segments per algorithm, more than --max-segments");
    }

    CompareResult r = runComparison(registry, scene, camera, req);
    r.scene = scene.path.string();
    r.sceneName = scene.name;
    r.tolerances = req.tolerances;
    r.notes = std::move(notes);
    addImageMetrics(r, req);
    r.summary = summarize(r.layers, req.options.metrics, req.tolerances);
    r.verdict = judgeImage(r.summary, req.tolerances);

    LayeredImage& img = r.layers;
    addSceneAttributes(img, scene, camera);
    addRunAttributes(img, "a", req.a, r.a.options, r.a.result);
    addRunAttributes(img, "b", req.b, r.b.options, r.b.result);
    if (r.reference)
        img.attributes()["dvrx:reference.timeRenderSeconds"] =
            nlohmann::json(r.reference->seconds).dump();
    nlohmann::json layers = nlohmann::json::array();
    for (const ChannelDiff& d : r.summary)
        layers.push_back(toJson(d));
    img.attributes()["dvrx:summary"] = layers.dump();
    if (r.ssim || r.flip)
        img.attributes()["dvrx:imageMetrics"] = imageMetricsJson(r).dump();

    // The probes that explain the difference, rendered without progress (one more render of
    // each algorithm per probe).
    RenderOptions probeOptions = req.options;
    probeOptions.progress = nullptr;
    if (req.probePixel || req.probeXY) {
        PixelProbePair p;
        if (req.probeXY) {
            p.x = (*req.probeXY)[0];
            p.y = (*req.probeXY)[1];
        } else {
            for (const ChannelDiff& d : r.summary)
                if (d.channel == "diff.A" && d.maxAbs > 0 && d.maxX >= 0) {
                    p.x = d.maxX;
                    p.y = d.maxY;
                    p.atLargestDiff = true;
                }
            if (!p.atLargestDiff) {
                p.x = scene.width / 2;
                p.y = scene.height / 2;
            }
        }
        for (const std::string* name : {&req.a, &req.b})
            p.probes.push_back(probePixel(registry, *name, scene, camera, probeOptions, p.x, p.y));
        r.pixelProbe = std::move(p);
    }
    if (req.probeCell) {
        CellProbePair c;
        c.cell = *req.probeCell;
        c.ijk = scene.grid.cellCoords(c.cell);
        c.a = probeCell(registry, req.a, scene, camera, probeOptions, c.cell);
        c.b = probeCell(registry, req.b, scene, camera, probeOptions, c.cell);
        r.cellProbe = std::move(c);
    }
    return r;
}

nlohmann::json toJson(const CompareResult& r) {
    nlohmann::json j = {{"a", r.a.name},
                        {"b", r.b.name},
                        {"scene", r.scene},
                        {"width", r.layers.width()},
                        {"height", r.layers.height()},
                        {"pass", r.verdict == Verdict::Pass},
                        {"tolerances",
                         {{"fail", r.tolerances.fail},
                          {"fail_relative", r.tolerances.failRelative},
                          {"fail_percent", r.tolerances.failPercent},
                          {"hardfail", r.tolerances.hardFail}}},
                        {"seconds", {{"a", r.a.result.seconds}, {"b", r.b.result.seconds}}},
                        {"layers", nlohmann::json::array()},
                        {"channels", r.layers.channelNames()}};
    if (r.reference)
        j["seconds"]["reference"] = r.reference->seconds;
    for (const ChannelDiff& d : r.summary)
        j["layers"].push_back(toJson(d));
    if (r.agreement)
        j["agreement"] = {
            {"pixels", r.agreement->pixels},      {"cells_agree", r.agreement->cellsAgree},
            {"ties", r.agreement->ties},          {"max_rgba", r.agreement->maxRgba},
            {"max_depth", r.agreement->maxDepth}, {"pass", r.agreement->pass()}};
    for (const std::string& n : r.notes)
        j["notes"].push_back(n);
    if (r.pixelProbe)
        j["probe_pixel"] = pixelProbeJson(r.pixelProbe->probes, 1e-9);
    if (r.cellProbe)
        j["probe_cell"] = {{"cell", r.cellProbe->cell},
                           {"ijk", {r.cellProbe->ijk.x, r.cellProbe->ijk.y, r.cellProbe->ijk.z}}};
    if (r.ssim)
        j["ssim"] = r.ssim->meanAll;
    if (r.flip)
        j["flip"] = r.flip->mean;
    if (r.ssim || r.flip)
        j["image_metrics"] = imageMetricsJson(r);
    return j;
}

std::string pairName(const std::string& a, const std::string& b) {
    const AlgorithmInfo* x = findAlgorithm(a);
    return x && x->reciprocal == b ? x->pairName : a + "_vs_" + b;
}

PairVerdict validatePair(const AlgorithmRegistry& registry, const Scene& scene,
                         const std::string& a, const std::string& b,
                         const CompareRequest& request) {
    CompareRequest req = request;
    req.a = a;
    req.b = b;
    req.similarity = false;
    req.agreement = true;
    req.footprints = true;
    const Camera camera = scene.makeCamera();
    PairVerdict v;
    v.a = a;
    v.b = b;
    v.pairName = pairName(a, b);
    v.compareAll = !req.agreementSkipping;
    v.result = runComparison(registry, scene, camera, req);
    v.result.scene = scene.path.string();
    v.result.sceneName = scene.name;
    LayeredImage& img = v.result.layers;
    addSceneAttributes(img, scene, camera);
    addRunAttributes(img, "a", a, v.result.a.options, v.result.a.result);
    addRunAttributes(img, "b", b, v.result.b.options, v.result.b.result);
    if (req.probePixel && !v.pass()) {
        const AgreementSummary& s = *v.result.agreement;
        RenderOptions po = v.result.a.options; // no early exit, no skipping: as crossval renders
        po.progress = nullptr;
        PixelProbePair p;
        p.x = s.worstX;
        p.y = s.worstY;
        for (const std::string* name : {&a, &b})
            p.probes.push_back(probePixel(registry, *name, scene, camera, po, p.x, p.y));
        v.result.pixelProbe = std::move(p);
    }
    return v;
}

nlohmann::json toJson(const PairVerdict& v) {
    const CompareResult& r = v.result;
    const AgreementSummary& s = *r.agreement;
    nlohmann::json j = {{"a", v.a},
                        {"b", v.b},
                        {"reciprocal", isReciprocal(v.a, v.b)},
                        {"compared", v.compareAll ? "every segment" : "segments with alpha > 0"},
                        {"pass", s.pass()},
                        {"pixels", s.pixels},
                        {"cells_agree", s.cellsAgree},
                        {"ties", s.ties},
                        {"failing_pixels", s.failing},
                        {"max_rgba", s.maxRgba},
                        {"max_depth", s.maxDepth},
                        {"depth_tolerance", s.depthTolerance},
                        {"segments_a", r.a.streams->rays().segmentCount()},
                        {"segments_b", r.b.streams->rays().segmentCount()},
                        {"seconds_a", r.a.result.seconds},
                        {"seconds_b", r.b.result.seconds}};
    if (r.footprints)
        j["footprints"] = {{"cells", r.footprints->cells},
                           {"cells_agree", r.footprints->cellsAgree}};
    if (!s.pass())
        j["worst"] = {{"pixel", {s.worstX, s.worstY}},
                      {"reason", disagreementName(s.worst.first)},
                      {"segment", s.worst.index},
                      {"cell_a", s.worst.cellA},
                      {"cell_b", s.worst.cellB}};
    return j;
}

} // namespace dvrx::crossval
