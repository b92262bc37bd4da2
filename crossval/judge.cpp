#include "crossval/judge.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/parallel.h"
#include "core/ray_box.h"
#include "core/render_harness.h"
#include "core/segment.h"
#include "crossval/image_metrics.h"
#include "io/outside_image.h"

namespace dvrx::crossval {
namespace {

using Planes = std::array<std::vector<float>, 4>;
constexpr const char* kRgba[4] = {"R", "G", "B", "A"};

/// A fit is kept when it takes the residual below this share of what it was (docs/judge.md).
constexpr double kAcceptRatio = 0.8;
/// ... and by at least this much in absolute terms (float32 noise of a render is ~1e-7).
constexpr double kAcceptAbsolute = 1e-6;

std::string fmtNum(double v, const char* f = "%.4g") {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

double luminance(double r, double g, double b) {
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}

/// What one candidate image of the reference is rendered with.
struct Model {
    glm::dvec2 shift{0.0};
    double k = 1.0;             ///< σ / k
    std::optional<double> step; ///< a Riemann sum at this step instead of the reference
};

TransferFunction scaledSigma(const TransferFunction& tf, double factor) {
    std::vector<TfPoint> pts = tf.points();
    for (TfPoint& p : pts)
        p.sigma *= factor;
    return TransferFunction::fromSigma(std::move(pts));
}

Planes planesOf(const LayeredImage& img, const std::string& prefix = "") {
    Planes p;
    for (int c = 0; c < 4; ++c)
        p[size_t(c)] = img.channel(prefix + kRgba[c]);
    return p;
}

/// Renders the reference (or the Riemann model) for a candidate set of conventions.
class ModelRenderer {
public:
    ModelRenderer(const AlgorithmInfo& info, const Scene& scene, const JudgeRequest& request)
        : m_info(info), m_scene(scene), m_request(request), m_camera(scene.makeCamera()) {}

    Planes render(const Model& m) {
        if (m_request.options.cancel && m_request.options.cancel->cancelled())
            throw Cancelled();
        ++m_renders;
        const TransferFunction tf = m.k == 1.0 ? m_scene.tf : scaledSigma(m_scene.tf, 1.0 / m.k);
        const Volume vol{m_scene.grid, tf};
        const Camera cam = m_camera.withPixelOffset(m.shift.x, m.shift.y);
        if (m.step)
            return riemannSum(vol, cam, *m.step, m_request.options.threads);
        RenderOptions o = m_request.options;
        o.metrics = MetricSet::none();
        o.progress = nullptr;
        o.segmentVisitor = {};
        return planesOf(m_info.render(vol, cam, o).image);
    }
    int renders() const { return m_renders; }
    const Camera& camera() const { return m_camera; }
    const Scene& scene() const { return m_scene; }

private:
    const AlgorithmInfo& m_info;
    const Scene& m_scene;
    const JudgeRequest& m_request;
    Camera m_camera;
    int m_renders = 0;
};

// ---------------------------------------------------------------- the test's decodings

Planes flipRows(const Planes& p, int w, int h) {
    Planes out = p;
    for (int c = 0; c < 4; ++c)
        for (int y = 0; y < h; ++y)
            std::copy_n(p[size_t(c)].begin() + ptrdiff_t(size_t(h - 1 - y) * size_t(w)), w,
                        out[size_t(c)].begin() + ptrdiff_t(size_t(y) * size_t(w)));
    return out;
}

double decodeValue(double t, const std::string& encoding, double gamma) {
    if (encoding == "srgb")
        return srgbToLinear(t);
    if (encoding == "gamma")
        return t > 0 ? std::pow(t, gamma) : 0.0;
    return t;
}

/// The test image read with the colour conventions of `c` (flip, encoding, straight alpha).
Planes decodeTest(const Planes& raw, int w, int h, const Conventions& c) {
    Planes p = c.flipY ? flipRows(raw, w, h) : raw;
    if (c.encoding != "linear")
        for (int ch = 0; ch < 3; ++ch)
            for (float& v : p[size_t(ch)])
                v = float(decodeValue(v, c.encoding, c.gamma));
    if (c.straightAlpha)
        for (int ch = 0; ch < 3; ++ch)
            for (size_t i = 0; i < p[3].size(); ++i)
                p[size_t(ch)][i] *= p[3][i];
    return p;
}

// ---------------------------------------------------------------- residuals

/// RMS over the compared channels (RGBA, or RGB for a composited test) of a − b.
double rmsOf(const Planes& a, const Planes& b, int channels) {
    double s = 0;
    size_t n = 0;
    for (int c = 0; c < channels; ++c)
        for (size_t i = 0; i < a[size_t(c)].size(); ++i) {
            const double d = double(a[size_t(c)][i]) - double(b[size_t(c)][i]);
            s += d * d;
            ++n;
        }
    return n ? std::sqrt(s / double(n)) : 0.0;
}

/// The channel the geometric fits use: A, or the luminance of a composited test.
std::vector<double> signalOf(const Planes& p, bool hasAlpha) {
    std::vector<double> s(p[3].size());
    for (size_t i = 0; i < s.size(); ++i)
        s[i] = hasAlpha ? double(p[3][i]) : luminance(p[0][i], p[1][i], p[2][i]);
    return s;
}

double rmsSignal(const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i)
        s += (a[i] - b[i]) * (a[i] - b[i]);
    return a.empty() ? 0.0 : std::sqrt(s / double(a.size()));
}

double median(std::vector<double> v) {
    if (v.empty())
        return std::numeric_limits<double>::quiet_NaN();
    const size_t m = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + ptrdiff_t(m), v.end());
    const double hi = v[m];
    if (v.size() % 2)
        return hi;
    return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + ptrdiff_t(m)));
}

/// The unit distance factor k for which the model's optical depth τ = −ln(1 − A) matches the
/// test's: τ is linear in σ for every model here, so σ/k scales τ by exactly 1/k and the median
/// of τ_model/τ_test over pixels of moderate opacity is k. NaN when too few such pixels.
double tauRatio(const std::vector<double>& model, const std::vector<double>& test) {
    std::vector<double> r;
    for (size_t i = 0; i < model.size(); ++i) {
        const double am = model[i], at = test[i];
        if (am > 0.02 && am < 0.98 && at > 0.02 && at < 0.98)
            r.push_back(std::log1p(-am) / std::log1p(-at));
    }
    return r.size() >= 8 ? median(std::move(r)) : std::numeric_limits<double>::quiet_NaN();
}

/// One ray's left Riemann sum at `step` from the volume's entry (riemannSum's model).
Rgba riemannRay(const Volume& volume, const Ray& ray, double step) {
    const Grid& g = volume.grid;
    const glm::dvec3 upper = g.boundsUpper() - g.origin();
    const glm::dvec3 o = ray.origin - g.origin();
    Rgba acc;
    double t0 = 0, t1 = 0;
    if (!clipRayToBox(o, ray.dir, upper, t0, t1))
        return acc;
    for (int64_t k = 0;; ++k) {
        const double ts = t0 + double(k) * step;
        if (!(ts < t1))
            break;
        const double len = std::min(step, t1 - ts);
        const glm::dvec3 p = glm::clamp(o + ts * ray.dir, glm::dvec3(0.0), upper);
        const TfSample s = volume.tf(g.sampleRelative(p));
        const double a = -std::expm1(-s.sigma * len);
        compositeFrontToBack(acc, a, glm::dvec3(s.r, s.g, s.b) * a);
        if (acc.alpha >= 1.0 - kOpaqueEpsilon)
            break;
    }
    return acc;
}

/// Golden-section minimisation of f on [lo, hi].
template <class F> double goldenMin(F&& f, double lo, double hi, int iterations) {
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = lo, b = hi;
    double c = b - g * (b - a), d = a + g * (b - a);
    double fc = f(c), fd = f(d);
    for (int i = 0; i < iterations; ++i) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    return fc < fd ? c : d;
}

// ---------------------------------------------------------------- the fit

class Fitter {
public:
    Fitter(ModelRenderer& renderer, const JudgedImage& test, const Planes& base,
           const JudgeRequest& request, double cell, const std::vector<float>& chord, int w, int h)
        : m_renderer(renderer), m_test(test), m_request(request), m_cell(cell), m_chord(chord),
          m_longestChord(*std::max_element(chord.begin(), chord.end())), m_w(w), m_h(h),
          m_channels(test.hasAlpha ? 4 : 3) {
        m_model = comparable(base);
    }

    void log(const std::string& line) const {
        if (m_request.log)
            m_request.log(line);
    }

    /// The candidate reference as the test is compared with it (composited when the test is).
    Planes comparable(Planes p) const {
        if (m_test.hasAlpha)
            return p;
        for (size_t i = 0; i < p[3].size(); ++i) {
            const double t = 1.0 - p[3][i];
            for (int c = 0; c < 3; ++c)
                p[size_t(c)][i] = float(p[size_t(c)][i] + t * m_request.background[size_t(c)]);
            p[3][i] = 1.0f;
        }
        return p;
    }

    Planes renderModel(const Model& m) { return comparable(m_renderer.render(m)); }

    std::vector<double> testSignal() const {
        return signalOf(decodeTest(m_test.rgba, m_w, m_h, m_conv), m_test.hasAlpha);
    }

    void record(const std::string& name, const std::string& value, double before, double after,
                bool accepted, int renders) {
        m_steps.push_back({name, value, before, after, accepted, renders});
        log("  " + name + " = " + value + ": RMS " + fmtNum(before) + " -> " + fmtNum(after) +
            (accepted ? " (kept)" : " (not kept)"));
    }

    static bool better(double before, double after) {
        return after < kAcceptRatio * before && before - after > kAcceptAbsolute;
    }

    void fitFlip() {
        const std::vector<double> ref = signalOf(m_model, m_test.hasAlpha);
        const double direct = rmsSignal(testSignal(), ref);
        Conventions flipped = m_conv;
        flipped.flipY = true;
        const double fl =
            rmsSignal(signalOf(decodeTest(m_test.rgba, m_w, m_h, flipped), m_test.hasAlpha), ref);
        const bool keep = better(direct, fl);
        record("flip_y", keep ? "true" : "false", direct, keep ? fl : direct, keep, 0);
        if (keep)
            m_conv.flipY = true;
    }

    /// k from the optical depths of the model at k = 1 (exact: τ ∝ 1/k), then one render at k.
    void fitUnitDistance(bool refine) {
        // A refinement only moves a factor that was kept: it needs no 0.8 rule then.
        if (!m_test.hasAlpha || (refine && m_current.k == 1.0))
            return;
        Model at1 = m_current;
        at1.k = 1.0;
        const Planes one = at1.k == m_current.k ? m_model : renderModel(at1);
        const double k = tauRatio(signalOf(one, true), testSignal());
        const double before = rmsSignal(testSignal(), signalOf(m_model, true));
        if (!std::isfinite(k) || std::abs(k - m_current.k) < 1e-4 * k) {
            if (!refine)
                record("unit_distance_factor", fmtNum(m_current.k), before, before, false, 1);
            return;
        }
        Model cand = m_current;
        cand.k = k;
        const Planes img = renderModel(cand);
        const double after = rmsSignal(testSignal(), signalOf(img, true));
        const bool keep = refine ? after < before : better(before, after);
        if (!refine || keep)
            record(refine ? "unit_distance_factor (refined)" : "unit_distance_factor", fmtNum(k),
                   before, keep ? after : before, keep, 2);
        if (keep) {
            m_current = cand;
            m_model = img;
        }
    }

    /// Gauss–Newton (Lucas–Kanade) on the signal: test − model ≈ dx·∂x model + dy·∂y model,
    /// re-rendering the model at each new shift.
    void fitShift(bool refine) {
        if (refine && m_current.shift == glm::dvec2(0.0))
            return;
        const std::vector<double> t = testSignal();
        const double before = rmsSignal(t, signalOf(m_model, m_test.hasAlpha));
        Model cand = m_current;
        Planes img = m_model;
        double rmsNow = before;
        int renders = 0;
        for (int it = 0; it < 8; ++it) {
            const std::vector<double> s = signalOf(img, m_test.hasAlpha);
            double sxx = 0, sxy = 0, syy = 0, bx = 0, by = 0;
            for (int y = 0; y < m_h; ++y)
                for (int x = 0; x < m_w; ++x) {
                    auto at = [&](int xx, int yy) {
                        xx = std::clamp(xx, 0, m_w - 1);
                        yy = std::clamp(yy, 0, m_h - 1);
                        return s[size_t(yy) * size_t(m_w) + size_t(xx)];
                    };
                    const double gx = 0.5 * (at(x + 1, y) - at(x - 1, y));
                    const double gy = 0.5 * (at(x, y + 1) - at(x, y - 1));
                    const double e = t[size_t(y) * size_t(m_w) + size_t(x)] - at(x, y);
                    sxx += gx * gx;
                    sxy += gx * gy;
                    syy += gy * gy;
                    bx += gx * e;
                    by += gy * e;
                }
            const double det = sxx * syy - sxy * sxy;
            if (!(det > 1e-12 * (sxx + syy) * (sxx + syy)) || det == 0)
                break;
            glm::dvec2 d((syy * bx - sxy * by) / det, (sxx * by - sxy * bx) / det);
            const double len = glm::length(d);
            if (len > 1.0)
                d /= len; // at most a pixel per step
            Model next = cand;
            next.shift += d;
            const Planes nimg = renderModel(next);
            ++renders;
            const double r = rmsSignal(t, signalOf(nimg, m_test.hasAlpha));
            if (!(r < rmsNow))
                break;
            cand = next;
            img = nimg;
            rmsNow = r;
            if (len < 1e-4)
                break;
        }
        const bool keep = refine ? rmsNow < before : better(before, rmsNow);
        const std::string v =
            "[" + fmtNum(cand.shift.x, "%+.4f") + ", " + fmtNum(cand.shift.y, "%+.4f") + "]";
        if (!refine || keep)
            record(refine ? "shift_px (refined)" : "shift_px", v, before, keep ? rmsNow : before,
                   keep, renders);
        if (keep) {
            m_current = cand;
            m_model = img;
        }
    }

    /// J(h) of the step fit on a few pixels: Σ (test − Riemann sum at h)² of the signal, with the
    /// current shift and k, ray by ray (riemannRay), so a scan of thousands of h stays cheap.
    struct StepProbe {
        std::vector<Ray> rays;
        std::vector<double> target;
        double longest = 0; ///< the longest chord among them (world units)
    };

    StepProbe stepProbe(const std::vector<double>& t) const {
        const std::vector<double> s0 = signalOf(m_model, m_test.hasAlpha);
        // The pixels where the sum's error shows: the 32 largest residuals, and 16 spread over
        // the pixels the volume covers (they keep the other ripples in view).
        std::vector<size_t> covered;
        for (size_t i = 0; i < t.size(); ++i)
            if (m_chord[i] > 0 && (std::abs(t[i]) > 1e-4 || std::abs(s0[i]) > 1e-4))
                covered.push_back(i);
        StepProbe probe;
        if (covered.size() < 8)
            return probe;
        std::vector<size_t> byResidual = covered;
        const size_t top = std::min<size_t>(32, byResidual.size());
        std::partial_sort(
            byResidual.begin(), byResidual.begin() + ptrdiff_t(top), byResidual.end(),
            [&](size_t a, size_t b) { return std::abs(t[a] - s0[a]) > std::abs(t[b] - s0[b]); });
        std::vector<size_t> chosen(byResidual.begin(), byResidual.begin() + ptrdiff_t(top));
        for (size_t j = 0; j < 16; ++j)
            chosen.push_back(covered[j * covered.size() / 16]);
        std::sort(chosen.begin(), chosen.end());
        chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
        const Camera cam =
            m_renderer.camera().withPixelOffset(m_current.shift.x, m_current.shift.y);
        for (size_t i : chosen) {
            probe.rays.push_back(cam.pixelRay(int(i % size_t(m_w)), int(i / size_t(m_w))));
            probe.target.push_back(t[i]);
            probe.longest = std::max(probe.longest, double(m_chord[i]));
        }
        return probe;
    }

    /// J at step h. With alpha, k is refitted at h as the whole-image evaluation does: the
    /// median τ ratio, and A at k is 1 − (1 − A₁)^(1/k) exactly (τ ∝ 1/k).
    double probeResidual(const StepProbe& probe, const Volume& vol, double h) const {
        std::vector<double> v(probe.rays.size());
        for (size_t i = 0; i < probe.rays.size(); ++i) {
            const Rgba a = riemannRay(vol, probe.rays[i], h);
            const double rest = 1.0 - a.alpha;
            const auto& bg = m_request.background;
            v[i] = m_test.hasAlpha ? a.alpha
                                   : luminance(a.color.r + rest * bg[0], a.color.g + rest * bg[1],
                                               a.color.b + rest * bg[2]);
        }
        if (m_test.hasAlpha) {
            const double k = tauRatio(v, probe.target);
            if (std::isfinite(k) && k > 0)
                for (double& x : v)
                    x = 1.0 - std::pow(1.0 - x, 1.0 / k);
        }
        double j = 0;
        for (size_t i = 0; i < v.size(); ++i)
            j += (probe.target[i] - v[i]) * (probe.target[i] - v[i]);
        return j;
    }

    /// A left Riemann sum at step h instead of the exact integral. The residual is a narrow
    /// valley in h with ripples beside it: the samples t_entry + k·h of a ray D long move by
    /// D·Δh/h when h does, so the valley is about h/D wide in log h. So: a scan of log h at a
    /// spacing of 0.15·h/D on a few pixels (StepProbe), its deepest minima and an estimate from
    /// two sums at small steps checked on the whole image (k refitted at each h: τ ∝ 1/k
    /// exactly), then golden section about the best.
    void fitStep() {
        const std::vector<double> t = testSignal();
        const double before = rmsSignal(t, signalOf(m_model, m_test.hasAlpha));
        if (before < 1e-6) {
            record("sample_step", "null", before, before, false, 0);
            return;
        }
        int renders = 0;
        auto evaluate = [&](double h, Model& out, Planes& img) {
            Model m = m_current;
            m.step = h;
            m.k = 1.0;
            Planes one = renderModel(m);
            ++renders;
            const double k = m_test.hasAlpha ? tauRatio(signalOf(one, true), t) : 1.0;
            if (std::isfinite(k) && std::abs(k - 1.0) > 1e-4) {
                m.k = k;
                one = renderModel(m);
                ++renders;
            }
            out = m;
            img = std::move(one);
            return rmsSignal(t, signalOf(img, m_test.hasAlpha));
        };
        std::vector<double> hs;
        // An estimate from two sums at small steps, for small steps: the sum's error
        // against the exact integral is a·h + b·h² + … per pixel, so sums at h1 and h2 give a and
        // b per pixel, and h is where Σ (test − exact − a·h − b·h²)² is least.
        double est = 0;
        {
            const double h1 = 0.25 * m_cell, h2 = 0.5 * m_cell;
            Model m = m_current;
            m.step = h1;
            const std::vector<double> s1 = signalOf(renderModel(m), m_test.hasAlpha);
            m.step = h2;
            const std::vector<double> s2 = signalOf(renderModel(m), m_test.hasAlpha);
            renders += 2;
            const std::vector<double> s0 = signalOf(m_model, m_test.hasAlpha);
            std::vector<double> ca(t.size()), cb(t.size());
            const double det = h1 * h2 * h2 - h2 * h1 * h1;
            for (size_t i = 0; i < t.size(); ++i) {
                const double d1 = s1[i] - s0[i], d2 = s2[i] - s0[i];
                ca[i] = (d1 * h2 * h2 - d2 * h1 * h1) / det;
                cb[i] = (h1 * d2 - h2 * d1) / det;
            }
            double bestJ = std::numeric_limits<double>::infinity();
            for (int k = 0; k <= 400; ++k) {
                const double h = m_cell * 0.05 * std::pow(120.0, k / 400.0);
                double jh = 0;
                for (size_t i = 0; i < t.size(); ++i) {
                    const double r = t[i] - s0[i] - ca[i] * h - cb[i] * h * h;
                    jh += r * r;
                }
                if (jh < bestJ) {
                    bestJ = jh;
                    est = h;
                }
            }
            log("  sample step, estimate from two small steps: h = " + fmtNum(est / m_cell) +
                " cells");
        }
        hs.push_back(est);
        // The scan on a few pixels, from 0.2 cells to 4.5. Its cost grows as 1/h², and below
        // 0.2 cells the sum differs from the exact integral by little more than float noise on
        // smooth data: there the two-step estimate is the candidate.
        const StepProbe probe = stepProbe(t);
        double spacing = 0.01; // of log h about the best candidate, for the golden section
        if (!probe.rays.empty()) {
            // k = 1: with alpha, probeResidual refits k at each h; without, k is 1 throughout.
            const Volume vol = m_renderer.scene().volume();
            const double D = std::max(probe.longest, m_cell);
            std::vector<double> grid;
            for (double h = 0.2 * m_cell; h < 4.5 * m_cell; h *= std::exp(0.15 * h / D))
                grid.push_back(h);
            std::vector<double> j(grid.size());
            parallelFor(int64_t(grid.size()), m_request.options.threads, [&](int64_t n) {
                j[size_t(n)] = probeResidual(probe, vol, grid[size_t(n)]);
            });
            std::vector<size_t> minima;
            for (size_t n = 0; n < grid.size(); ++n)
                if ((n == 0 || j[n] <= j[n - 1]) && (n + 1 == grid.size() || j[n] <= j[n + 1]))
                    minima.push_back(n);
            const size_t keep = std::min<size_t>(4, minima.size());
            std::partial_sort(minima.begin(), minima.begin() + ptrdiff_t(keep), minima.end(),
                              [&](size_t a, size_t b) { return j[a] < j[b]; });
            for (size_t q = 0; q < keep; ++q)
                hs.push_back(grid[minima[q]]);
            if (keep)
                log("  sample step scan on " + std::to_string(probe.rays.size()) + " pixels (" +
                    std::to_string(grid.size()) + " steps): deepest minimum at h = " +
                    fmtNum(grid[minima[0]] / m_cell) + " cells");
        }
        Model bestModel;
        Planes bestImg;
        double best = std::numeric_limits<double>::infinity(), centre = hs.front();
        for (double h : hs) {
            Model m;
            Planes img;
            const double v = evaluate(h, m, img);
            if (v < best) {
                best = v;
                centre = h;
                bestModel = m;
                bestImg = std::move(img);
            }
        }
        log("  sample step candidates: best h = " + fmtNum(centre / m_cell) + " cells, RMS " +
            fmtNum(best));
        // Golden section within a scan spacing (at the whole image's longest ray) either side.
        spacing = std::clamp(0.15 * centre / std::max(m_longestChord, centre), 1e-4, 0.05);
        goldenMin(
            [&](double x) {
                Model m;
                Planes img;
                const double v = evaluate(std::exp(x), m, img);
                if (v < best) {
                    best = v;
                    bestModel = m;
                    bestImg = std::move(img);
                }
                return v;
            },
            std::log(centre) - 1.5 * spacing, std::log(centre) + 1.5 * spacing, 12);
        const bool keep = better(before, best);
        record("sample_step", keep ? fmtNum(*bestModel.step) : "null", before, keep ? best : before,
               keep, renders);
        if (keep) {
            m_current = bestModel;
            m_model = std::move(bestImg);
        }
    }

    /// Straight vs premultiplied alpha and the encoding (linear, sRGB, a fitted power), on the
    /// colour channels against the model fitted so far.
    void fitColour() {
        auto rmsWith = [&](const Conventions& c) {
            return rmsOf(decodeTest(m_test.rgba, m_w, m_h, c), m_model, 3);
        };
        const double before = rmsWith(m_conv);
        Conventions best = m_conv;
        double bestRms = before;
        for (bool straight : {false, true}) {
            if (straight && !m_test.hasAlpha)
                continue;
            Conventions c = m_conv;
            c.straightAlpha = straight;
            for (const char* enc : {"linear", "srgb"}) {
                c.encoding = enc;
                c.gamma = std::string(enc) == "srgb" ? 2.2 : 1.0;
                const double v = rmsWith(c);
                if (v < bestRms * (1.0 - 1e-9)) {
                    bestRms = v;
                    best = c;
                }
            }
            c.encoding = "gamma";
            const double lg = goldenMin(
                [&](double x) {
                    c.gamma = std::exp(x);
                    return rmsWith(c);
                },
                std::log(0.25), std::log(4.0), 40);
            c.gamma = std::exp(lg);
            const double v = rmsWith(c);
            // A power is named only where it fits clearly better than linear or sRGB.
            if (std::abs(c.gamma - 1.0) > 0.01 && v < kAcceptRatio * bestRms) {
                bestRms = v;
                best = c;
            }
        }
        const bool alphaChanged = best.straightAlpha != m_conv.straightAlpha;
        const bool encChanged = best.encoding != m_conv.encoding;
        const bool keep = (alphaChanged || encChanged) && better(before, bestRms);
        record("straight_alpha", best.straightAlpha && keep ? "true" : "false", before,
               keep ? bestRms : before, keep && alphaChanged, 0);
        record("encoding",
               keep ? best.encoding + (best.encoding == "gamma" ? " " + fmtNum(best.gamma) : "")
                    : m_conv.encoding,
               before, keep ? bestRms : before, keep && encChanged, 0);
        if (keep)
            m_conv = best;
    }

    void run(bool fit) {
        if (fit) {
            log("judge: fitting the conventions (flip, unit distance, shift, step, colour)");
            fitFlip();
            fitUnitDistance(false);
            fitShift(false);
            fitUnitDistance(true);
            fitStep();
            if (m_current.step) {
                fitShift(true);
                fitUnitDistance(true);
            }
            fitColour();
        }
        m_conv.shiftPx = m_current.shift;
        m_conv.unitDistanceFactor = m_current.k;
        m_conv.sampleStep = m_current.step;
        m_residual = rmsOf(decodeTest(m_test.rgba, m_w, m_h, m_conv), m_model, m_channels);
    }

    Conventions conventions() const { return m_conv; }
    const Planes& model() const { return m_model; }
    std::vector<FitStep> steps() const { return m_steps; }
    double residual() const { return m_residual; }

private:
    ModelRenderer& m_renderer;
    const JudgedImage& m_test;
    const JudgeRequest& m_request;
    double m_cell;
    const std::vector<float>& m_chord; ///< per pixel, world units
    double m_longestChord;
    int m_w, m_h, m_channels;
    Model m_current;
    Conventions m_conv;
    Planes m_model;
    std::vector<FitStep> m_steps;
    double m_residual = 0;
};

// ---------------------------------------------------------------- the data-level layers

struct DataLayers {
    std::vector<float> chord, grazing, tfSteep, silhouette;
};

/// chord length (closed form), grazing rays and TF steepness (from the reference's segments,
/// gathered by `collect`), silhouette pixels (from chord and A).
DataLayers dataLayers(const Scene& scene, const Camera& camera, const std::vector<float>& alpha,
                      std::vector<float> grazing, std::vector<float> steep) {
    const int w = camera.imageWidth(), h = camera.imageHeight();
    DataLayers d;
    d.chord.assign(size_t(w) * size_t(h), 0.0f);
    const glm::dvec3 upper = scene.grid.boundsUpper() - scene.grid.origin();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Ray r = camera.pixelRay(x, y);
            double t0 = 0, t1 = 0;
            if (clipRayToBox(r.origin - scene.grid.origin(), r.dir, upper, t0, t1))
                d.chord[size_t(y) * size_t(w) + size_t(x)] = float(t1 - t0);
        }
    // Silhouette: a pixel whose ray meets the volume next to one that misses it, or whose A
    // differs from a 4-neighbour's by 0.05 or more (docs/judge.md). 0 miss, 1 interior, 2 edge.
    d.silhouette.assign(d.chord.size(), 0.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            if (!(d.chord[i] > 0) && !(alpha[i] > 0))
                continue;
            bool edge = false;
            for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
                const int xx = x + dx, yy = y + dy;
                if (xx < 0 || yy < 0 || xx >= w || yy >= h)
                    continue;
                const size_t j = size_t(yy) * size_t(w) + size_t(xx);
                if (!(d.chord[j] > 0) || std::abs(alpha[i] - alpha[j]) >= 0.05f)
                    edge = true;
            }
            d.silhouette[i] = edge ? 2.0f : 1.0f;
        }
    d.grazing = std::move(grazing);
    d.tfSteep = std::move(steep);
    return d;
}

// ---------------------------------------------------------------- explanation

Explanation categorical(const std::string& layer, const std::string& description,
                        const std::vector<float>& values, const std::vector<double>& e2,
                        const std::vector<std::pair<float, std::string>>& categories) {
    Explanation ex{layer, description, {}};
    double total = 0;
    for (double v : e2)
        total += v;
    for (const auto& [value, label] : categories) {
        ExplanationBin b;
        b.label = label;
        b.lo = b.hi = value;
        double s = 0;
        for (size_t i = 0; i < values.size(); ++i)
            if (values[i] == value) {
                ++b.pixels;
                s += e2[i];
            }
        b.rms = b.pixels ? std::sqrt(s / double(b.pixels)) : 0.0;
        b.errorShare = total > 0 ? s / total : 0.0;
        b.pixelShare = double(b.pixels) / double(values.size());
        ex.bins.push_back(b);
    }
    return ex;
}

/// Quantile bins (up to 5) of a continuous layer over the pixels whose ray meets the volume.
Explanation continuous(const std::string& layer, const std::string& description,
                       const std::vector<float>& values, const std::vector<float>& hit,
                       const std::vector<double>& e2) {
    Explanation ex{layer, description, {}};
    double total = 0;
    for (double v : e2)
        total += v;
    std::vector<float> sorted;
    for (size_t i = 0; i < values.size(); ++i)
        if (hit[i] > 0)
            sorted.push_back(values[i]);
    if (sorted.empty())
        return ex;
    std::sort(sorted.begin(), sorted.end());
    std::vector<float> edges{sorted.front()};
    for (int q = 1; q < 5; ++q) {
        const float v = sorted[sorted.size() * size_t(q) / 5];
        if (v > edges.back())
            edges.push_back(v);
    }
    edges.push_back(std::nextafter(sorted.back(), std::numeric_limits<float>::infinity()));
    for (size_t b = 0; b + 1 < edges.size(); ++b) {
        ExplanationBin bin;
        bin.lo = edges[b];
        bin.hi = edges[b + 1];
        const bool last = b + 2 == edges.size();
        bin.label = fmtNum(bin.lo) + " - " + fmtNum(last ? sorted.back() : bin.hi);
        double s = 0;
        for (size_t i = 0; i < values.size(); ++i)
            if (hit[i] > 0 && values[i] >= edges[b] && values[i] < edges[b + 1]) {
                ++bin.pixels;
                s += e2[i];
            }
        bin.rms = bin.pixels ? std::sqrt(s / double(bin.pixels)) : 0.0;
        bin.errorShare = total > 0 ? s / total : 0.0;
        bin.pixelShare = double(bin.pixels) / double(values.size());
        ex.bins.push_back(bin);
    }
    return ex;
}

/// "residual concentrated at …" when one bin holds ≥ 40 % of the squared residual on at most
/// half as large a share of the pixels; the strongest such bin.
std::string concentration(const std::vector<Explanation>& ex) {
    const ExplanationBin* best = nullptr;
    const Explanation* bestLayer = nullptr;
    double bestScore = 0;
    for (const Explanation& e : ex)
        for (const ExplanationBin& b : e.bins) {
            if (b.pixels == 0 || b.errorShare < 0.4 || b.errorShare < 2.0 * b.pixelShare)
                continue;
            const double score = b.errorShare * std::log(b.errorShare / b.pixelShare);
            if (score > bestScore) {
                bestScore = score;
                best = &b;
                bestLayer = &e;
            }
        }
    if (!best)
        return "";
    std::string what;
    if (bestLayer->layer == "ref.silhouette")
        what = best->label == "silhouette" ? "silhouette pixels" : best->label + " pixels";
    else if (bestLayer->layer == "ref.grazing")
        what = best->label == "grazing" ? "grazing rays (through a cell edge or vertex)"
                                        : "rays that graze no edge";
    else
        what = "pixels with " + bestLayer->layer + " in " + best->label;
    return "residual concentrated at " + what + " (" + fmtNum(100 * best->errorShare, "%.0f") +
           "% of the squared error on " + fmtNum(100 * best->pixelShare, "%.0f") +
           "% of the pixels)";
}

/// The verdict's first clause: what the fitted conventions say. `explainedShare`: the share of
/// the squared error before the fit that the fit removed; below 99 % the conventions are only
/// the closest explanation, and the sentence says so with the share.
std::string describeConventions(const Conventions& c, double cell, const std::string& ref,
                                double explainedShare) {
    std::vector<std::string> parts;
    if (c.flipY)
        parts.push_back("rows flipped (y = 0 at the bottom)");
    if (glm::length(c.shiftPx) > 0)
        parts.push_back("pixel grid shifted by (" + fmtNum(c.shiftPx.x, "%+.3f") + ", " +
                        fmtNum(c.shiftPx.y, "%+.3f") + ") px");
    if (c.straightAlpha)
        parts.push_back("straight (not premultiplied) alpha");
    if (c.encoding == "srgb")
        parts.push_back("sRGB-encoded colour");
    else if (c.encoding == "gamma")
        parts.push_back("colour encoded with gamma " + fmtNum(c.gamma, "%.3f"));
    if (c.unitDistanceFactor != 1.0)
        parts.push_back("opacity unit distance " + fmtNum(c.unitDistanceFactor, "%.4g") +
                        "x the scene's");
    if (parts.empty() && !c.sampleStep)
        return "no fitted convention explains the difference from " + ref;
    std::string s = explainedShare >= 0.99
                        ? std::string("consistent with ")
                        : "partly explained (" + fmtNum(100 * explainedShare, "%.0f") +
                              "% of the squared error) by ";
    if (c.sampleStep)
        s += "a sampling ray caster (left Riemann sum) at h = " +
             fmtNum(*c.sampleStep / cell, "%.3g") + " of a cell (" + fmtNum(*c.sampleStep) +
             " world units)";
    else
        s += ref;
    if (parts.empty())
        return s;
    s += c.sampleStep ? ", with " : " after correcting for ";
    for (size_t i = 0; i < parts.size(); ++i)
        s += (i ? (i + 1 == parts.size() ? " and " : ", ") : "") + parts[i];
    return s;
}

} // namespace

std::array<std::vector<float>, 4> riemannSum(const Volume& volume, const Camera& camera,
                                             double step, int threads) {
    if (!(step > 0) || !std::isfinite(step))
        throw InputError("", "sample_step", std::to_string(step), "must be a finite number > 0");
    const int w = camera.imageWidth(), h = camera.imageHeight();
    Planes out;
    for (auto& p : out)
        p.assign(size_t(w) * size_t(h), 0.0f);
    parallelFor2D(w, h, 16, threads, [&](const Tile& t) {
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                const Rgba acc = riemannRay(volume, camera.pixelRay(x, y), step);
                const size_t i = size_t(y) * size_t(w) + size_t(x);
                out[0][i] = float(acc.color.r);
                out[1][i] = float(acc.color.g);
                out[2][i] = float(acc.color.b);
                out[3][i] = float(acc.alpha);
            }
    });
    return out;
}

JudgedImage judgedImage(OutsideImage image, const std::string& name) {
    JudgedImage j;
    j.name = name;
    j.width = image.width;
    j.height = image.height;
    j.rgba = std::move(image.rgba);
    j.hasAlpha = image.hasAlpha;
    return j;
}

void checkJudgedSize(const Scene& scene, const JudgedImage& test) {
    const auto size = [](int w, int h) { return std::to_string(w) + "x" + std::to_string(h); };
    if (test.width != scene.width || test.height != scene.height)
        throw InputError(test.name, "size", size(test.width, test.height),
                         "the image is " + size(test.width, test.height) +
                             " but the scene renders " + size(scene.width, scene.height) +
                             " (give --size or set the scene's image size to the image's)");
    for (const auto& p : test.rgba)
        if (p.size() != size_t(test.width) * size_t(test.height))
            throw InputError(test.name, "pixels", std::to_string(p.size()),
                             "a channel holds the wrong number of pixels");
}

JudgeResult judge(const AlgorithmRegistry& registry, const Scene& scene, const JudgedImage& test,
                  const JudgeRequest& request) {
    const auto start = std::chrono::steady_clock::now();
    const AlgorithmInfo& info = registry.require(request.reference, "--reference");
    const int w = scene.width, h = scene.height;
    checkJudgedSize(scene, test);

    JudgeResult res;
    res.reference = info.name;
    res.image = test.name;
    res.width = w;
    res.height = h;

    // The reference with its metrics, its segments gathered for the grazing and steepness layers.
    const Camera camera = scene.makeCamera();
    std::vector<float> grazing(size_t(w) * size_t(h), 0.0f), steep(size_t(w) * size_t(h), 0.0f);
    std::vector<int64_t> prevCell(size_t(w) * size_t(h), -1);
    std::vector<double> prevOut(size_t(w) * size_t(h), -1.0);
    const glm::dvec3 sp = scene.grid.spacing();
    const double cell = std::min({sp.x, sp.y, sp.z});
    const bool rayOrder = info.basis == Basis::Ray;
    RenderOptions o = request.options;
    o.progress = nullptr;
    o.segmentVisitor = [&](const SegmentRecord& rec) {
        const Segment& s = rec.segment;
        const size_t i = size_t(rec.y) * size_t(w) + size_t(rec.x);
        const double len = s.tOut - s.tIn;
        if (len > 0) {
            const double lo = std::min(s.sIn, s.sOut), hi = std::max(s.sIn, s.sOut);
            const double ends = std::min(scene.tf(s.sIn).sigma, scene.tf(s.sOut).sigma);
            steep[i] = std::max(steep[i], float((scene.tf.maxSigma(lo, hi) - ends) / len));
        }
        if (!rayOrder)
            return;
        if (len < 1e-6 * cell)
            grazing[i] = 1.0f;
        if (prevCell[i] >= 0 && std::abs(s.tIn - prevOut[i]) <= 1e-9 * (1.0 + std::abs(s.tIn))) {
            const glm::ivec3 a = scene.grid.cellCoords(prevCell[i]);
            const glm::ivec3 b = scene.grid.cellCoords(s.cell);
            const int moved = int(a.x != b.x) + int(a.y != b.y) + int(a.z != b.z);
            if (moved > 1)
                grazing[i] = 1.0f;
        }
        prevCell[i] = s.cell;
        prevOut[i] = s.tOut;
    };
    if (request.log)
        request.log("judge: rendering the reference (" + info.name + ")");
    const RenderResult base = info.render(scene.volume(), camera, o);
    res.referenceSeconds = base.seconds;
    const Planes ref = planesOf(base.image);

    ModelRenderer renderer(info, scene, request);
    const DataLayers data = dataLayers(scene, camera, ref[3], grazing, steep);
    Fitter fitter(renderer, test, ref, request, cell, data.chord, w, h);
    const Planes refCmp = fitter.comparable(ref);
    fitter.run(request.fit);
    res.conventions = fitter.conventions();
    res.fit = fitter.steps();
    res.residualRms = fitter.residual();
    res.renders = renderer.renders();

    // Layers.
    LayeredImage& L = res.layers;
    L = LayeredImage(w, h);
    for (int c = 0; c < 4; ++c)
        L.addChannel(std::string("ref.") + kRgba[c]) = ref[size_t(c)];
    for (Metric m : request.options.metrics.list())
        if (const auto* ch = base.image.find(metricChannel(m)))
            L.addChannel("ref." + std::string(metricName(m))) = *ch;
    L.addChannel("ref.chord") = data.chord;
    if (rayOrder)
        L.addChannel("ref.grazing") = data.grazing;
    L.addChannel("ref.tfsteep") = data.tfSteep;
    L.addChannel("ref.silhouette") = data.silhouette;
    const int nch = test.hasAlpha ? 4 : 3;
    for (int c = 0; c < 4; ++c) {
        const std::string ch = kRgba[c];
        const auto& t = test.rgba[size_t(c)];
        const auto& r = refCmp[size_t(c)];
        L.addChannel("test." + ch) = t;
        if (c >= nch)
            continue;
        auto& d = L.addChannel("diff." + ch);
        auto& ae = L.addChannel("abserr." + ch);
        auto& re = L.addChannel("relerr." + ch);
        for (size_t i = 0; i < t.size(); ++i) {
            d[i] = t[i] - r[i];
            ae[i] = std::abs(d[i]);
            re[i] = ae[i] / std::max(std::abs(r[i]), 1e-3f);
        }
        Tolerances tol;
        tol.fail = request.failPixel;
        res.channels.push_back(compareChannel(ch, t, r, w, tol));
    }
    // Before any fit.
    {
        double s = 0, mx = 0;
        size_t n = 0;
        for (int c = 0; c < nch; ++c)
            for (size_t i = 0; i < ref[0].size(); ++i) {
                const double d = double(test.rgba[size_t(c)][i]) - double(refCmp[size_t(c)][i]);
                s += d * d;
                mx = std::max(mx, std::abs(d));
                ++n;
            }
        res.rms = std::sqrt(s / double(n));
        res.maxAbs = mx;
        res.psnr =
            res.rms > 0 ? -20.0 * std::log10(res.rms) : std::numeric_limits<double>::infinity();
    }
    {
        const RgbImage a = compositeOver(L, "ref.", request.background);
        RgbImage b;
        if (test.hasAlpha) {
            b = compositeOver(L, "test.", request.background);
        } else {
            b.width = w;
            b.height = h;
            for (int c = 0; c < 3; ++c) {
                b.c[size_t(c)] = test.rgba[size_t(c)];
                for (float& v : b.c[size_t(c)])
                    v = std::clamp(v, 0.0f, 1.0f);
            }
        }
        const SsimResult s = ssim(a, b);
        res.ssim = s.meanAll;
        for (int c = 0; c < 3; ++c)
            L.addChannel(std::string("ssim.") + kRgba[c]) = s.map[size_t(c)];
        const FlipResult f = flip(a, b, request.pixelsPerDegree);
        res.flip = f.mean;
        L.addChannel("flip.error") = f.map;
    }
    // After the fit.
    const Planes decoded = decodeTest(test.rgba, w, h, res.conventions);
    const Planes& model = fitter.model();
    std::vector<double> e2(ref[0].size(), 0.0);
    for (int c = 0; c < 4; ++c) {
        const std::string ch = kRgba[c];
        L.addChannel("fit." + ch) = model[size_t(c)];
        if (c >= nch)
            continue;
        auto& r = L.addChannel("resid." + ch);
        for (size_t i = 0; i < r.size(); ++i) {
            r[i] = decoded[size_t(c)][i] - model[size_t(c)][i];
            e2[i] += double(r[i]) * r[i] / nch;
        }
    }

    // The residual explained with the reference's data.
    std::vector<float> hit(data.chord.size());
    for (size_t i = 0; i < hit.size(); ++i)
        hit[i] = data.chord[i] > 0 ? 1.0f : 0.0f;
    auto& ex = res.explanation;
    ex.push_back(categorical("ref.silhouette", "where the pixel lies on the image of the volume",
                             data.silhouette, e2,
                             {{0.0f, "miss"}, {1.0f, "interior"}, {2.0f, "silhouette"}}));
    if (rayOrder)
        ex.push_back(categorical("ref.grazing",
                                 "rays through a cell edge or vertex, or with a segment "
                                 "shorter than 1e-6 of a cell",
                                 data.grazing, e2, {{0.0f, "not grazing"}, {1.0f, "grazing"}}));
    ex.push_back(continuous("ref.chord", "chord length through the volume (world units)",
                            data.chord, hit, e2));
    if (const auto* nc = L.find("ref.ncells"))
        ex.push_back(
            continuous("ref.ncells", "cells crossed until the stopping condition", *nc, hit, e2));
    if (const auto* pd = L.find("ref.pdepth"))
        ex.push_back(
            continuous("ref.pdepth", "depth where the stopping condition holds", *pd, hit, e2));
    ex.push_back(continuous("ref.tfsteep", "largest change of sigma per world unit along the ray",
                            data.tfSteep, hit, e2));
    if (res.residualRms > 1e-6)
        res.concentration = concentration(ex);

    // The worst pixels after the fit.
    std::vector<size_t> order(e2.size());
    std::iota(order.begin(), order.end(), size_t(0));
    const size_t nWorst = std::min(order.size(), size_t(std::max(0, request.worstPixels)));
    std::partial_sort(order.begin(), order.begin() + ptrdiff_t(nWorst), order.end(),
                      [&](size_t a, size_t b) { return e2[a] > e2[b]; });
    const std::string partner = res.conventions.sampleStep
                                    ? "ray-regular --step " + fmtNum(*res.conventions.sampleStep)
                                : !info.reciprocal.empty() ? info.reciprocal
                                                           : "ray-face-data";
    for (size_t n = 0; n < nWorst; ++n) {
        const size_t i = order[n];
        if (!(e2[i] > 0))
            break;
        WorstPixel p;
        p.x = int(i % size_t(w));
        p.y = int(i / size_t(w));
        p.error = std::sqrt(e2[i]);
        double before = 0;
        for (int c = 0; c < nch; ++c) {
            const double d = double(test.rgba[size_t(c)][i]) - refCmp[size_t(c)][i];
            before += d * d / nch;
        }
        p.errorBefore = std::sqrt(before);
        for (int c = 0; c < 4; ++c) {
            p.test[size_t(c)] = decoded[size_t(c)][i];
            p.ref[size_t(c)] = model[size_t(c)][i];
        }
        p.chord = data.chord[i];
        p.ncells = L.find("ref.ncells") ? (*L.find("ref.ncells"))[i] : 0.0;
        p.pdepth = L.find("ref.pdepth") ? (*L.find("ref.pdepth"))[i] : 0.0;
        p.tfSteep = data.tfSteep[i];
        p.grazing = data.grazing[i] > 0;
        p.silhouette = data.silhouette[i] == 2.0f;
        p.probeCommand = "dvrx probe " + request.probeArgs + " --a " + info.name + " --b " +
                         partner + " --pixel " + std::to_string(p.x) + "," + std::to_string(p.y);
        res.worst.push_back(p);
    }

    // The gate.
    auto gate = [&](const std::optional<double>& bound, double value, const char* what) {
        if (bound && !(value <= *bound))
            res.failures.push_back(std::string(what) + " " + fmtNum(value) + " > " +
                                   fmtNum(*bound));
    };
    gate(request.failRms, res.rms, "rms");
    gate(request.failMaxAbs, res.maxAbs, "max_abs");
    gate(request.failFlip, res.flip, "flip");
    gate(request.failResidualRms, res.residualRms, "residual_rms");
    if (request.failPercent) {
        long long over = 0;
        for (size_t i = 0; i < ref[0].size(); ++i)
            for (int c = 0; c < nch; ++c)
                if (std::abs(double(test.rgba[size_t(c)][i]) - refCmp[size_t(c)][i]) >
                    request.failPixel) {
                    ++over;
                    break;
                }
        const double pct = 100.0 * double(over) / double(ref[0].size());
        if (pct > *request.failPercent)
            res.failures.push_back("pixels over " + fmtNum(request.failPixel) + ": " + fmtNum(pct) +
                                   "% > " + fmtNum(*request.failPercent) + "%");
    }
    res.pass = res.failures.empty();

    // The verdict sentence.
    std::string s;
    if (res.rms <= 1e-6)
        s = "matches " + info.name + " (RMS " + fmtNum(res.rms) + ")";
    else {
        const double share =
            request.fit ? 1.0 - (res.residualRms * res.residualRms) / (res.rms * res.rms) : 0.0;
        s = describeConventions(res.conventions, cell, info.name, share) + "; RMS " +
            fmtNum(res.rms);
        if (request.fit)
            s += ", after the fit " + fmtNum(res.residualRms);
        if (!res.concentration.empty())
            s += "; " + res.concentration;
    }
    res.summary = s;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return res;
}

nlohmann::json toJson(const JudgeResult& r) {
    using nlohmann::json;
    auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    json j;
    j["reference"] = r.reference;
    j["image"] = r.image;
    j["width"] = r.width;
    j["height"] = r.height;
    j["rms"] = num(r.rms);
    j["max_abs"] = num(r.maxAbs);
    j["psnr"] = num(r.psnr);
    j["ssim"] = num(r.ssim);
    j["flip"] = num(r.flip);
    const Conventions& c = r.conventions;
    j["conventions"] = {{"shift_px", {c.shiftPx.x, c.shiftPx.y}},
                        {"flip_y", c.flipY},
                        {"straight_alpha", c.straightAlpha},
                        {"gamma", c.encoding == "linear" ? 1.0 : c.gamma},
                        {"encoding", c.encoding},
                        {"unit_distance_factor", c.unitDistanceFactor},
                        {"sample_step", c.sampleStep ? json(*c.sampleStep) : json(nullptr)}};
    j["residual_rms"] = num(r.residualRms);
    j["verdict"] = r.pass ? "pass" : "fail";
    j["failures"] = r.failures;
    j["summary"] = r.summary;
    j["concentration"] = r.concentration;
    json fit = json::array();
    for (const FitStep& s : r.fit)
        fit.push_back({{"convention", s.convention},
                       {"value", s.value},
                       {"rms_before", s.rmsBefore},
                       {"rms_after", s.rmsAfter},
                       {"accepted", s.accepted},
                       {"renders", s.renders}});
    j["fit"] = fit;
    json ex = json::array();
    for (const Explanation& e : r.explanation) {
        json bins = json::array();
        for (const ExplanationBin& b : e.bins)
            bins.push_back({{"label", b.label},
                            {"lo", b.lo},
                            {"hi", b.hi},
                            {"pixels", b.pixels},
                            {"rms", b.rms},
                            {"error_share", b.errorShare},
                            {"pixel_share", b.pixelShare}});
        ex.push_back({{"layer", e.layer}, {"description", e.description}, {"bins", bins}});
    }
    j["explanation"] = ex;
    json worst = json::array();
    for (const WorstPixel& p : r.worst)
        worst.push_back({{"pixel", {p.x, p.y}},
                         {"error", p.error},
                         {"error_before", p.errorBefore},
                         {"test", p.test},
                         {"model", p.ref},
                         {"chord", p.chord},
                         {"ncells", p.ncells},
                         {"pdepth", p.pdepth},
                         {"tfsteep", p.tfSteep},
                         {"grazing", p.grazing},
                         {"silhouette", p.silhouette},
                         {"probe", p.probeCommand}});
    j["worst"] = worst;
    json ch = json::array();
    for (const ChannelDiff& d : r.channels)
        ch.push_back(toJson(d));
    j["channels"] = ch;
    j["seconds"] = r.seconds;
    j["reference_seconds"] = r.referenceSeconds;
    j["renders"] = r.renders;
    return j;
}

} // namespace dvrx::crossval
