// dvrx.ssim, dvrx.flip: crossval/image_metrics.h on numpy images — (height, width, 4)
// premultiplied linear RGBA, composited over a background as `dvrx compare --image-metrics`
// does, then SSIM (Wang et al. 2004, scikit-image's borders) or LDR-FLIP (Andersson et al. 2020).

#include <cmath>

#include <pybind11/stl.h>

#include "crossval/image_metrics.h"
#include "python/py_common.h"

namespace dvrx::python {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

std::string shapeText(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d)
        s += (d ? ", " : "") + std::to_string(a.shape(d));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

/// A (height, width, 4) premultiplied RGBA array as the R, G, B, A channels of an image.
LayeredImage rgbaImage(const FloatArray& a, const std::string& field) {
    if (a.ndim() != 3 || a.shape(2) != 4 || a.shape(0) < 1 || a.shape(1) < 1)
        throw InputError("", field, shapeText(a),
                         "expected a (height, width, 4) premultiplied RGBA array");
    if (a.shape(0) > (1 << 20) || a.shape(1) > (1 << 20))
        throw InputError("", field, shapeText(a), "image too large");
    const int h = int(a.shape(0)), w = int(a.shape(1));
    LayeredImage img(w, h);
    const auto v = a.unchecked<3>();
    for (int c = 0; c < 4; ++c) {
        std::vector<float>& ch = img.addChannel(std::string(1, "RGBA"[c]));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                ch[size_t(y) * size_t(w) + size_t(x)] = v(y, x, c);
    }
    return img;
}

std::array<double, 3> backgroundArg(const py::object& bg) {
    std::vector<double> v;
    try {
        v = bg.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
    }
    if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
        throw InputError("", "background", py::repr(bg).cast<std::string>(),
                         "expected (r, g, b), finite numbers");
    return {v[0], v[1], v[2]};
}

/// Both images composited over the background; InputError naming `second` when the shapes
/// differ.
std::pair<crossval::RgbImage, crossval::RgbImage>
displayPair(const FloatArray& first, const FloatArray& second, const char* firstName,
            const char* secondName, const py::object& background) {
    const std::array<double, 3> bg = backgroundArg(background);
    const LayeredImage a = rgbaImage(first, firstName), b = rgbaImage(second, secondName);
    if (a.width() != b.width() || a.height() != b.height())
        throw InputError("", secondName, shapeText(second),
                         std::string("must have the shape of ") + firstName + " " +
                             shapeText(first));
    return {crossval::compositeOver(a, "", bg), crossval::compositeOver(b, "", bg)};
}

py::tuple ssimCall(const FloatArray& a, const FloatArray& b, const py::object& background,
                   int threads) {
    const auto [ia, ib] = displayPair(a, b, "a", "b", background);
    crossval::SsimResult r;
    {
        py::gil_scoped_release release;
        r = crossval::ssim(ia, ib, threads);
    }
    const int w = ia.width, h = ia.height;
    py::array_t<float> map({py::ssize_t(h), py::ssize_t(w), py::ssize_t(3)});
    auto m = map.mutable_unchecked<3>();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                m(y, x, c) = r.map[size_t(c)][size_t(y) * size_t(w) + size_t(x)];
    return py::make_tuple(r.meanAll, map);
}

py::tuple flipCall(const FloatArray& reference, const FloatArray& test,
                   const py::object& background, double pixelsPerDegree, int threads) {
    const auto [ir, it] = displayPair(reference, test, "reference", "test", background);
    crossval::FlipResult r;
    {
        py::gil_scoped_release release;
        r = crossval::flip(ir, it, pixelsPerDegree, threads);
    }
    const double mean = r.mean;
    return py::make_tuple(mean, ownedChannel(std::move(r.map), ir.width, ir.height));
}

} // namespace

void bindImageMetrics(py::module_& m) {
    m.def("ssim", &ssimCall, py::arg("a"), py::arg("b"), py::kw_only(),
          py::arg("background") = py::make_tuple(0.0, 0.0, 0.0), py::arg("threads") = 0, R"doc(
SSIM of two (height, width, 4) premultiplied linear RGBA images (e.g. Render.rgba), as
`dvrx compare --image-metrics ssim` computes it: both composited over `background` (linear
R, G, B) and clamped to [0, 1], then per channel Wang et al.'s SSIM with an 11x11 Gaussian
window of sigma 1.5, K1 0.01, K2 0.03, data range 1 — scikit-image's structural_similarity(...,
gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1.0, channel_axis=-1).
Returns (mean, map): the mean of the three channel means, each over the interior (5 pixels left
out at each side, as scikit-image crops), and the (height, width, 3) float32 map (at the border
the window reads the image mirrored, scipy's mode "reflect"). Images under 11x11: InputError.)doc");
    m.def("flip", &flipCall, py::arg("reference"), py::arg("test"), py::kw_only(),
          py::arg("background") = py::make_tuple(0.0, 0.0, 0.0),
          py::arg("pixels_per_degree") = crossval::kFlipDefaultPixelsPerDegree,
          py::arg("threads") = 0, R"doc(
LDR-FLIP (Andersson et al. 2020) of two (height, width, 4) premultiplied linear RGBA images, as
`dvrx compare --image-metrics flip` computes it: both composited over `background` and clamped to
[0, 1] (the linear colour that FLIP's sRGB decoding would give), seen at `pixels_per_degree`
(67: the paper's 0.7 m wide 4K monitor at 0.7 m). Returns (mean, map): the mean over every pixel
and the (height, width) float32 error map in [0, 1].)doc");
}

} // namespace dvrx::python
