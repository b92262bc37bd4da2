#include "crossval/pair_metrics.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"

namespace dvrx::crossval {

void addPairLayers(LayeredImage& out, const LayeredImage& a, const LayeredImage& b,
                   const MetricSet& metrics) {
    DVRX_CHECK_EQ(a.width(), b.width());
    DVRX_CHECK_EQ(a.height(), b.height());
    const size_t n = a.pixelCount();
    auto put = [&](const std::string& name, const std::vector<float>& v) {
        out.addChannel(name) = v;
    };
    auto putDiff = [&](const std::string& name, const std::vector<float>& x,
                       const std::vector<float>& y) {
        std::vector<float>& d = out.addChannel(name);
        for (size_t i = 0; i < n; ++i)
            d[i] = float(double(x[i]) - double(y[i]));
    };
    for (const char* c : {"R", "G", "B", "A"}) {
        put(std::string("a.") + c, a.channel(c));
        put(std::string("b.") + c, b.channel(c));
    }
    for (const char* c : {"R", "G", "B", "A"})
        putDiff(std::string("diff.") + c, a.channel(c), b.channel(c));
    for (Metric m : metrics.list()) {
        const std::string name(metricName(m)), in = metricChannel(m);
        put(roleChannel("a", name), a.channel(in));
        put(roleChannel("b", name), b.channel(in));
        putDiff(roleChannel("diff", name), a.channel(in), b.channel(in));
    }
}

CellSimilarity cellSimilarity(const std::vector<CellWeight>& a, const std::vector<CellWeight>& b) {
    CellSimilarity s;
    if (a.empty() && b.empty())
        return s;
    // The union of cells with both weights (a cell appears at most once per ray).
    std::vector<std::pair<int64_t, std::pair<double, double>>> u;
    u.reserve(a.size() + b.size());
    for (const CellWeight& c : a)
        u.push_back({c.cell, {c.w, 0.0}});
    for (const CellWeight& c : b)
        u.push_back({c.cell, {0.0, c.w}});
    std::sort(u.begin(), u.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    std::vector<std::pair<double, double>> w;
    int64_t both = 0;
    for (size_t i = 0; i < u.size();) {
        size_t j = i;
        double wa = 0, wb = 0;
        bool inA = false, inB = false;
        for (; j < u.size() && u[j].first == u[i].first; ++j) {
            wa += u[j].second.first;
            wb += u[j].second.second;
            inA = inA || u[j].second.first > 0;
            inB = inB || u[j].second.second > 0;
        }
        both += (inA && inB) ? 1 : 0;
        w.push_back({wa, wb});
        i = j;
    }
    const double n = double(w.size());
    s.jaccard = double(both) / n;
    double ma = 0, mb = 0;
    for (const auto& [x, y] : w) {
        ma += x;
        mb += y;
    }
    ma /= n;
    mb /= n;
    double saa = 0, sbb = 0, sab = 0, md = 0;
    bool equal = true;
    for (const auto& [x, y] : w) {
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
        sab += (x - ma) * (y - mb);
        md += x - y;
        equal = equal && x == y;
    }
    md /= n;
    double sdd = 0;
    for (const auto& [x, y] : w)
        sdd += (x - y - md) * (x - y - md);
    s.std = std::sqrt(sdd / n);
    // Pearson where both sides vary; where one does not (a single cell, or constant weights)
    // the uncentred correlation (cosine), so that one shared cell correlates perfectly.
    if (equal) {
        s.corr = 1.0;
    } else if (saa > 0 && sbb > 0) {
        s.corr = std::clamp(sab / std::sqrt(saa * sbb), -1.0, 1.0);
    } else {
        double ab = 0, aa = 0, bb = 0;
        for (const auto& [x, y] : w) {
            ab += x * y;
            aa += x * x;
            bb += y * y;
        }
        s.corr = aa > 0 && bb > 0 ? std::clamp(ab / std::sqrt(aa * bb), -1.0, 1.0) : 0.0;
    }
    return s;
}

void addSimilarityLayers(LayeredImage& out, const SegmentStreams& a, const SegmentStreams& b) {
    std::vector<float>& jac = out.addChannel("sim.jaccard");
    std::vector<float>& corr = out.addChannel("sim.corr");
    std::vector<float>& sd = out.addChannel("sim.std");
    for (int y = 0; y < out.height(); ++y)
        for (int x = 0; x < out.width(); ++x) {
            const CellSimilarity s = cellSimilarity(a.contributions(x, y), b.contributions(x, y));
            const size_t i = size_t(y) * size_t(out.width()) + size_t(x);
            jac[i] = float(s.jaccard);
            corr[i] = float(s.corr);
            sd[i] = float(s.std);
        }
}

const char* disagreementName(Disagreement d) {
    switch (d) {
    case Disagreement::None:
        return "none";
    case Disagreement::Cell:
        return "cell";
    case Disagreement::Count:
        return "count";
    case Disagreement::Depth:
        return "depth";
    case Disagreement::Value:
        return "value";
    }
    return "?";
}

namespace {
double depthDelta(const Segment& a, const Segment& b) {
    return std::max(std::abs(a.tIn - b.tIn), std::abs(a.tOut - b.tOut));
}
double valueDelta(const Segment& a, const Segment& b) {
    double d = std::abs(a.alpha - b.alpha);
    for (int c = 0; c < 3; ++c)
        d = std::max(d, std::abs(a.color[c] - b.color[c]));
    return d;
}
} // namespace

PixelAgreement compareSegmentLists(const std::vector<Segment>& a, const std::vector<Segment>& b,
                                   double depthTolerance, double valueTolerance) {
    PixelAgreement r;
    auto isShort = [&](const Segment& s) { return s.tOut - s.tIn <= depthTolerance; };
    auto fail = [&](Disagreement why, size_t i, size_t j) {
        if (r.first != Disagreement::None)
            return;
        r.first = why;
        r.index = int(i);
        r.cellA = i < a.size() ? a[i].cell : -1;
        r.cellB = j < b.size() ? b[j].cell : -1;
    };
    size_t i = 0, j = 0;
    while (i < a.size() || j < b.size()) {
        if (i == a.size() || j == b.size()) {
            // Only segments shorter than the tolerance may be left over: a tie.
            if (i < a.size() && isShort(a[i])) {
                r.tie = true;
                ++i;
                continue;
            }
            if (j < b.size() && isShort(b[j])) {
                r.tie = true;
                ++j;
                continue;
            }
            r.cells = false;
            fail(Disagreement::Count, i, j);
            break;
        }
        const Segment& sa = a[i];
        const Segment& sb = b[j];
        const double dt = depthDelta(sa, sb);
        if (sa.cell == sb.cell) {
            r.depth = std::max(r.depth, dt);
            if (dt > depthTolerance)
                fail(Disagreement::Depth, i, j);
            else if (valueDelta(sa, sb) > valueTolerance)
                fail(Disagreement::Value, i, j);
            ++i;
            ++j;
            continue;
        }
        // Other ids: a tie when the values are the same, or when one side has a sliver the
        // other merged into a neighbour.
        if (dt <= depthTolerance && valueDelta(sa, sb) <= valueTolerance) {
            r.tie = true;
            r.depth = std::max(r.depth, dt);
            ++i;
            ++j;
            continue;
        }
        if (isShort(sa)) {
            r.tie = true;
            ++i;
            continue;
        }
        if (isShort(sb)) {
            r.tie = true;
            ++j;
            continue;
        }
        r.cells = false;
        fail(Disagreement::Cell, i, j);
        break;
    }
    return r;
}

AgreementSummary addAgreementLayers(LayeredImage& layers, const RayBasis& a, const RayBasis& b,
                                    double volumeDiagonal, const AgreementTolerances& tol) {
    DVRX_CHECK_EQ(a.width, b.width);
    DVRX_CHECK_EQ(a.height, b.height);
    AgreementSummary sum;
    sum.depthTolerance = tol.depthRelative * std::max(volumeDiagonal, 1e-300);
    const int w = a.width, h = a.height;
    std::vector<float>& cells = layers.addChannel("agree.cells");
    std::vector<float>& tie = layers.addChannel("agree.tie");
    std::vector<float>& depth = layers.addChannel("agree.depth");
    std::vector<float>& rgba = layers.addChannel("agree.rgba");
    const char* names[4] = {"R", "G", "B", "A"};
    const std::vector<float>* ca[4];
    const std::vector<float>* cb[4];
    for (int c = 0; c < 4; ++c) {
        ca[c] = &layers.channel(std::string("a.") + names[c]);
        cb[c] = &layers.channel(std::string("b.") + names[c]);
    }
    double worstScore = -1;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            const PixelAgreement p =
                compareSegmentLists(a.at(x, y), b.at(x, y), sum.depthTolerance, tol.rgba);
            double drgba = 0;
            for (int c = 0; c < 4; ++c)
                drgba = std::max(drgba, std::abs(double((*ca[c])[i]) - double((*cb[c])[i])));
            cells[i] = p.cells ? 1.0f : 0.0f;
            tie[i] = p.tie ? 1.0f : 0.0f;
            depth[i] = float(p.depth);
            rgba[i] = float(drgba);
            ++sum.pixels;
            sum.cellsAgree += p.cells ? 1 : 0;
            sum.ties += p.tie ? 1 : 0;
            sum.maxDepth = std::max(sum.maxDepth, p.depth);
            sum.maxRgba = std::max(sum.maxRgba, drgba);
            const bool failing = !p.cells || p.depth > sum.depthTolerance || drgba > tol.rgba;
            if (!failing)
                continue;
            ++sum.failing;
            // Worst: a broken cell sequence first, then the largest colour difference.
            const double score = (p.cells ? 0.0 : 10.0) + drgba +
                                 p.depth / std::max(sum.depthTolerance, 1e-300) * 1e-6;
            if (score > worstScore) {
                worstScore = score;
                sum.worstX = x;
                sum.worstY = y;
                sum.worst = p;
                if (sum.worst.first == Disagreement::None) {
                    // Colour alone differs: name the first segment whose values differ most.
                    const auto& la = a.at(x, y);
                    const auto& lb = b.at(x, y);
                    double best = -1;
                    for (size_t k = 0; k < std::min(la.size(), lb.size()); ++k) {
                        const double d = valueDelta(la[k], lb[k]);
                        if (d > best) {
                            best = d;
                            sum.worst.index = int(k);
                            sum.worst.cellA = la[k].cell;
                            sum.worst.cellB = lb[k].cell;
                        }
                    }
                    sum.worst.first = Disagreement::Value;
                }
            }
        }
    return sum;
}

FootprintAgreement compareFootprints(const Footprints& a, const Footprints& b,
                                     double depthTolerance, double valueTolerance) {
    FootprintAgreement r;
    double worst = -1;
    auto score = [&](int64_t cell, const std::vector<FootprintEntry>* fa,
                     const std::vector<FootprintEntry>* fb) {
        ++r.cells;
        double bad = 0;
        if (!fa || !fb || fa->size() != fb->size()) {
            bad = 1e9 + double(std::max(fa ? fa->size() : 0, fb ? fb->size() : 0));
        } else {
            for (size_t k = 0; k < fa->size(); ++k) {
                const FootprintEntry& ea = (*fa)[k];
                const FootprintEntry& eb = (*fb)[k];
                if (ea.x != eb.x || ea.y != eb.y) {
                    bad = 1e9;
                    break;
                }
                const double dt = depthDelta(ea.segment, eb.segment);
                const double dv = valueDelta(ea.segment, eb.segment);
                if (dt > depthTolerance || dv > valueTolerance)
                    bad = std::max(bad, dt / depthTolerance + dv / valueTolerance);
            }
        }
        if (bad == 0)
            ++r.cellsAgree;
        else if (bad > worst) {
            worst = bad;
            r.worstCell = cell;
        }
    };
    for (const auto& [cell, fa] : a.cells) {
        const auto it = b.cells.find(cell);
        score(cell, &fa, it == b.cells.end() ? nullptr : &it->second);
    }
    for (const auto& [cell, fb] : b.cells)
        if (!a.cells.count(cell))
            score(cell, nullptr, &fb);
    return r;
}

} // namespace dvrx::crossval
