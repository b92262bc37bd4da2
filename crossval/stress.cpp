#include "crossval/stress.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "core/progress.h"
#include "core/ray_box.h"
#include "crossval/comparison.h"
#include "crossval/pair_metrics.h"
#include "io/generators.h"
#include "io/reproduction.h"

namespace dvrx::crossval {

namespace {

// ---- Scenes built in memory -------------------------------------------------------------

using StressField = std::function<double(glm::dvec3 relative)>;

/// A grid whose vertex (i,j,k) holds field((i,j,k)·spacing), stored as float32 like any volume.
Grid stressGrid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, const StressField& field) {
    std::vector<float> v(size_t(dims.x) * dims.y * dims.z);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i)
                v[size_t(i) + size_t(dims.x) * (size_t(j) + size_t(dims.y) * k)] =
                    float(field(glm::dvec3(i, j, k) * spacing));
    return Grid(dims, spacing, origin, std::move(v),
                GridProvenance{"generator:stress", "", "float32"});
}

/// lo + (hi − lo)·(w·p/extent)/Σw: linear in world coordinates (so along every ray), from lo at
/// the origin to hi at the opposite corner; the trilinear interpolant reproduces it exactly.
StressField stressRamp(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 weights, double lo,
                       double hi) {
    const glm::dvec3 extent = glm::dvec3(dims - 1) * spacing;
    const double sum = weights.x + weights.y + weights.z;
    return [=](glm::dvec3 p) {
        const double u = glm::dot(weights, p / extent) / sum;
        return lo + (hi - lo) * u;
    };
}

StressField stressConstant(double v) {
    return [v](glm::dvec3) { return v; };
}

constexpr double kStressColour[3] = {0.9, 0.6, 0.3};

/// σ linear from sigmaLo at lo to sigmaHi at hi, constant colour: linear over [lo, hi].
TransferFunction stressLinearSigma(double lo, double hi, double sigmaLo, double sigmaHi) {
    const auto& c = kStressColour;
    return TransferFunction::fromSigma(
        {{lo, c[0], c[1], c[2], sigmaLo}, {hi, c[0], c[1], c[2], sigmaHi}});
}

Scene stressScene(const std::string& name, Grid grid, TransferFunction tf, int w, int h,
                  double threshold = 0.06, StopKind stop = StopKind::Opacity) {
    Scene s;
    s.name = name;
    s.json = {{"stress_case", name}};
    s.grid = std::move(grid);
    s.tf = std::move(tf);
    s.width = w;
    s.height = h;
    s.render.threshold = threshold;
    s.render.stop = stop;
    return s;
}

/// An orthographic view along `forward` whose pixel centres lie on the lattice of the box's
/// own extent: column 1 on the box's lowest coordinate along the screen's right axis, row
/// H − 2 on its lowest along up, then every `pitch` world units; `offRight`, `offUp` shift the
/// lattice by that many pixels (0.5: pixel centres between the planes).
Camera stressLatticeOrtho(const Grid& g, glm::dvec3 forward, glm::dvec3 up, int w, int h,
                          double pitch, double offRight, double offUp) {
    const glm::dvec3 lower = g.boundsLower(), upper = g.boundsUpper();
    const glm::dvec3 centre = 0.5 * (lower + upper);
    const double diag = glm::length(upper - lower);
    const glm::dvec3 f = glm::normalize(forward);
    const Camera probe = Camera::fromExplicit(
        Projection::Orthographic, ExplicitView{centre - 2.0 * diag * f, centre, up, w * pitch, 30},
        w, h);
    const glm::dvec3 r = probe.right(), u = probe.up();
    double lr = std::numeric_limits<double>::infinity(), lu = lr;
    for (int n = 0; n < 8; ++n) {
        const glm::dvec3 corner((n & 1) ? upper.x : lower.x, (n & 2) ? upper.y : lower.y,
                                (n & 4) ? upper.z : lower.z);
        lr = std::min(lr, glm::dot(corner, r));
        lu = std::min(lu, glm::dot(corner, u));
    }
    const double cr = lr + (w / 2.0 - 1.5 + offRight) * pitch;
    const double cu = lu + (h / 2.0 - 1.5 + offUp) * pitch;
    const glm::dvec3 c = cr * r + cu * u + glm::dot(centre, f) * f;
    return Camera::fromExplicit(Projection::Orthographic,
                                ExplicitView{c - 2.0 * diag * f, c, up, w * pitch, 30}, w, h);
}

Camera stressOrbit(const Grid& g, Projection p, double az, double el, int w, int h) {
    return Camera::fromOrbit(p, OrbitView{az, el, 0, 1}, g.boundsLower(), g.boundsUpper(), w, h);
}

Camera stressPerspective(glm::dvec3 eye, glm::dvec3 centre, glm::dvec3 up, double fov, int w,
                         int h) {
    return Camera::fromExplicit(Projection::Perspective, ExplicitView{eye, centre, up, 1, fov}, w,
                                h);
}

struct StressCaseBuilder {
    std::vector<StressCase> cases;

    StressCase& add(std::string family, std::string variant, std::string what, bool quick,
                    Scene scene, Camera camera) {
        StressCase c;
        c.family = std::move(family);
        c.name = c.family + "/" + variant;
        c.what = std::move(what);
        c.quick = quick;
        scene.name = c.name;
        scene.json = {{"stress_case", c.name}};
        scene.width = camera.imageWidth();
        scene.height = camera.imageHeight();
        c.scene = std::move(scene);
        c.camera = camera;
        cases.push_back(std::move(c));
        return cases.back();
    }
};

/// Mark a case whose field is linear along rays with a TF linear over its values, constant
/// colour: every face model is exact, ray-exact has a closed form.
void stressLinearCase(StressCase& c, StressField field) {
    c.faceDataExact = true;
    c.faceColorExact = true;
    c.closedFormField = std::move(field);
}

// ---- Checks -------------------------------------------------------------------------------

int64_t stressNonFinite(const LayeredImage& img) {
    int64_t n = 0;
    for (const std::string& name : img.channelNames())
        for (float v : img.channel(name))
            n += std::isfinite(v) ? 0 : 1;
    return n;
}

const AlgorithmInfo& stressAlgorithm(const AlgorithmRegistry& registry, const std::string& name) {
    const AlgorithmInfo* info = registry.find(name);
    if (!info || !info->built())
        throw InputError("", "stress", name, "the stress suite needs this algorithm built");
    return *info;
}

/// Chord of a pixel's ray through the box grown (pad > 0) or shrunk (pad < 0) by |pad| on
/// every side, in float64; 0 for a miss.
double stressChord(const Grid& g, const Ray& ray, double pad) {
    const glm::dvec3 upper = g.boundsUpper() - g.boundsLower() + 2.0 * pad;
    if (upper.x < 0 || upper.y < 0 || upper.z < 0)
        return 0.0;
    double t0 = 0, t1 = 0;
    if (!clipRayToBox(ray.origin - g.boundsLower() + pad, ray.dir, upper, t0, t1))
        return 0.0;
    return t1 - t0;
}

/// The per-pixel bound against a reference (docs/testing.md, "Numerical stress suite"):
/// `base + 2·max(1, c_max)·σ_max·(Δchord + 2δ)`, where δ is the geometry error budget and
/// Δchord how much the ray's chord changes when the box moves by δ.
struct StressBound {
    double base = 1e-5;
    double delta = 0; ///< geometry error budget (world units)
    double rate = 0;  ///< 2·max(1, c_max)·σ_max: |ΔA|, |ΔC| per unit of depth error
    std::vector<double> perPixel;
};

StressBound stressMakeBound(const StressCase& c, double base, double delta) {
    StressBound b;
    b.base = base;
    b.delta = delta;
    const auto [lo, hi] = c.scene.grid.valueRange();
    double cmax = 1.0;
    for (const TfPoint& p : c.scene.tf.points())
        cmax = std::max({cmax, p.r, p.g, p.b});
    b.rate = 2.0 * cmax * c.scene.tf.maxSigma(lo, hi);
    const int w = c.camera.imageWidth(), h = c.camera.imageHeight();
    b.perPixel.resize(size_t(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Ray ray = c.camera.pixelRay(x, y);
            const double dChord =
                stressChord(c.scene.grid, ray, delta) - stressChord(c.scene.grid, ray, -delta);
            b.perPixel[size_t(y) * w + x] = base + b.rate * (std::max(0.0, dChord) + 2.0 * delta);
        }
    return b;
}

/// Compare RGBA of `imgs` (one or more images) against `ref` under a per-pixel bound.
StressRow stressAgainst(const std::string& caseName, const std::string& check,
                        const std::vector<std::pair<std::string, const LayeredImage*>>& imgs,
                        const std::vector<std::array<double, 4>>& ref, const StressBound* bound) {
    StressRow row;
    row.caseName = caseName;
    row.check = check;
    double worstExcess = -std::numeric_limits<double>::infinity();
    std::string worstAlgo;
    for (const auto& [name, img] : imgs) {
        row.nonFinite += stressNonFinite(*img);
        const char* ch[4] = {"R", "G", "B", "A"};
        const int w = img->width();
        for (size_t i = 0; i < ref.size(); ++i) {
            double err = 0;
            for (int k = 0; k < 4; ++k) {
                const double v = img->channel(ch[k])[i];
                err = std::max(err, std::isfinite(v) ? std::abs(v - ref[i][k])
                                                     : std::numeric_limits<double>::infinity());
            }
            const double b = bound ? bound->perPixel[i] : std::numeric_limits<double>::infinity();
            // The worst pixel: the one most over its bound once any is, else the largest error.
            const double excess = err - b;
            const bool worse = excess > 0 || worstExcess > 0 ? excess > worstExcess
                                                             : err > row.maxAbs || row.worstX < 0;
            if (worse) {
                worstExcess = std::max(worstExcess, excess);
                row.worstX = int(i % size_t(w));
                row.worstY = int(i / size_t(w));
                row.bound = bound ? b : -1;
                worstAlgo = name;
            }
            row.maxAbs = std::max(row.maxAbs, err);
        }
    }
    const bool over = bound && worstExcess > 0;
    row.verdict = over || row.nonFinite > 0 ? StressVerdict::Fail : StressVerdict::Pass;
    if (over)
        row.detail = worstAlgo + " over the bound at its worst pixel";
    else if (row.nonFinite > 0)
        row.detail = "NaN or Inf in an output channel";
    else if (!bound)
        row.detail = "no documented bound: NaN/Inf only";
    else
        row.detail = "worst: " + worstAlgo;
    return row;
}

std::vector<std::array<double, 4>> stressRgba(const LayeredImage& img) {
    std::vector<std::array<double, 4>> out(img.pixelCount());
    const char* ch[4] = {"R", "G", "B", "A"};
    for (int k = 0; k < 4; ++k) {
        const std::vector<float>& v = img.channel(ch[k]);
        for (size_t i = 0; i < out.size(); ++i)
            out[i][k] = v[i];
    }
    return out;
}

/// The closed form of ray-exact for a field linear along the ray and σ linear in the value,
/// constant colour: τ = L·(σ_in + σ_out)/2, A = 1 − e^{−τ}, C = c·A.
std::vector<std::array<double, 4>> stressClosedForm(const StressCase& c) {
    const Grid& g = c.scene.grid;
    const int w = c.camera.imageWidth(), h = c.camera.imageHeight();
    std::vector<std::array<double, 4>> out(size_t(w) * h, {0, 0, 0, 0});
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Ray ray = c.camera.pixelRay(x, y);
            const glm::dvec3 o = ray.origin - g.boundsLower();
            double t0 = 0, t1 = 0;
            if (!clipRayToBox(o, ray.dir, g.boundsUpper() - g.boundsLower(), t0, t1) || t1 <= t0)
                continue;
            const TfSample in = c.scene.tf(c.closedFormField(o + t0 * ray.dir));
            const TfSample out2 = c.scene.tf(c.closedFormField(o + t1 * ray.dir));
            const double a = -std::expm1(-(t1 - t0) * 0.5 * (in.sigma + out2.sigma));
            out[size_t(y) * w + x] = {in.r * a, in.g * a, in.b * a, a};
        }
    return out;
}

/// How much each pixel's chord changes when the box grows and shrinks by δ (float64): ≈ 2δ for
/// a ray that crosses the box, up to the whole chord for one grazing a boundary face.
std::vector<double> stressChordChange(const StressCase& c, double delta) {
    const int w = c.camera.imageWidth(), h = c.camera.imageHeight();
    std::vector<double> out(size_t(w) * size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Ray ray = c.camera.pixelRay(x, y);
            out[size_t(y) * size_t(w) + size_t(x)] =
                std::max(0.0, stressChord(c.scene.grid, ray, delta) -
                                  stressChord(c.scene.grid, ray, -delta));
        }
    return out;
}

/// The stopping condition's metrics in closed form, for a field linear along the ray and σ
/// linear in the value with constant colour c: along the chord τ(d) = σ_in·d +
/// (σ_out − σ_in)·d²/(2L), A(d) = 1 − e^{−τ(d)} and I(d) = luminance(c)·A(d). The condition
/// A ≥ T (I ≥ T) first holds where τ = −ln(1 − T) (−ln(1 − T/luminance(c))), the stable root
/// of the quadratic; if it never holds pdepth is the chord. `slope` is dA/dd (dI/dd) there: a
/// value error ε moves pdepth by about ε/slope.
struct StressStopForm {
    std::vector<double> pdepth, reached, slope, chord;
};

StressStopForm stressStopClosedForm(const StressCase& c) {
    const Grid& g = c.scene.grid;
    const int w = c.camera.imageWidth(), h = c.camera.imageHeight();
    const size_t n = size_t(w) * size_t(h);
    StressStopForm f{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0),
                     std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
    const bool intensity = c.scene.render.stop == StopKind::Intensity;
    const double t = c.scene.render.threshold;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            const Ray ray = c.camera.pixelRay(x, y);
            const glm::dvec3 o = ray.origin - g.boundsLower();
            double t0 = 0, t1 = 0;
            if (!clipRayToBox(o, ray.dir, g.boundsUpper() - g.boundsLower(), t0, t1) || t1 <= t0)
                continue;
            const double len = t1 - t0;
            const TfSample in = c.scene.tf(c.closedFormField(o + t0 * ray.dir));
            const TfSample out = c.scene.tf(c.closedFormField(o + t1 * ray.dir));
            const double lum = intensity ? dvrx::luminance(in.r, in.g, in.b) : 1.0;
            f.chord[i] = len;
            f.pdepth[i] = len;
            if (!(t < lum))
                continue; // I = lum·A < lum ≤ T: never
            const double target = -std::log1p(-t / lum);
            const double a = 0.5 * (out.sigma - in.sigma) / len, b = in.sigma;
            if (target > len * (b + a * len))
                continue; // τ(L) below the target: never reached
            const double d =
                std::min(len, 2.0 * target / (b + std::sqrt(b * b + 4.0 * a * target)));
            f.pdepth[i] = d;
            f.reached[i] = 1.0;
            f.slope[i] = lum * (b + 2.0 * a * d) * std::exp(-target);
        }
    return f;
}

/// The metrics of `imgs` against the closed form: reached equal, |Δpdepth| ≤ the per-pixel
/// bound `geometry[i] + valueTolerance/slope` (pixels whose chord is not sure to within the
/// geometry budget, grazing a boundary face, are skipped: the condition may hold on one side of
/// rounding only).
StressRow stressStopAgainst(const std::string& caseName, const std::string& check,
                            const std::vector<std::pair<std::string, const LayeredImage*>>& imgs,
                            const StressStopForm& form, const std::vector<double>& chordChange,
                            double delta, double valueTolerance) {
    StressRow row;
    row.caseName = caseName;
    row.check = check;
    row.maxAbs = 0;
    int64_t reachedWrong = 0, over = 0, skipped = 0;
    std::string worstAlgo;
    double worstExcess = -std::numeric_limits<double>::infinity();
    for (const auto& [name, img] : imgs) {
        const std::vector<float>& pd = img->channel(metricChannel(Metric::PDepth));
        const std::vector<float>& re = img->channel(metricChannel(Metric::Reached));
        const int w = img->width();
        for (size_t i = 0; i < form.pdepth.size(); ++i) {
            row.nonFinite += std::isfinite(pd[i]) && std::isfinite(re[i]) ? 0 : 1;
            const double dChord = chordChange[i];
            if (form.chord[i] > 0.0 && dChord > 0.25 * form.chord[i]) {
                ++skipped;
                continue;
            }
            const double slack =
                form.reached[i] > 0 && form.slope[i] > 0.0 ? valueTolerance / form.slope[i] : 0.0;
            const double b = 4.0 * delta + dChord + slack +
                             6e-8 * std::max(1.0, form.pdepth[i]); // float32 storage
            const double err = std::abs(double(pd[i]) - form.pdepth[i]);
            const bool wrongReach = double(re[i]) != form.reached[i];
            reachedWrong += wrongReach ? 1 : 0;
            over += err > b ? 1 : 0;
            const double excess = wrongReach ? std::numeric_limits<double>::infinity() : err - b;
            if (excess > worstExcess) {
                worstExcess = excess;
                row.worstX = int(i % size_t(w));
                row.worstY = int(i / size_t(w));
                row.bound = b;
                worstAlgo = name;
            }
            row.maxAbs = std::max(row.maxAbs, err);
        }
    }
    const bool fail = reachedWrong > 0 || over > 0 || row.nonFinite > 0;
    row.verdict = fail ? StressVerdict::Fail : StressVerdict::Pass;
    row.detail = "|dpdepth| (not RGBA); " + std::to_string(reachedWrong) + " reached wrong, " +
                 std::to_string(over) + " over the bound, " + std::to_string(skipped) +
                 " grazing skipped; worst: " + worstAlgo;
    return row;
}

/// The two members of a pair: ncells and reached equal, |Δpdepth| within the bound of
/// stressStopAgainst without the value term (both integrate the same model).
StressRow stressStopPair(const std::string& caseName, const std::string& check,
                         const LayeredImage& a, const LayeredImage& b,
                         const std::vector<double>& chordChange, double delta) {
    StressRow row;
    row.caseName = caseName;
    row.check = check;
    int64_t countWrong = 0, over = 0;
    const std::vector<float>& pa = a.channel(metricChannel(Metric::PDepth));
    const std::vector<float>& pb = b.channel(metricChannel(Metric::PDepth));
    const std::vector<float>& ra = a.channel(metricChannel(Metric::Reached));
    const std::vector<float>& rb = b.channel(metricChannel(Metric::Reached));
    const std::vector<float>& na = a.channel(metricChannel(Metric::NCells));
    const std::vector<float>& nb = b.channel(metricChannel(Metric::NCells));
    double worstExcess = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < pa.size(); ++i) {
        const double bound = 4.0 * delta + chordChange[i] + 6e-8 * std::max(1.0, double(pa[i]));
        const double err = std::abs(double(pa[i]) - double(pb[i]));
        const bool wrong = ra[i] != rb[i] || na[i] != nb[i];
        countWrong += wrong ? 1 : 0;
        over += err > bound ? 1 : 0;
        const double excess = wrong ? std::numeric_limits<double>::infinity() : err - bound;
        if (excess > worstExcess) {
            worstExcess = excess;
            row.worstX = int(i % size_t(a.width()));
            row.worstY = int(i / size_t(a.width()));
            row.bound = bound;
        }
        row.maxAbs = std::max(row.maxAbs, err);
    }
    row.nonFinite = stressNonFinite(a) + stressNonFinite(b);
    row.verdict =
        countWrong > 0 || over > 0 || row.nonFinite > 0 ? StressVerdict::Fail : StressVerdict::Pass;
    row.detail = "|dpdepth| (not RGBA); " + std::to_string(countWrong) +
                 " pixels with other ncells or reached, " + std::to_string(over) +
                 " over the bound";
    return row;
}

} // namespace

const char* stressVerdictName(StressVerdict v) {
    switch (v) {
    case StressVerdict::Pass:
        return "pass";
    case StressVerdict::Tie:
        return "tie";
    case StressVerdict::Fail:
        return "fail";
    }
    return "?";
}

int stressRendersPerCase() {
    return 2 * 3 + 3; // three pairs, ray-exact, ray-regular, proj-gouraud
}

std::vector<StressCase> stressCases(bool quick) {
    StressCaseBuilder b;
    const glm::ivec3 d5(5);
    const glm::dvec3 s1(1.0), o0(0.0);
    const glm::dvec3 diagWeights(1, 2, 3);
    const auto ramp5 = stressRamp(d5, s1, diagWeights, 0, 1);
    const auto rampGrid5 = [&] { return stressGrid(d5, s1, o0, ramp5); };
    const auto tfLin = [] { return stressLinearSigma(0, 1, 0.5, 2.5); };
    const Grid g5 = rampGrid5();

    // Axis-aligned views with pixel centres on cell faces and along edges (through every
    // vertex on them), looking down each axis.
    struct AxisView {
        const char* name;
        glm::dvec3 f, up;
    };
    const AxisView axes[] = {
        {"-z", {0, 0, -1}, {0, 1, 0}}, {"+x", {1, 0, 0}, {0, 1, 0}}, {"-y", {0, -1, 0}, {0, 0, 1}}};
    for (const AxisView& a : axes) {
        auto& f = b.add("axis-faces", a.name, "pixel centres exactly on cell faces", true,
                        stressScene("", rampGrid5(), tfLin(), 8, 8),
                        stressLatticeOrtho(g5, a.f, a.up, 8, 8, 1.0, 0.0, 0.5));
        stressLinearCase(f, ramp5);
        auto& e = b.add("axis-edges", a.name,
                        "pixel centres on cell edges: rays along edges, through vertices", true,
                        stressScene("", rampGrid5(), tfLin(), 8, 8),
                        stressLatticeOrtho(g5, a.f, a.up, 8, 8, 1.0, 0.0, 0.0));
        stressLinearCase(e, ramp5);
    }

    // Every pixel ray through vertices: a 45° view in xz whose columns hit the vertex lines
    // parallel to y, on a grid whose y spacing is the row pitch, so every row lies in a face.
    {
        const double p = std::numbers::sqrt2 / 2;
        const glm::dvec3 s(1, p, 1);
        const auto field = stressRamp(d5, s, diagWeights, 0, 1);
        const Grid g = stressGrid(d5, s, o0, field);
        auto& c = b.add("vertices", "ortho-45", "every pixel ray passes through grid vertices",
                        true, stressScene("", g, tfLin(), 12, 8),
                        stressLatticeOrtho(g, {-1, 0, -1}, {0, 1, 0}, 12, 8, p, 0, 0));
        stressLinearCase(c, field);
        auto& d = b.add(
            "vertices", "ortho-diagonal",
            "the centre pixel runs along the main diagonal through 5 vertices", false,
            stressScene("", rampGrid5(), tfLin(), 9, 9),
            Camera::fromExplicit(
                Projection::Orthographic,
                ExplicitView{
                    glm::dvec3(2) + 20.0 * glm::dvec3(1), glm::dvec3(2), {0, 1, 0}, 9 * 0.75, 30},
                9, 9));
        stressLinearCase(d, ramp5);
    }

    // Views just off an axis: rays that stay within 1e-7·L or 1e-4·L of a face for a whole cell.
    for (double angle : {1e-7, 1e-4}) {
        const std::string tag = angle == 1e-7 ? "1e-7" : "1e-4";
        const glm::dvec3 fx(std::sin(angle), 0, -std::cos(angle));
        auto& c =
            b.add("off-axis", tag + "-rad-x", "view " + tag + " rad off -z (about y), on edges",
                  true, stressScene("", rampGrid5(), tfLin(), 8, 8),
                  stressLatticeOrtho(g5, fx, {0, 1, 0}, 8, 8, 1.0, 0, 0));
        stressLinearCase(c, ramp5);
        const glm::dvec3 fxy(angle, angle, -1);
        auto& d = b.add("off-axis", tag + "-rad-xy", "view " + tag + " rad off -z on both axes",
                        angle == 1e-7, stressScene("", rampGrid5(), tfLin(), 8, 8),
                        stressLatticeOrtho(g5, fxy, {0, 1, 0}, 8, 8, 1.0, 0, 0));
        stressLinearCase(d, ramp5);
        auto& e = b.add(
            "off-axis", tag + "-rad-perspective",
            "perspective, view " + tag + " rad off -z, eye over a vertex line", false,
            stressScene("", rampGrid5(), tfLin(), 9, 9),
            stressPerspective({2, 2, 12}, {2 + 10 * std::tan(angle), 2, 2}, {0, 1, 0}, 40, 9, 9));
        stressLinearCase(e, ramp5);
    }

    // Rays grazing cell edges: oblique views whose pixel columns hit every edge line.
    {
        auto& c = b.add(
            "graze-edges", "45", "45° in xz, columns through every edge along y", true,
            stressScene("", rampGrid5(), tfLin(), 12, 8),
            stressLatticeOrtho(g5, {-1, 0, -1}, {0, 1, 0}, 12, 8, std::numbers::sqrt2 / 2, 0, 0.5));
        stressLinearCase(c, ramp5);
        auto& d = b.add(
            "graze-edges", "atan-1-2", "direction (2,0,1): columns through edges", false,
            stressScene("", rampGrid5(), tfLin(), 16, 8),
            stressLatticeOrtho(g5, {-2, 0, -1}, {0, 1, 0}, 16, 8, 1 / std::sqrt(5.0), 0, 0.5));
        stressLinearCase(d, ramp5);
    }

    // Perspective rays through grid vertices.
    {
        auto& c = b.add("perspective-vertex", "diagonal",
                        "eye on the main diagonal: the centre ray crosses 5 vertices", true,
                        stressScene("", rampGrid5(), tfLin(), 9, 9),
                        stressPerspective(glm::dvec3(-3), glm::dvec3(1), {0, 1, 0}, 30, 9, 9));
        stressLinearCase(c, ramp5);
        auto& d = b.add("perspective-vertex", "edge-line",
                        "eye on an interior vertex line: the centre ray runs along it", true,
                        stressScene("", rampGrid5(), tfLin(), 9, 9),
                        stressPerspective({2, 2, 7}, {2, 2, 0}, {0, 1, 0}, 60, 9, 9));
        stressLinearCase(d, ramp5);
    }

    // The eye just outside the bounding box (perspective).
    {
        auto& c =
            b.add("eye-outside", "face", "eye 1e-3 above the top face, 120° field of view", true,
                  stressScene("", rampGrid5(), tfLin(), 16, 16),
                  stressPerspective({2.3, 2.2, 4 + 1e-3}, {2.3, 2.2, 0}, {0, 1, 0}, 120, 16, 16));
        stressLinearCase(c, ramp5);
        auto& d =
            b.add("eye-outside", "corner", "eye 1e-4 outside a corner of the box", false,
                  stressScene("", rampGrid5(), tfLin(), 16, 16),
                  stressPerspective(glm::dvec3(4 + 1e-4), glm::dvec3(2), {0, 1, 0}, 120, 16, 16));
        stressLinearCase(d, ramp5);
        auto& e = b.add(
            "eye-outside", "edge", "eye 1e-3 outside an edge of the box", false,
            stressScene("", rampGrid5(), tfLin(), 16, 16),
            stressPerspective({4 + 1e-3, 2, 4 + 1e-3}, glm::dvec3(2), {0, 1, 0}, 120, 16, 16));
        stressLinearCase(e, ramp5);
    }

    // Anisotropic spacing 1e-3 : 1 : 1e3 (and reversed): σ·L per cell from 1e-3 to 1e3 at once.
    for (bool reversed : {false, true}) {
        const glm::ivec3 d(4, 5, 6);
        const glm::dvec3 s = reversed ? glm::dvec3(1e3, 1, 1e-3) : glm::dvec3(1e-3, 1, 1e3);
        const auto field = stressRamp(d, s, {1, 1, 1}, 0, 1);
        const Grid g = stressGrid(d, s, o0, field);
        const std::string tag = reversed ? "1e3:1:1e-3" : "1e-3:1:1e3";
        auto& c = b.add("anisotropic", tag + "-oblique", "spacing " + tag + ", oblique", !reversed,
                        stressScene("", g, tfLin(), 16, 16),
                        stressOrbit(g, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, field);
        auto& p = b.add("anisotropic", tag + "-perspective", "spacing " + tag + ", perspective",
                        false, stressScene("", g, tfLin(), 16, 16),
                        stressOrbit(g, Projection::Perspective, 30, 20, 16, 16));
        stressLinearCase(p, field);
        auto& a = b.add("anisotropic", tag + "-axis", "spacing " + tag + ", along -z on edges",
                        reversed, stressScene("", g, tfLin(), 8, 8),
                        stressLatticeOrtho(g, {0, 0, -1}, {0, 1, 0}, 8, 8, 1.0, 0, 0));
        stressLinearCase(a, field);
    }

    // Origin 1e6 with spacing 1e-2: float32 world coordinates would keep no cell apart.
    {
        const glm::ivec3 d(6, 5, 4);
        const glm::dvec3 s(1e-2), o(1e6, -1e6, 1e6);
        const auto field = stressRamp(d, s, diagWeights, 0, 1);
        const Grid g = stressGrid(d, s, o, field);
        const auto tf = [] { return stressLinearSigma(0, 1, 50, 250); };
        auto& a = b.add("origin-1e6", "axis-edges", "origin 1e6, spacing 1e-2, rays on edges", true,
                        stressScene("", g, tf(), 8, 8),
                        stressLatticeOrtho(g, {0, 0, -1}, {0, 1, 0}, 8, 8, 1e-2, 0, 0));
        stressLinearCase(a, field);
        auto& c = b.add("origin-1e6", "oblique", "origin 1e6, spacing 1e-2, oblique", false,
                        stressScene("", g, tf(), 16, 16),
                        stressOrbit(g, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, field);
        auto& p = b.add("origin-1e6", "perspective", "origin 1e6, spacing 1e-2, perspective", true,
                        stressScene("", g, tf(), 16, 16),
                        stressOrbit(g, Projection::Perspective, 30, 20, 16, 16));
        stressLinearCase(p, field);
    }

    // Degenerate dims: one cell, and 2×N×M (one cell thick).
    {
        const glm::ivec3 d2(2);
        const auto field = stressRamp(d2, s1, diagWeights, 0, 1);
        const Grid g = stressGrid(d2, s1, o0, field);
        auto& c = b.add("small-dims", "2x2x2-oblique", "a single cell", true,
                        stressScene("", g, tfLin(), 16, 16),
                        stressOrbit(g, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, field);
        auto& e = b.add("small-dims", "2x2x2-edges", "a single cell, rays on its boundary edges",
                        false, stressScene("", g, tfLin(), 4, 4),
                        stressLatticeOrtho(g, {0, 0, -1}, {0, 1, 0}, 4, 4, 1.0, 0, 0));
        stressLinearCase(e, field);
        auto& p = b.add("small-dims", "2x2x2-perspective", "a single cell, perspective", false,
                        stressScene("", g, tfLin(), 16, 16),
                        stressOrbit(g, Projection::Perspective, 30, 20, 16, 16));
        stressLinearCase(p, field);
        const glm::ivec3 dn(2, 7, 5);
        const TransferFunction tfMl = TransferFunction::fromSigma(
            {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}});
        const Grid ml = generateVolume("marschner-lobb", dn, nlohmann::json::object(), s1, o0);
        b.add("small-dims", "2x7x5-marschner-lobb", "one cell thick, a curved field", true,
              stressScene("", ml, tfMl, 16, 16),
              stressOrbit(ml, Projection::Orthographic, 30, 20, 16, 16));
        b.add("small-dims", "2x7x5-along-x", "one cell thick, looking through the thin axis", false,
              stressScene("", ml, tfMl, 16, 16),
              stressOrbit(ml, Projection::Perspective, 90, 0, 16, 16));
    }

    // Optical depth per cell from 1e-8 (nearly transparent) to 1e3 (opaque within one cell):
    // constant fields, where every model is exact.
    for (double sl : {1e-8, 1e-4, 1.0, 1e3}) {
        const std::string tag = sl == 1e-8 ? "1e-8" : sl == 1e-4 ? "1e-4" : sl == 1 ? "1" : "1e3";
        const Grid g = stressGrid(d5, s1, o0, stressConstant(0.5));
        auto& c = b.add("optical-depth", "constant-" + tag,
                        "constant field, σ·L = " + tag + " per cell", sl == 1e-8 || sl == 1e3,
                        stressScene("", g, stressLinearSigma(0, 1, sl, sl), 16, 16),
                        stressOrbit(g, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, stressConstant(0.5));
        c.regularExact = true;
    }
    {
        auto& c = b.add("optical-depth", "ramp-0-1e3", "σ from 0 to 1e3 per cell along a ramp",
                        true, stressScene("", rampGrid5(), stressLinearSigma(0, 1, 0, 1e3), 16, 16),
                        stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, ramp5);
        auto& t =
            b.add("optical-depth", "ramp-1e-8", "σ from 0 to 1e-8 per cell along a ramp", false,
                  stressScene("", rampGrid5(), stressLinearSigma(0, 1, 0, 1e-8), 16, 16),
                  stressOrbit(g5, Projection::Perspective, 30, 20, 16, 16));
        stressLinearCase(t, ramp5);
    }

    // A TF step: control points 1e-6 apart, and two at the same value.
    for (double gap : {1e-6, 0.0}) {
        const std::string tag = gap > 0 ? "1e-6" : "exact";
        const auto& k = kStressColour;
        const TransferFunction tf = TransferFunction::fromSigma({{0, k[0], k[1], k[2], 0.2},
                                                                 {0.5, k[0], k[1], k[2], 0.2},
                                                                 {0.5 + gap, k[0], k[1], k[2], 4},
                                                                 {1, k[0], k[1], k[2], 4}});
        auto& c = b.add("tf-step", tag + "-oblique", "σ steps from 0.2 to 4 within " + tag, gap > 0,
                        stressScene("", rampGrid5(), tf, 16, 16),
                        stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
        c.faceDataExact = true;
        auto& a = b.add("tf-step", tag + "-axis", "the step on face-aligned rays", false,
                        stressScene("", rampGrid5(), tf, 8, 8),
                        stressLatticeOrtho(g5, {0, 0, -1}, {0, 1, 0}, 8, 8, 1.0, 0, 0));
        a.faceDataExact = true;
    }

    // Values near the float range limits, and subnormal values.
    {
        const double big = 3e38;
        const auto huge = stressRamp(d5, s1, diagWeights, -big, big);
        auto& c = b.add("float-range", "huge", "values from -3e38 to 3e38", true,
                        stressScene("", stressGrid(d5, s1, o0, huge),
                                    stressLinearSigma(-big, big, 0.5, 2.5), 16, 16),
                        stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, huge);
        const auto tiny = stressRamp(d5, s1, diagWeights, 1e-39, 2e-38);
        auto& t = b.add("float-range", "tiny", "subnormal values, 1e-39 to 2e-38", true,
                        stressScene("", stressGrid(d5, s1, o0, tiny),
                                    stressLinearSigma(1e-39, 2e-38, 0.5, 2.5), 16, 16),
                        stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(t, tiny);
        const double fmax = double(std::numeric_limits<float>::max());
        auto& m = b.add("float-range", "float-max-constant", "every value FLT_MAX", false,
                        stressScene("", stressGrid(d5, s1, o0, stressConstant(fmax)),
                                    stressLinearSigma(0, fmax, 0, 1), 16, 16),
                        stressOrbit(g5, Projection::Perspective, 30, 20, 16, 16));
        stressLinearCase(m, stressConstant(fmax));
        m.regularExact = true;
    }

    // Closed forms of ray-exact: constant and ramp fields.
    {
        const Grid gc = stressGrid(d5, s1, o0, stressConstant(0.25));
        auto& c = b.add("closed-form", "constant-axis", "constant field along -z on edges", true,
                        stressScene("", gc, tfLin(), 8, 8),
                        stressLatticeOrtho(gc, {0, 0, -1}, {0, 1, 0}, 8, 8, 1.0, 0, 0));
        stressLinearCase(c, stressConstant(0.25));
        c.regularExact = true;
        auto& p = b.add("closed-form", "constant-perspective", "constant field, perspective", false,
                        stressScene("", gc, tfLin(), 16, 16),
                        stressOrbit(gc, Projection::Perspective, -47, 63, 16, 16));
        stressLinearCase(p, stressConstant(0.25));
        p.regularExact = true;
        auto& r = b.add("closed-form", "ramp-perspective", "ramp, perspective", true,
                        stressScene("", rampGrid5(), tfLin(), 16, 16),
                        stressOrbit(g5, Projection::Perspective, -47, 63, 16, 16));
        stressLinearCase(r, ramp5);
    }

    // Image sizes: one pixel, one row, one column.
    {
        const int n = quick ? 512 : 4096;
        const std::string tag = std::to_string(n);
        auto& one = b.add("image-size", "1x1", "a single pixel", true,
                          stressScene("", rampGrid5(), tfLin(), 1, 1),
                          stressOrbit(g5, Projection::Perspective, 30, 20, 1, 1));
        stressLinearCase(one, ramp5);
        auto& row = b.add("image-size", tag + "x1", "one row of " + tag + " pixels", true,
                          stressScene("", rampGrid5(), tfLin(), n, 1),
                          stressOrbit(g5, Projection::Orthographic, 30, 20, n, 1));
        stressLinearCase(row, ramp5);
        auto& col = b.add("image-size", "1x" + tag, "one column of " + tag + " pixels", true,
                          stressScene("", rampGrid5(), tfLin(), 1, n),
                          stressOrbit(g5, Projection::Perspective, 30, 20, 1, n));
        stressLinearCase(col, ramp5);
    }

    // Thresholds at the ends of (0, 1]: the metrics' stopping condition A ≥ T.
    for (double t : {1e-6, 1 - 1e-6, 1.0}) {
        const std::string tag = t == 1e-6 ? "1e-6" : t == 1.0 ? "1" : "1-1e-6";
        auto& c = b.add("threshold", tag, "metrics stop at A >= " + tag, t != 1.0,
                        stressScene("", rampGrid5(), tfLin(), 16, 16, t),
                        stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(c, ramp5);
    }

    // The intensity condition I ≥ T (SPEC §6): T near 0, in the middle, near the final
    // intensity of every ray, above it, and above anything the colour can reach.
    {
        const double lum = dvrx::luminance(kStressColour[0], kStressColour[1], kStressColour[2]);
        auto ramp = [&](const std::string& tag, double t, bool q) {
            auto& c = b.add("stop", "intensity-" + tag, "metrics stop at I >= " + tag, q,
                            stressScene("", rampGrid5(), tfLin(), 16, 16, t, StopKind::Intensity),
                            stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
            stressLinearCase(c, ramp5);
            c.checkStop = true;
        };
        ramp("1e-6", 1e-6, true);
        ramp("0.3", 0.3, true);
        ramp("above-colour", 1.01 * lum, false); // I = lum·A < lum: never reached
        // A constant field along -z: every ray has the chord 4 and the final intensity
        // lum·(1 − e^{−4σ}).
        const Grid gc = stressGrid(d5, s1, o0, stressConstant(0.25));
        const double final = lum * -std::expm1(-4.0 * tfLin()(0.25).sigma);
        for (const auto& [tag, t] :
             {std::pair<std::string, double>{"final-1e-6", final * (1 - 1e-6)},
              {"final+1e-6", final * (1 + 1e-6)}}) {
            auto& c = b.add("stop", "intensity-" + tag,
                            "I >= T with T a relative 1e-6 below / above every ray's final I", true,
                            stressScene("", gc, tfLin(), 8, 8, t, StopKind::Intensity),
                            stressLatticeOrtho(gc, {0, 0, -1}, {0, 1, 0}, 8, 8, 1.0, 0.5, 0.5));
            stressLinearCase(c, stressConstant(0.25));
            c.regularExact = true;
            c.checkStop = true;
        }
        // The opacity form through the same checks.
        auto& o = b.add("stop", "opacity-0.5", "metrics stop at A >= 0.5, closed form", false,
                        stressScene("", rampGrid5(), tfLin(), 16, 16, 0.5, StopKind::Opacity),
                        stressOrbit(g5, Projection::Orthographic, 30, 20, 16, 16));
        stressLinearCase(o, ramp5);
        o.checkStop = true;
    }

    if (quick)
        std::erase_if(b.cases, [](const StressCase& c) { return !c.quick; });
    return b.cases;
}

std::vector<StressRow> runStressCase(const AlgorithmRegistry& registry, const StressCase& c,
                                     const StressOptions& options) {
    std::vector<StressRow> rows;
    RenderOptions ro;
    ro.threads = options.threads;
    ro.cancel = options.cancel;
    ro.metrics = MetricSet::all();
    ro.threshold = c.scene.render.threshold;
    ro.stop = c.scene.render.stop;
    ro.earlyExit = false; // as agreement renders: the whole ray, so the bounds need no ε
    const auto tick = [&] {
        if (options.progress)
            options.progress->add(1);
    };

    // The reference, and the renders that belong to no pair.
    const RenderResult exact =
        stressAlgorithm(registry, "ray-exact").render(c.scene.volume(), c.camera, ro);
    tick();
    std::vector<std::pair<std::string, RenderResult>> others;
    for (const char* name : {"ray-regular", "proj-gouraud"}) {
        others.emplace_back(name,
                            stressAlgorithm(registry, name).render(c.scene.volume(), c.camera, ro));
        tick();
    }
    const auto exactRgba = stressRgba(exact.image);
    const double diagonal = glm::length(c.scene.grid.boundsUpper() - c.scene.grid.boundsLower());
    const AgreementTolerances tol; // those of `dvrx crossval` (docs/crossval.md)
    const StressBound bound = stressMakeBound(c, tol.rgba, tol.depthRelative * diagonal);
    std::vector<std::pair<std::string, LayeredImage>> unbounded; // checked for NaN/Inf only
    // The stopping condition: closed form and the geometry budget (float32 members).
    const double delta = tol.depthRelative * diagonal;
    const StressStopForm stopForm = c.checkStop ? stressStopClosedForm(c) : StressStopForm{};
    const std::vector<double> chordChange =
        c.checkStop ? stressChordChange(c, delta) : std::vector<double>{};

    // The three reciprocal pairs, segment by segment.
    for (const auto& [a, b] : reciprocalPairs()) {
        CompareRequest req;
        req.a = a;
        req.b = b;
        req.options = ro;
        req.similarity = true;
        req.agreement = true;
        req.footprints = true;
        req.agreementTolerances = tol;
        CompareResult r = runComparison(registry, c.scene, c.camera, req);
        tick();
        tick();
        const AgreementSummary& s = *r.agreement;
        const std::string pair = findAlgorithm(a)->pairName; // "face-data", ...
        StressRow row;
        row.caseName = c.name;
        row.check = pair;
        row.maxAbs = s.maxRgba;
        row.bound = tol.rgba;
        row.ties = s.ties;
        row.nonFinite = stressNonFinite(r.layers) + stressNonFinite(r.a.result.image) +
                        stressNonFinite(r.b.result.image);
        if (!s.pass()) {
            row.worstX = s.worstX;
            row.worstY = s.worstY;
            row.detail = std::string(disagreementName(s.worst.first)) + " differs at segment " +
                         std::to_string(s.worst.index) + ": cells " +
                         std::to_string(s.worst.cellA) + " / " + std::to_string(s.worst.cellB) +
                         "; " + std::to_string(s.failing) + " pixels fail";
        } else {
            const std::vector<float>& ar = r.layers.channel("agree.rgba");
            const size_t i = size_t(std::max_element(ar.begin(), ar.end()) - ar.begin());
            row.worstX = int(i % size_t(r.layers.width()));
            row.worstY = int(i / size_t(r.layers.width()));
            row.detail =
                std::to_string(s.cellsAgree) + " of " + std::to_string(s.pixels) + " pixels agree";
        }
        if (!s.pass() || row.nonFinite > 0)
            row.verdict = StressVerdict::Fail;
        else if (s.ties > 0)
            row.verdict = StressVerdict::Tie;
        if (s.pass() && row.nonFinite > 0)
            row.detail = "NaN or Inf in an output channel";
        rows.push_back(row);

        // Both members against ray-exact where the docs state a bound; elsewhere they only
        // join the NaN/Inf scan of the "finite" row.
        const bool exactModel = pair == "face-data"    ? c.faceDataExact
                                : pair == "face-color" ? c.faceColorExact
                                                       : c.regularExact;
        if (c.checkStop) {
            rows.push_back(stressStopPair(c.name, pair + " metrics", r.a.result.image,
                                          r.b.result.image, chordChange, delta));
            if (exactModel)
                rows.push_back(stressStopAgainst(c.name, pair + " pdepth vs closed form",
                                                 {{a, &r.a.result.image}, {b, &r.b.result.image}},
                                                 stopForm, chordChange, delta, 1e-7));
        }
        if (exactModel)
            rows.push_back(stressAgainst(c.name, pair + " vs exact",
                                         {{a, &r.a.result.image}, {b, &r.b.result.image}},
                                         exactRgba, &bound));
        else {
            unbounded.emplace_back(a, std::move(r.a.result.image));
            unbounded.emplace_back(b, std::move(r.b.result.image));
        }
    }

    // ray-regular is exact only on constant fields; proj-gouraud has no bound.
    if (c.regularExact)
        rows.push_back(stressAgainst(c.name, "regular vs exact",
                                     {{"ray-regular", &others[0].second.image}}, exactRgba,
                                     &bound));
    else
        unbounded.emplace_back("ray-regular", std::move(others[0].second.image));
    unbounded.emplace_back("proj-gouraud", std::move(others[1].second.image));

    // ray-exact itself against the closed form (float64 geometry: δ = 1e-12 of the diagonal).
    if (c.checkStop && c.regularExact)
        rows.push_back(stressStopAgainst(c.name, "regular pdepth vs closed form",
                                         {{"ray-regular", &others[0].second.image}}, stopForm,
                                         chordChange, delta, 1e-7));
    if (c.checkStop && c.closedFormField)
        rows.push_back(stressStopAgainst(
            c.name, "exact pdepth vs closed form", {{"ray-exact", &exact.image}}, stopForm,
            stressChordChange(c, 1e-12 * diagonal), 1e-12 * diagonal, 1e-9));
    if (c.closedFormField) {
        const StressBound b64 = stressMakeBound(c, 1e-6, 1e-12 * diagonal);
        rows.push_back(stressAgainst(c.name, "exact vs closed form", {{"ray-exact", &exact.image}},
                                     stressClosedForm(c), &b64));
    } else
        unbounded.emplace_back("ray-exact", exact.image);

    // Every render without a bound: no NaN or Inf in any channel; |ΔRGBA| against ray-exact
    // is reported, not judged.
    std::vector<std::pair<std::string, const LayeredImage*>> list;
    std::string names;
    for (const auto& [name, img] : unbounded) {
        list.emplace_back(name, &img);
        names += (names.empty() ? "" : ", ") + name;
    }
    StressRow finite = stressAgainst(c.name, "finite", list, exactRgba, nullptr);
    finite.detail = finite.nonFinite > 0 ? "NaN or Inf in an output channel"
                                         : "no bound, NaN/Inf only: " + names;
    rows.push_back(finite);
    return rows;
}

nlohmann::json toJson(const StressRow& row) {
    nlohmann::json j = {{"case", row.caseName},
                        {"check", row.check},
                        {"max_abs_rgba", row.maxAbs},
                        {"worst_pixel", {row.worstX, row.worstY}},
                        {"non_finite", row.nonFinite},
                        {"ties", row.ties},
                        {"verdict", stressVerdictName(row.verdict)},
                        {"detail", row.detail}};
    j["bound"] = row.bound >= 0 ? nlohmann::json(row.bound) : nlohmann::json(nullptr);
    if (!std::isfinite(row.maxAbs))
        j["max_abs_rgba"] = nullptr;
    return j;
}

StressSummary runStressSuite(const AlgorithmRegistry& registry,
                             const std::vector<StressCase>& cases, const StressOptions& options) {
    StressSummary s;
    s.cases = int64_t(cases.size());
    const auto start = std::chrono::steady_clock::now();
    for (const StressCase& c : cases) {
        const std::vector<StressRow> r = runStressCase(registry, c, options);
        bool ok = true;
        for (const StressRow& row : r) {
            ok = ok && row.verdict != StressVerdict::Fail;
            ++s.counts[stressVerdictName(row.verdict)];
        }
        s.failedCases += ok ? 0 : 1;
        auto [it, inserted] = s.families.emplace(c.family, ok);
        if (!inserted)
            it->second = it->second && ok;
        s.rows.insert(s.rows.end(), r.begin(), r.end());
    }
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return s;
}

nlohmann::json toJson(const StressSummary& s) {
    nlohmann::json rows = nlohmann::json::array();
    for (const StressRow& row : s.rows)
        rows.push_back(toJson(row));
    nlohmann::json families = nlohmann::json::object();
    for (const auto& [f, ok] : s.families)
        families[f] = ok;
    return {{"version", dvrxVersion()},
            {"quick", s.quick},
            {"cases", s.cases},
            {"failed_cases", s.failedCases},
            {"families", families},
            {"counts", s.counts},
            {"pass", s.pass()},
            {"seconds", s.seconds},
            {"rows", rows}};
}

} // namespace dvrx::crossval
