#pragma once
/// \file judge.h
/// An outside renderer's image judged against dvrx's exact reference (SPEC §11, `dvrx judge`):
/// the image error before any fit (RMS, max, PSNR, SSIM, FLIP), the systematic difference
/// named by fitting the conventions renderers most often differ in (a sub-pixel shift of the
/// pixel grid, a vertical flip, straight alpha, an sRGB or gamma encoding, an opacity unit
/// distance off by a factor, a Riemann sum at step h), the residual after that fit, and the
/// residual explained with the reference's data-level layers (chord length, cells crossed,
/// threshold depth, TF steepness, grazing rays, silhouette pixels). docs/judge.md derives every
/// fit and defines every layer.

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "core/layered_image.h"
#include "crossval/image_compare.h"
#include "io/outside_image.h"
#include "io/scene.h"

namespace dvrx::crossval {

/// The outside image as judged: premultiplied linear RGBA, planar, row 0 the top row (SPEC §3),
/// after the decoding the user asked for (io/outside_image.h reads files into this).
struct JudgedImage {
    std::string name; ///< the file (or "array" from Python), for messages and the report
    int width = 0, height = 0;
    std::array<std::vector<float>, 4> rgba;
    /// False for an RGB image composited over `background` (A then holds 1): the judge compares
    /// composited colour, and the fits that need opacity use luminance instead.
    bool hasAlpha = true;
};

/// An image read by io/outside_image.h, to be judged under `name`.
JudgedImage judgedImage(OutsideImage image, const std::string& name);

/// InputError naming both sizes when `test` is not the scene's image size (judge() checks it
/// too; a front end calls this first, so that nothing runs for a set of images one of which
/// is the wrong size).
void checkJudgedSize(const Scene& scene, const JudgedImage& test);

/// The conventions of SPEC §11, fitted. Defaults: none of them.
struct Conventions {
    glm::dvec2 shiftPx{0.0}; ///< the test's pixel (x, y) is the reference's ray at (x+dx, y+dy)
    bool flipY = false;
    bool straightAlpha = false;
    std::string encoding = "linear";  ///< "linear", "srgb" or "gamma"
    double gamma = 1.0;               ///< decode C = T^gamma ("srgb": 2.2 nominal)
    double unitDistanceFactor = 1.0;  ///< the test's σ is the scene's σ / k
    std::optional<double> sampleStep; ///< a left Riemann sum at this step (world units)
};

/// One step of the fit, as the report and the JSON list them.
struct FitStep {
    std::string convention; ///< "flip_y", "unit_distance_factor", "shift_px", ...
    std::string value;      ///< the fitted value, as text
    double rmsBefore = 0, rmsAfter = 0;
    bool accepted = false; ///< kept: it lowered the residual enough (docs/judge.md)
    int renders = 0;       ///< reference renders it took
};

/// The residual binned by one explanatory layer.
struct ExplanationBin {
    std::string label;     ///< "0.8 - 1.6", "grazing", "silhouette", ...
    double lo = 0, hi = 0; ///< the layer's value range of the bin (categories: the value)
    long long pixels = 0;
    double rms = 0;        ///< RMS over RGBA of the residual in the bin
    double errorShare = 0; ///< share of the image's squared residual
    double pixelShare = 0; ///< share of the image's pixels
};
struct Explanation {
    std::string layer;       ///< "ref.chord", "ref.ncells", ...
    std::string description; ///< one line: what the layer is
    std::vector<ExplanationBin> bins;
};

/// A pixel of the largest residual, with what the reference knows there.
struct WorstPixel {
    int x = 0, y = 0;
    double error = 0;       ///< RMS over RGBA of the residual after the fit
    double errorBefore = 0; ///< ... of test − reference before it
    std::array<float, 4> test{}, ref{};
    double chord = 0, ncells = 0, pdepth = 0, tfSteep = 0;
    bool grazing = false, silhouette = false;
    std::string probeCommand; ///< a ready `dvrx probe` line
};

struct JudgeRequest {
    std::string reference = "ray-exact";
    RenderOptions options; ///< threads, metrics, threshold ... (from the scene and the front end)
    bool fit = true;       ///< fit the conventions (false: the errors before a fit only)
    std::array<double, 3> background{0.0, 0.0, 0.0}; ///< SSIM and FLIP composite over it
    double pixelsPerDegree = 67.0;                   ///< FLIP's viewing condition
    /// Gate (idiff-style): fail when a given bound is exceeded. Unset bounds are not judged.
    std::optional<double> failRms, failFlip, failMaxAbs, failResidualRms;
    /// With failPercent: fail when more than this % of pixels have |Δ| > failPixel on any channel.
    std::optional<double> failPercent;
    double failPixel = 1e-6;
    int worstPixels = 10;
    /// The scene file and the options a `dvrx probe` line needs (worst pixels).
    std::string probeArgs;
    /// Called with one line per stage ("fitting the pixel shift: render 3 of at most 6").
    std::function<void(const std::string&)> log;
};

struct JudgeResult {
    std::string reference;
    std::string image;
    int width = 0, height = 0;
    /// ref.R … ref.A and the reference's layers (ref.ncells, ref.vdist, ref.first, ref.pdepth,
    /// ref.chord, ref.grazing, ref.tfsteep, ref.silhouette), test.*, diff.* (test − ref),
    /// abserr.*, relerr.*, ssim.R/G/B, flip.error, fit.* (the fitted model's image), resid.*
    /// (decoded test − fitted model).
    LayeredImage layers;
    std::vector<ChannelDiff> channels; ///< test against reference per channel, before any fit
    double rms = 0, maxAbs = 0, psnr = 0, ssim = 0, flip = 0; ///< before any fit (SPEC §11)
    Conventions conventions;
    std::vector<FitStep> fit;
    double residualRms = 0;
    std::vector<Explanation> explanation;
    std::string concentration; ///< "residual concentrated at silhouette pixels (…)" or ""
    std::vector<WorstPixel> worst;
    std::string summary; ///< the verdict sentence
    bool pass = true;
    std::vector<std::string> failures; ///< the gate's bounds that were exceeded
    double seconds = 0, referenceSeconds = 0;
    int renders = 0; ///< reference renders made for the fit
};

/// Judge one outside image against `request.reference` on `scene`. Throws InputError when the
/// image's size differs from the scene's (naming both sizes) or the reference is unknown.
JudgeResult judge(const AlgorithmRegistry& registry, const Scene& scene, const JudgedImage& test,
                  const JudgeRequest& request);

/// The JSON of SPEC §11: reference, rms, max_abs, psnr, ssim, flip, conventions {shift_px,
/// flip_y, straight_alpha, gamma, encoding, unit_distance_factor, sample_step}, residual_rms,
/// verdict, and more (docs/judge.md).
nlohmann::json toJson(const JudgeResult& result);

/// A left Riemann sum of the emission–absorption integral at step h along every pixel's ray
/// (samples at t_entry + k·h, σ and c held over [t_k, t_k + h] clipped at the exit): the model
/// of a plain sampling ray caster that the judge fits, RGBA planes. Not one of SPEC §4's
/// algorithms: a model of outside renderers (docs/judge.md).
std::array<std::vector<float>, 4> riemannSum(const Volume& volume, const Camera& camera,
                                             double step, int threads);

} // namespace dvrx::crossval
