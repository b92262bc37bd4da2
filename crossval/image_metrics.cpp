#include "crossval/image_metrics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"

namespace dvrx::crossval {

namespace {

/// One channel of an image in double precision, row-major width × height.
using Plane = std::vector<double>;
/// A 1D filter of 2r + 1 taps; tap k weighs the sample at offset k − r.
using Kernel = std::vector<double>;

/// How a filter reads past the image's edge.
enum class Border {
    Reflect,   ///< half-sample symmetric, … c b a | a b c …: scipy.ndimage's "reflect" (SSIM)
    Replicate, ///< the edge pixel repeated, … a a | a b c …: what LDR-FLIP pads with
};

/// Index `i` of a line of `n` samples, extended past its ends by `border`.
int borderIndex(int i, int n, Border border) {
    if (border == Border::Replicate)
        return std::clamp(i, 0, n - 1);
    // Reflection repeats with period 2n: 0 … n−1 forwards, then n−1 … 0 backwards.
    const int period = 2 * n;
    int m = i % period;
    if (m < 0)
        m += period;
    return m < n ? m : period - 1 - m;
}

std::string sizeText(int w, int h) {
    return std::to_string(w) + "x" + std::to_string(h);
}

/// out(x, y) = Σ_j ky[j] Σ_i kx[i] in(x + i − rx, y + j − ry): a separable correlation (the
/// kernels here are symmetric or used only through magnitudes, so it equals a convolution
/// where that matters), the image extended by `border`. One row per task, each sum in a fixed
/// order: the result does not depend on `threads`.
Plane filterSeparable(const Plane& in, int w, int h, const Kernel& kx, const Kernel& ky,
                      Border border, int threads) {
    const int rx = int(kx.size() / 2), ry = int(ky.size() / 2);
    Plane rows(in.size());
    // Horizontal pass, through a copy of the row extended by rx on each side.
    parallelFor(h, threads, [&](int64_t y) {
        std::vector<double> line(size_t(w) + 2 * size_t(rx));
        const double* src = &in[size_t(y) * size_t(w)];
        for (int x = -rx; x < w + rx; ++x)
            line[size_t(x + rx)] = src[borderIndex(x, w, border)];
        double* dst = &rows[size_t(y) * size_t(w)];
        for (int x = 0; x < w; ++x) {
            double s = 0.0;
            for (size_t i = 0; i < kx.size(); ++i)
                s += kx[i] * line[size_t(x) + i];
            dst[x] = s;
        }
    });
    // Vertical pass: output row y from rows y − ry … y + ry of the horizontal pass.
    Plane out(in.size(), 0.0);
    parallelFor(h, threads, [&](int64_t y) {
        double* dst = &out[size_t(y) * size_t(w)];
        for (size_t j = 0; j < ky.size(); ++j) {
            const int sy = borderIndex(int(y) + int(j) - ry, h, border);
            const double* src = &rows[size_t(sy) * size_t(w)];
            const double k = ky[j];
            for (int x = 0; x < w; ++x)
                dst[x] += k * src[x];
        }
    });
    return out;
}

/// exp(−x²/(2σ²)) for x = −radius … radius, normalised to sum 1 (scipy's _gaussian_kernel1d).
Kernel gaussianKernel(double sigma, int radius) {
    Kernel k(size_t(2 * radius + 1));
    double sum = 0.0;
    for (int x = -radius; x <= radius; ++x)
        sum += k[size_t(x + radius)] = std::exp(-0.5 * double(x) * double(x) / (sigma * sigma));
    for (double& v : k)
        v /= sum;
    return k;
}

/// Each channel holds width × height values and both images have the same size.
void requireSameSize(const RgbImage& a, const RgbImage& b, const std::string& metric) {
    for (const RgbImage* img : {&a, &b}) {
        if (img->width <= 0 || img->height <= 0)
            throw InputError("", metric, sizeText(img->width, img->height), "empty image");
        for (const std::vector<float>& c : img->c)
            if (c.size() != size_t(img->width) * size_t(img->height))
                throw InputError("", metric, std::to_string(c.size()) + " values",
                                 "a channel of a " + sizeText(img->width, img->height) +
                                     " image must hold width x height values");
    }
    if (a.width != b.width || a.height != b.height)
        throw InputError("", metric,
                         sizeText(a.width, a.height) + " vs " + sizeText(b.width, b.height),
                         "the two images must have the same size");
}

Plane toPlane(const std::vector<float>& c) {
    return Plane(c.begin(), c.end());
}

} // namespace

RgbImage compositeOver(const LayeredImage& img, const std::string& prefix,
                       std::array<double, 3> background) {
    const std::vector<float>* rgba[4] = {};
    for (int c = 0; c < 4; ++c) {
        const std::string name = prefix + "RGBA"[c];
        rgba[c] = img.find(name);
        if (!rgba[c])
            throw InputError("", "channel", name, "not in the image (compositing needs RGBA)");
    }
    RgbImage out;
    out.width = img.width();
    out.height = img.height();
    const size_t n = img.pixelCount();
    for (auto& c : out.c)
        c.resize(n);
    // Premultiplied colour over the background in linear light, as io/png_preview.cpp does.
    for (size_t i = 0; i < n; ++i) {
        const double a = (*rgba[3])[i];
        const double alpha = std::isfinite(a) ? std::clamp(a, 0.0, 1.0) : 0.0;
        for (int c = 0; c < 3; ++c) {
            const double v = double((*rgba[c])[i]) + (1.0 - alpha) * background[size_t(c)];
            out.c[size_t(c)][i] = v > 0.0 ? float(std::min(v, 1.0)) : 0.0f; // NaN → 0
        }
    }
    return out;
}

// --- SSIM ---------------------------------------------------------------------------------

SsimResult ssim(const RgbImage& a, const RgbImage& b, int threads) {
    requireSameSize(a, b, "ssim");
    const int w = a.width, h = a.height;
    constexpr int kWindow = 2 * kSsimRadius + 1;
    if (w < kWindow || h < kWindow)
        throw InputError("", "ssim", sizeText(w, h),
                         "SSIM needs an image of at least 11x11 pixels (its window)");
    // The constants of Wang et al. 2004 (those of their experiments, and the common default):
    // K1 = 0.01, K2 = 0.03, dynamic range L = 1 (display colour in [0, 1]).
    constexpr double kK1 = 0.01, kK2 = 0.03, kRange = 1.0;
    constexpr double c1 = (kK1 * kRange) * (kK1 * kRange), c2 = (kK2 * kRange) * (kK2 * kRange);
    const Kernel g = gaussianKernel(kSsimSigma, kSsimRadius);
    const size_t n = size_t(w) * size_t(h);
    auto window = [&](const Plane& p) {
        return filterSeparable(p, w, h, g, g, Border::Reflect, threads);
    };

    SsimResult r;
    for (size_t c = 0; c < 3; ++c) {
        // Local (Gaussian-weighted) means, variances and covariance, population form.
        const Plane x = toPlane(a.c[c]), y = toPlane(b.c[c]);
        Plane xx(n), yy(n), xy(n);
        for (size_t i = 0; i < n; ++i) {
            xx[i] = x[i] * x[i];
            yy[i] = y[i] * y[i];
            xy[i] = x[i] * y[i];
        }
        const Plane mx = window(x), my = window(y);
        const Plane mxx = window(xx), myy = window(yy), mxy = window(xy);
        std::vector<float>& map = r.map[c];
        map.resize(n);
        for (size_t i = 0; i < n; ++i) {
            const double vx = mxx[i] - mx[i] * mx[i], vy = myy[i] - my[i] * my[i];
            const double vxy = mxy[i] - mx[i] * my[i];
            const double num = (2.0 * mx[i] * my[i] + c1) * (2.0 * vxy + c2);
            const double den = (mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2);
            map[i] = float(num / den);
        }
        // The mean leaves out the kSsimRadius pixels at each side (scikit-image's crop).
        double sum = 0.0;
        for (int py = kSsimRadius; py < h - kSsimRadius; ++py)
            for (int px = kSsimRadius; px < w - kSsimRadius; ++px)
                sum += double(map[size_t(py) * size_t(w) + size_t(px)]);
        r.mean[c] = sum / (double(w - 2 * kSsimRadius) * double(h - 2 * kSsimRadius));
    }
    r.meanAll = (r.mean[0] + r.mean[1] + r.mean[2]) / 3.0;
    return r;
}

// --- LDR-FLIP ------------------------------------------------------------------------------
//
// Andersson, Nilsson, Akenine-Möller, Oskarsson, Åström, Fairchild: "FLIP: A Difference
// Evaluator for Alternating Images", Proc. ACM Comput. Graph. Interact. Tech. 3(2), 2020 (HPG).
// The steps are named as in the paper (colour pipeline: spatial filtering, perceptually uniform
// colour space, colour metric; feature pipeline; final error). Every constant below is the
// paper's and was also checked against the authors' reference implementation (NVlabs/flip,
// LDR-FLIP), whose numbers dvrx's should reproduce.

namespace {

/// Linear sRGB → CIE XYZ (D65): the sRGB primaries (IEC 61966-2-1) in the exact rational form
/// the FLIP reference implementation uses. Its row sums are the D65 white (Xn, Yn, Zn) that
/// YCxCz and CIELAB are normalised by (0.950428545, 1, 1.088900371 there).
constexpr double kRgbToXyz[3][3] = {
    {10135552.0 / 24577794.0, 8788810.0 / 24577794.0, 4435075.0 / 24577794.0},
    {2613072.0 / 12288897.0, 8788810.0 / 12288897.0, 887015.0 / 12288897.0},
    {1425312.0 / 73733382.0, 8788810.0 / 73733382.0, 70074185.0 / 73733382.0}};

struct ColourSpaces {
    double white[3];       ///< Xn, Yn, Zn: the row sums of kRgbToXyz
    double xyzToRgb[3][3]; ///< the inverse of kRgbToXyz
};

const ColourSpaces& colourSpaces() {
    static const ColourSpaces s = [] {
        ColourSpaces cs{};
        const auto& m = kRgbToXyz;
        for (int i = 0; i < 3; ++i)
            cs.white[i] = m[i][0] + m[i][1] + m[i][2];
        // Inverse by cofactors (the reference rounds the same inverse to 9 digits).
        const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                const int r0 = (j + 1) % 3, r1 = (j + 2) % 3, c0 = (i + 1) % 3, c1 = (i + 2) % 3;
                cs.xyzToRgb[i][j] = (m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]) / det;
            }
        return cs;
    }();
    return s;
}

void mul3(const double m[3][3], const double in[3], double out[3]) {
    for (int i = 0; i < 3; ++i)
        out[i] = m[i][0] * in[0] + m[i][1] * in[1] + m[i][2] * in[2];
}

/// Linear RGB → YCxCz (colour pipeline, spatial filtering: the paper's opponent space, CIELAB
/// with its cube root left out): Y = 116·Y/Yn − 16, Cx = 500·(X/Xn − Y/Yn), Cz = 200·(Y/Yn − Z/Zn).
void rgbToYcxcz(const double rgb[3], double out[3]) {
    const ColourSpaces& cs = colourSpaces();
    double xyz[3];
    mul3(kRgbToXyz, rgb, xyz);
    const double x = xyz[0] / cs.white[0], y = xyz[1] / cs.white[1], z = xyz[2] / cs.white[2];
    out[0] = 116.0 * y - 16.0;
    out[1] = 500.0 * (x - y);
    out[2] = 200.0 * (y - z);
}

/// YCxCz → linear RGB (the inverse of rgbToYcxcz).
void ycxczToRgb(const double in[3], double rgb[3]) {
    const ColourSpaces& cs = colourSpaces();
    const double y = (in[0] + 16.0) / 116.0;
    const double xyz[3] = {(y + in[1] / 500.0) * cs.white[0], y * cs.white[1],
                           (y - in[2] / 200.0) * cs.white[2]};
    mul3(cs.xyzToRgb, xyz, rgb);
}

/// Linear RGB → Hunt-adjusted CIELAB (perceptually uniform colour space): CIE 1976 L*a*b* (δ =
/// 6/29; f(t) = t^(1/3) above δ³, else t/(3δ²) + 4/29), then a* and b* scaled by 0.01·L* (the Hunt
/// effect: chroma is seen weaker at low luminance).
void rgbToHuntLab(const double rgb[3], double out[3]) {
    const ColourSpaces& cs = colourSpaces();
    constexpr double kDelta = 6.0 / 29.0;
    auto f = [](double t) {
        return t > kDelta * kDelta * kDelta ? std::cbrt(t)
                                            : t / (3.0 * kDelta * kDelta) + 4.0 / 29.0;
    };
    double xyz[3];
    mul3(kRgbToXyz, rgb, xyz);
    const double fx = f(xyz[0] / cs.white[0]), fy = f(xyz[1] / cs.white[1]);
    const double fz = f(xyz[2] / cs.white[2]);
    const double L = 116.0 * fy - 16.0;
    out[0] = L;
    out[1] = 0.01 * L * 500.0 * (fx - fy);
    out[2] = 0.01 * L * 200.0 * (fy - fz);
}

/// HyAB (colour metric; the paper takes it from Abasi, Amani Tehran & Fairchild 2020): |ΔL| + ‖(Δa,
/// Δb)‖.
double hyab(const double p[3], const double q[3]) {
    const double da = p[1] - q[1], db = p[2] - q[2];
    return std::abs(p[0] - q[0]) + std::sqrt(da * da + db * db);
}

// Colour metric: exponent q_c = 0.7; the redistribution's knee at p_c·c_max is mapped to
// p_t = 0.95 (errors below it spread over [0, 0.95), the rest compressed into [0.95, 1]).
constexpr double kQc = 0.7, kPc = 0.4, kPt = 0.95;
// Feature pipeline: exponent q_f = 0.5; w = 0.082° is the peak-to-trough width (two standard
// deviations) of the human edge detection filter.
constexpr double kQf = 0.5, kFeatureWidthDegrees = 0.082;

/// One term a·sqrt(π/b)·exp(−π²·r²/b) of a contrast sensitivity function in the spatial
/// domain (colour pipeline, spatial filtering; r in degrees of visual angle).
struct CsfTerm {
    double a, b;
};
// The paper's CSF parameters (a1, b1, a2, b2) per channel: achromatic (1, 0.0047, 0, 0),
// red-green (1, 0.0053, 0, 0), blue-yellow (34.1, 0.04, 13.5, 0.025): the first two are one
// Gaussian, the blue-yellow filter the sum of two (the reference sets b2 = 1e-5 where a2 = 0 to
// avoid dividing by 0; those terms are 0 either way and left out here).
constexpr CsfTerm kCsfA[] = {{1.0, 0.0047}};
constexpr CsfTerm kCsfRg[] = {{1.0, 0.0053}};
constexpr CsfTerm kCsfBy[] = {{34.1, 0.04}, {13.5, 0.025}};
constexpr double kCsfLargestB = 0.04; ///< the widest term: sets the common filter radius

/// The contrast-sensitivity filtering of one YCxCz channel (spatial filtering): the 2D kernel
/// Σ_j a_j·sqrt(π/b_j)·exp(−π²(x²+y²)/(b_j·ppd²)) on the (2r+1)² pixel square, normalised to sum
/// 1, applied with the edge pixels repeated. Each term is separable, so the kernel is applied as
/// one normalised separable Gaussian per term, weighted by that term's share of the 2D sum.
template <size_t N>
Plane csfFilter(const Plane& in, int w, int h, const CsfTerm (&terms)[N], double ppd, int radius,
                int threads) {
    Kernel kernels[N];
    double weights[N], total = 0.0;
    for (size_t j = 0; j < N; ++j) {
        const double b = terms[j].b;
        Kernel& k = kernels[j];
        k.resize(size_t(2 * radius + 1));
        double sum = 0.0;
        for (int x = -radius; x <= radius; ++x) {
            const double d = double(x) / ppd; // degrees
            sum += k[size_t(x + radius)] =
                std::exp(-std::numbers::pi * std::numbers::pi * d * d / b);
        }
        for (double& v : k)
            v /= sum;
        weights[j] = terms[j].a * std::sqrt(std::numbers::pi / b) * sum * sum; // the term's 2D sum
        total += weights[j];
    }
    Plane out = filterSeparable(in, w, h, kernels[0], kernels[0], Border::Replicate, threads);
    if (N == 1)
        return out;
    for (double& v : out)
        v *= weights[0] / total;
    for (size_t j = 1; j < N; ++j) {
        const Plane t =
            filterSeparable(in, w, h, kernels[j], kernels[j], Border::Replicate, threads);
        for (size_t i = 0; i < out.size(); ++i)
            out[i] += weights[j] / total * t[i];
    }
    return out;
}

/// The feature detectors' 1D kernels (feature pipeline): the first (edges) or second (points)
/// derivative of a Gaussian of σ = w/2·ppd pixels across, its positive weights normalised to sum 1
/// and its negative ones to −1, and the Gaussian itself (normalised to 1) along the other axis.
struct FeatureKernels {
    Kernel edge, point, smooth;
};

FeatureKernels featureKernels(double ppd, int radius) {
    const double sd = 0.5 * kFeatureWidthDegrees * ppd;
    FeatureKernels k;
    for (Kernel* kk : {&k.edge, &k.point, &k.smooth})
        kk->resize(size_t(2 * radius + 1));
    for (int x = -radius; x <= radius; ++x) {
        const double g = std::exp(-double(x) * double(x) / (2.0 * sd * sd));
        k.smooth[size_t(x + radius)] = g;
        k.edge[size_t(x + radius)] = -double(x) * g;
        k.point[size_t(x + radius)] = (double(x) * double(x) / (sd * sd) - 1.0) * g;
    }
    auto normalise = [](Kernel& kk) {
        double pos = 0.0, neg = 0.0;
        for (double v : kk)
            (v > 0 ? pos : neg) += v;
        for (double& v : kk)
            v = v > 0 ? v / pos : (v < 0 ? v / -neg : 0.0);
    };
    normalise(k.edge);
    normalise(k.point);
    double sum = 0.0;
    for (double v : k.smooth)
        sum += v;
    for (double& v : k.smooth)
        v /= sum;
    return k;
}

/// What FLIP keeps of one image: Hunt-adjusted L*a*b* of the filtered colour, and the magnitudes
/// of the edge and point responses of its achromatic channel.
struct FlipPrepared {
    std::array<Plane, 3> lab;
    Plane edges, points;
};

FlipPrepared prepareFlip(const RgbImage& img, double ppd, const FlipRadii& radii,
                         const FeatureKernels& fk, int threads) {
    const int w = img.width, h = img.height;
    const size_t n = size_t(w) * size_t(h);
    // 1. Linear RGB (clamped to the LDR range) → YCxCz.
    std::array<Plane, 3> opp;
    for (Plane& p : opp)
        p.resize(n);
    for (size_t i = 0; i < n; ++i) {
        double rgb[3], o[3];
        for (size_t c = 0; c < 3; ++c) {
            const double v = img.c[c][i];
            rgb[c] = v > 0.0 ? std::min(v, 1.0) : 0.0;
        }
        rgbToYcxcz(rgb, o);
        for (size_t c = 0; c < 3; ++c)
            opp[c][i] = o[c];
    }
    // 2. Colour pipeline: CSF filters per channel, back to linear RGB clamped to the unit cube
    //    (spatial filtering), then Hunt-adjusted L*a*b* (perceptually uniform colour space).
    const std::array<Plane, 3> filtered = {
        csfFilter(opp[0], w, h, kCsfA, ppd, radii.colour, threads),
        csfFilter(opp[1], w, h, kCsfRg, ppd, radii.colour, threads),
        csfFilter(opp[2], w, h, kCsfBy, ppd, radii.colour, threads)};
    FlipPrepared p;
    for (Plane& l : p.lab)
        l.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const double o[3] = {filtered[0][i], filtered[1][i], filtered[2][i]};
        double rgb[3], lab[3];
        ycxczToRgb(o, rgb);
        for (double& v : rgb)
            v = std::clamp(v, 0.0, 1.0);
        rgbToHuntLab(rgb, lab);
        for (size_t c = 0; c < 3; ++c)
            p.lab[c][i] = lab[c];
    }
    // 3. Feature pipeline on the unfiltered achromatic channel normalised to [0, 1]:
    //    (Y + 16)/116 = Y/Yn.
    Plane achromatic(n);
    for (size_t i = 0; i < n; ++i)
        achromatic[i] = (opp[0][i] + 16.0) / 116.0;
    auto magnitude = [&](const Kernel& d) {
        const Plane gx =
            filterSeparable(achromatic, w, h, d, fk.smooth, Border::Replicate, threads);
        const Plane gy =
            filterSeparable(achromatic, w, h, fk.smooth, d, Border::Replicate, threads);
        Plane m(n);
        for (size_t i = 0; i < n; ++i)
            m[i] = std::hypot(gx[i], gy[i]);
        return m;
    };
    p.edges = magnitude(fk.edge);
    p.points = magnitude(fk.point);
    return p;
}

} // namespace

FlipRadii flipRadii(double ppd) {
    FlipRadii r;
    // Spatial filtering: the CSF kernels cover 3 standard deviations of the widest term; a term
    // exp(−π²r²/b) has σ = sqrt(b/(2π²)) degrees.
    r.colour = int(std::ceil(
        3.0 * std::sqrt(kCsfLargestB / (2.0 * std::numbers::pi * std::numbers::pi)) * ppd));
    // Feature pipeline: 3 standard deviations of the feature Gaussian, σ = w/2 degrees.
    r.feature = int(std::ceil(3.0 * 0.5 * kFeatureWidthDegrees * ppd));
    return r;
}

FlipResult flip(const RgbImage& reference, const RgbImage& test, double pixelsPerDegree,
                int threads) {
    requireSameSize(reference, test, "flip");
    if (!(pixelsPerDegree > 0.0) || !std::isfinite(pixelsPerDegree))
        throw InputError("", "pixels_per_degree", std::to_string(pixelsPerDegree),
                         "must be a positive number");
    const int w = reference.width, h = reference.height;
    const size_t n = size_t(w) * size_t(h);
    const FlipRadii radii = flipRadii(pixelsPerDegree);
    const FeatureKernels fk = featureKernels(pixelsPerDegree, radii.feature);
    const FlipPrepared r = prepareFlip(reference, pixelsPerDegree, radii, fk, threads);
    const FlipPrepared t = prepareFlip(test, pixelsPerDegree, radii, fk, threads);

    // c_max (colour metric): the largest HyAB^q_c distance between two colours of the RGB cube in
    // Hunt-adjusted L*a*b*, that of pure green and pure blue.
    double green[3], blue[3];
    const double g[3] = {0.0, 1.0, 0.0}, b[3] = {0.0, 0.0, 1.0};
    rgbToHuntLab(g, green);
    rgbToHuntLab(b, blue);
    const double cmax = std::pow(hyab(green, blue), kQc);
    const double knee = kPc * cmax;

    FlipResult out;
    out.pixelsPerDegree = pixelsPerDegree;
    out.map.resize(n);
    parallelFor(h, threads, [&](int64_t y) {
        for (size_t i = size_t(y) * size_t(w); i < size_t(y + 1) * size_t(w); ++i) {
            // Colour error: HyAB^q_c, redistributed to [0, 1] (colour metric).
            const double lr[3] = {r.lab[0][i], r.lab[1][i], r.lab[2][i]};
            const double lt[3] = {t.lab[0][i], t.lab[1][i], t.lab[2][i]};
            const double e = std::pow(hyab(lr, lt), kQc);
            const double colour =
                e < knee ? kPt / knee * e : kPt + (e - knee) / (cmax - knee) * (1.0 - kPt);
            // Feature error: the larger edge or point difference, /√2 and ^q_f.
            const double df =
                std::max(std::abs(r.edges[i] - t.edges[i]), std::abs(r.points[i] - t.points[i]));
            const double feature = std::pow(df / std::numbers::sqrt2, kQf);
            // Final error: ΔE_c^(1 − ΔE_f), features raise the colour error towards 1.
            out.map[i] = float(std::pow(colour, 1.0 - feature));
        }
    });
    double sum = 0.0;
    for (float v : out.map)
        sum += double(v);
    out.mean = sum / double(n);
    return out;
}

} // namespace dvrx::crossval
