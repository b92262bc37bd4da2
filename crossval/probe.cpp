#include "crossval/probe.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "crossval/streams.h"
#include "io/exr.h"

namespace dvrx::crossval {

namespace fs = std::filesystem;

namespace {
const AlgorithmInfo& requireBuilt(const AlgorithmRegistry& registry, const std::string& name) {
    const AlgorithmInfo* info = registry.find(name);
    if (!info || !info->built())
        throw InputError("", "--a/--b", name, "unknown or not built algorithm (see `dvrx list`)");
    return *info;
}
} // namespace

PixelProbe makePixelProbe(const Grid& grid, const std::string& algorithm, int x, int y,
                          const std::vector<Segment>& segments) {
    PixelProbe p;
    p.algorithm = algorithm;
    p.x = x;
    p.y = y;
    Rgba acc;
    for (const Segment& s : segments) {
        ProbeRow r;
        r.segment = s;
        r.ijk = s.cell >= 0 && s.cell < grid.cellCount() ? grid.cellCoords(s.cell) : glm::ivec3(-1);
        r.w = (1.0 - acc.alpha) * s.alpha;
        compositeFrontToBack(acc, s.alpha, s.color);
        r.alphaAfter = acc.alpha;
        r.colorAfter = acc.color;
        p.rows.push_back(r);
    }
    return p;
}

PixelProbe probePixel(const AlgorithmRegistry& registry, const std::string& algorithm,
                      const Scene& scene, const Camera& camera, const RenderOptions& options, int x,
                      int y) {
    const AlgorithmInfo& info = requireBuilt(registry, algorithm);
    // Only this pixel's records are kept; they all come from one thread.
    std::vector<Segment> kept;
    RenderOptions opt = options;
    opt.spp = 1; // a probe follows the primary ray (supersampling changes only the image)
    opt.segmentVisitor = [&kept, x, y](const SegmentRecord& r) {
        if (r.x == x && r.y == y && r.segment.tOut > r.segment.tIn)
            kept.push_back(r.segment);
    };
    info.render(scene.volume(), camera, opt);
    std::stable_sort(kept.begin(), kept.end(),
                     [](const Segment& a, const Segment& b) { return a.tIn < b.tIn; });
    return makePixelProbe(scene.grid, algorithm, x, y, kept);
}

nlohmann::json pixelProbeJson(const std::vector<PixelProbe>& probes, double tolerance) {
    nlohmann::json j;
    j["pixel"] =
        probes.empty() ? nlohmann::json::array() : nlohmann::json{probes[0].x, probes[0].y};
    j["algorithms"] = nlohmann::json::array();
    for (const PixelProbe& p : probes) {
        nlohmann::json segs = nlohmann::json::array();
        for (const ProbeRow& r : p.rows) {
            const Segment& s = r.segment;
            segs.push_back({{"cell", s.cell},
                            {"i", r.ijk.x},
                            {"j", r.ijk.y},
                            {"k", r.ijk.z},
                            {"t_in", s.tIn},
                            {"t_out", s.tOut},
                            {"s_in", s.sIn},
                            {"s_out", s.sOut},
                            {"alpha", s.alpha},
                            {"color", {s.color.r, s.color.g, s.color.b}},
                            {"w", r.w},
                            {"A", r.alphaAfter},
                            {"C", {r.colorAfter.r, r.colorAfter.g, r.colorAfter.b}},
                            {"I", dvrx::luminance(r.colorAfter)}});
        }
        j["algorithms"].push_back({{"name", p.algorithm}, {"segments", segs}});
    }
    if (probes.size() == 2) {
        const ProbeListComparison c = compareProbeLists(probes[0], probes[1], tolerance);
        j["identical"] = c.identical;
        j["same_cells"] = c.sameCells;
        // A difference of t, s, α, C means something only between segments of the same cell.
        j["max_difference"] = c.maxDifference ? nlohmann::json(*c.maxDifference) : nullptr;
        j["tolerance"] = tolerance;
        if (!c.sameCells) {
            auto cells = [](const std::vector<ProbeListComparison::Unmatched>& rows) {
                nlohmann::json out = nlohmann::json::array();
                for (const auto& u : rows)
                    out.push_back({{"segment", u.segment},
                                   {"cell", u.cell},
                                   {"ijk", {u.ijk.x, u.ijk.y, u.ijk.z}},
                                   {"alpha", u.alpha}});
                return out;
            };
            nlohmann::json d = {
                {"only_a", cells(c.onlyA)},
                {"only_b", cells(c.onlyB)},
                {"any_alpha", c.unmatchedHaveAlpha},
                {"same_cells_with_alpha", c.sameCellsWithAlpha},
                {"max_difference_with_alpha",
                 c.maxDifferenceWithAlpha ? nlohmann::json(*c.maxDifferenceWithAlpha) : nullptr}};
            if (c.firstDifference)
                d["first"] = {{"segment", *c.firstDifference},
                              {"cell_a", c.firstCellA},
                              {"cell_b", c.firstCellB}};
            j["cell_differences"] = d;
        }
    }
    return j;
}

namespace {

/// The largest |Δ| of t_in, t_out, s_in, s_out, α and colour between two segments.
double segmentDifference(const Segment& sa, const Segment& sb) {
    double d =
        std::max({std::abs(sa.tIn - sb.tIn), std::abs(sa.tOut - sb.tOut), std::abs(sa.sIn - sb.sIn),
                  std::abs(sa.sOut - sb.sOut), std::abs(sa.alpha - sb.alpha)});
    for (int c = 0; c < 3; ++c)
        d = std::max(d, std::abs(sa.color[c] - sb.color[c]));
    return d;
}

/// The largest segmentDifference when both lists hold the same cells in the same order.
std::optional<double> matchedDifference(const std::vector<const ProbeRow*>& a,
                                        const std::vector<const ProbeRow*>& b) {
    if (a.size() != b.size())
        return std::nullopt;
    double worst = 0;
    for (size_t k = 0; k < a.size(); ++k) {
        if (a[k]->segment.cell != b[k]->segment.cell)
            return std::nullopt;
        worst = std::max(worst, segmentDifference(a[k]->segment, b[k]->segment));
    }
    return worst;
}

} // namespace

ProbeListComparison compareProbeLists(const PixelProbe& pa, const PixelProbe& pb,
                                      double tolerance) {
    ProbeListComparison c;
    std::vector<const ProbeRow*> a, b, alphaA, alphaB;
    for (const ProbeRow& r : pa.rows) {
        a.push_back(&r);
        if (r.segment.alpha > 0)
            alphaA.push_back(&r);
    }
    for (const ProbeRow& r : pb.rows) {
        b.push_back(&r);
        if (r.segment.alpha > 0)
            alphaB.push_back(&r);
    }
    c.maxDifference = matchedDifference(a, b);
    c.sameCells = c.maxDifference.has_value();
    c.identical = c.sameCells && *c.maxDifference <= tolerance;
    if (c.sameCells)
        return c;

    // Which segments have no counterpart of the same cell in the other list (counted, so a
    // cell met twice on one side and once on the other leaves one unmatched).
    auto unmatched = [](const std::vector<const ProbeRow*>& mine,
                        const std::vector<const ProbeRow*>& other) {
        std::map<int64_t, int> left;
        for (const ProbeRow* r : other)
            ++left[r->segment.cell];
        std::vector<ProbeListComparison::Unmatched> out;
        for (size_t k = 0; k < mine.size(); ++k) {
            int& n = left[mine[k]->segment.cell];
            if (n > 0)
                --n;
            else
                out.push_back({k, mine[k]->segment.cell, mine[k]->ijk, mine[k]->segment.alpha});
        }
        return out;
    };
    c.onlyA = unmatched(a, b);
    c.onlyB = unmatched(b, a);
    for (const auto* list : {&c.onlyA, &c.onlyB})
        for (const auto& u : *list)
            c.unmatchedHaveAlpha = c.unmatchedHaveAlpha || u.alpha > 0;
    for (size_t k = 0; k < std::max(a.size(), b.size()); ++k) {
        const int64_t ca = k < a.size() ? a[k]->segment.cell : -1;
        const int64_t cb = k < b.size() ? b[k]->segment.cell : -1;
        if (ca != cb) {
            c.firstDifference = k;
            c.firstCellA = ca;
            c.firstCellB = cb;
            break;
        }
    }
    c.maxDifferenceWithAlpha = matchedDifference(alphaA, alphaB);
    c.sameCellsWithAlpha = c.maxDifferenceWithAlpha.has_value();
    return c;
}

std::vector<float> probeCell(const AlgorithmRegistry& registry, const std::string& algorithm,
                             const Scene& scene, const Camera& camera, const RenderOptions& options,
                             int64_t cell) {
    const AlgorithmInfo& info = requireBuilt(registry, algorithm);
    StreamRequest sr;
    sr.probeCell = cell;
    sr.threshold = options.threshold;
    sr.stop = options.stop;
    SegmentStreams streams(camera.imageWidth(), camera.imageHeight(), sr,
                           info.basis == Basis::Ray || !options.backToFront);
    RenderOptions opt = options;
    opt.spp = 1;
    opt.segmentVisitor = streams.visitor();
    info.render(scene.volume(), camera, opt);
    streams.finish();
    return streams.probeImage();
}

} // namespace dvrx::crossval
