#include "crossval/probe.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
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
                            {"C", {r.colorAfter.r, r.colorAfter.g, r.colorAfter.b}}});
        }
        j["algorithms"].push_back({{"name", p.algorithm}, {"segments", segs}});
    }
    if (probes.size() == 2) {
        const auto& a = probes[0].rows;
        const auto& b = probes[1].rows;
        bool same = a.size() == b.size();
        double worst = 0;
        for (size_t k = 0; same && k < a.size(); ++k) {
            const Segment& sa = a[k].segment;
            const Segment& sb = b[k].segment;
            same = sa.cell == sb.cell;
            double d = std::max({std::abs(sa.tIn - sb.tIn), std::abs(sa.tOut - sb.tOut),
                                 std::abs(sa.sIn - sb.sIn), std::abs(sa.sOut - sb.sOut),
                                 std::abs(sa.alpha - sb.alpha)});
            for (int c = 0; c < 3; ++c)
                d = std::max(d, std::abs(sa.color[c] - sb.color[c]));
            worst = std::max(worst, d);
        }
        j["identical"] = same && worst <= tolerance;
        j["same_cells"] = same;
        j["max_difference"] = worst;
        j["tolerance"] = tolerance;
    }
    return j;
}

std::vector<float> probeCell(const AlgorithmRegistry& registry, const std::string& algorithm,
                             const Scene& scene, const Camera& camera, const RenderOptions& options,
                             int64_t cell) {
    const AlgorithmInfo& info = requireBuilt(registry, algorithm);
    StreamRequest sr;
    sr.probeCell = cell;
    sr.threshold = options.threshold;
    SegmentStreams streams(camera.imageWidth(), camera.imageHeight(), sr,
                           info.basis == Basis::Ray || !options.backToFront);
    RenderOptions opt = options;
    opt.segmentVisitor = streams.visitor();
    info.render(scene.volume(), camera, opt);
    streams.finish();
    return streams.probeImage();
}

} // namespace dvrx::crossval
