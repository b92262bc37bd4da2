"""dvrx.ssim and dvrx.flip (crossval/image_metrics.h) against independent implementations.

SSIM: scikit-image's structural_similarity with Wang et al.'s window (gaussian_weights=True,
sigma=1.5, use_sample_covariance=False, data_range=1.0, channel_axis=-1) on real renders of
scenes/demo.json composited over a background — the means and the maps (interior and border) to
1e-4. FLIP: a second, direct implementation of LDR-FLIP written here in numpy/scipy from the paper
(full 2D kernels instead of dvrx's separable passes, scipy's borders): it checks the filtering, the
borders and the plumbing, not the reading of the paper (the authors' package is not installable
here; tests/crossval_image_metrics_test.cpp checks closed forms). Needs python3-skimage
(scripts/install-deps.sh test); skipped without it.
"""

from __future__ import annotations

import numpy as np
import pytest

import dvrx
from conftest import SCENES

metrics = pytest.importorskip("skimage.metrics")
ndimage = pytest.importorskip("scipy.ndimage")


@pytest.fixture(scope="module")
def renders():
    """Two algorithms of the demo scene (the scene's pair) at 96×80, premultiplied RGBA."""
    scene = dvrx.Scene.load(str(SCENES / "demo.json"), size=(96, 80))
    a, b = scene.compare
    return (dvrx.render(scene, a, metrics="none").rgba,
            dvrx.render(scene, b, metrics="none").rgba)


def composite(rgba: np.ndarray, background) -> np.ndarray:
    """Premultiplied RGBA over a background, clamped to [0, 1], rounded to float32 as dvrx
    stores it, returned as float64 (scikit-image then filters in float64)."""
    rgba = rgba.astype(np.float64)
    alpha = np.clip(np.nan_to_num(rgba[..., 3]), 0.0, 1.0)[..., None]
    out = rgba[..., :3] + (1.0 - alpha) * np.asarray(background, dtype=np.float64)
    return np.clip(np.nan_to_num(out), 0.0, 1.0).astype(np.float32).astype(np.float64)


def skimage_ssim(a: np.ndarray, b: np.ndarray):
    return metrics.structural_similarity(
        a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1.0,
        channel_axis=-1, full=True)


@pytest.mark.parametrize("shift", [0, 3])
@pytest.mark.parametrize("background", [(0.0, 0.0, 0.0), (0.2, 0.5, 0.9)])
def test_ssim_matches_scikit_image_on_renders(renders, background, shift):
    """The scene's pair (SSIM 0.9998: the algorithms nearly agree) and, for large differences
    on real content, b shifted by `shift` pixels."""
    a, b = renders
    b = np.ascontiguousarray(np.roll(b, shift, axis=1))
    mean, ssim_map = dvrx.ssim(a, b, background=background)
    assert ssim_map.shape == (80, 96, 3) and ssim_map.dtype == np.float32
    ref_mean, ref_map = skimage_ssim(composite(a, background), composite(b, background))
    assert ref_map.min() < (0.999 if shift == 0 else 0.5)  # not a trivial 1
    assert mean == pytest.approx(ref_mean, abs=1e-4)
    interior = (slice(5, -5), slice(5, -5))
    assert np.max(np.abs(ssim_map[interior] - ref_map[interior])) < 1e-4
    # The border too: both read the image mirrored there (scipy's "reflect").
    assert np.max(np.abs(ssim_map - ref_map)) < 1e-4
    # Per-channel means over the interior, as scikit-image averages them.
    per_channel = [ref_map[interior][..., c].mean() for c in range(3)]
    assert mean == pytest.approx(np.mean(per_channel), abs=1e-6)


def test_ssim_matches_scikit_image_on_noise():
    """Unrelated noise, odd sizes: large differences everywhere, the border included."""
    rng = np.random.default_rng(5)
    a = rng.random((23, 37, 4), dtype=np.float32)
    b = rng.random((23, 37, 4), dtype=np.float32)
    a[..., 3] = 1.0
    b[..., 3] = 1.0
    mean, ssim_map = dvrx.ssim(a, b)
    ref_mean, ref_map = skimage_ssim(composite(a, (0, 0, 0)), composite(b, (0, 0, 0)))
    assert mean == pytest.approx(ref_mean, abs=1e-6)
    assert np.max(np.abs(ssim_map - ref_map)) < 1e-5


def test_ssim_bad_input():
    img = np.zeros((16, 16, 4), dtype=np.float32)
    with pytest.raises(dvrx.InputError, match="height, width, 4"):
        dvrx.ssim(img[..., :3], img)
    with pytest.raises(dvrx.InputError) as e:
        dvrx.ssim(img, np.zeros((16, 17, 4), dtype=np.float32))
    assert e.value.field == "b"
    with pytest.raises(dvrx.InputError, match="11x11"):
        dvrx.ssim(img[:10], img[:10])
    with pytest.raises(dvrx.InputError) as e:
        dvrx.ssim(img, img, background=(0, 0))
    assert e.value.field == "background"


# --- LDR-FLIP, written again from the paper -------------------------------------------------

# Linear sRGB → XYZ (D65), the rational form of FLIP's reference implementation.
_M = np.array([[10135552 / 24577794, 8788810 / 24577794, 4435075 / 24577794],
               [2613072 / 12288897, 8788810 / 12288897, 887015 / 12288897],
               [1425312 / 73733382, 8788810 / 73733382, 70074185 / 73733382]])
_WHITE = _M.sum(axis=1)


def _ycxcz(rgb):
    t = rgb @ _M.T / _WHITE
    return np.stack([116 * t[..., 1] - 16, 500 * (t[..., 0] - t[..., 1]),
                     200 * (t[..., 1] - t[..., 2])], -1)


def _rgb_from_ycxcz(o):
    y = (o[..., 0] + 16) / 116
    xyz = np.stack([y + o[..., 1] / 500, y, y - o[..., 2] / 200], -1) * _WHITE
    return xyz @ np.linalg.inv(_M).T


def _hunt_lab(rgb):
    t = rgb @ _M.T / _WHITE
    d = 6 / 29
    f = np.where(t > d ** 3, np.cbrt(t), t / (3 * d * d) + 4 / 29)
    L = 116 * f[..., 1] - 16
    return np.stack([L, 0.01 * L * 500 * (f[..., 0] - f[..., 1]),
                     0.01 * L * 200 * (f[..., 1] - f[..., 2])], -1)


def _hyab(p, q):
    d = p - q
    return np.abs(d[..., 0]) + np.hypot(d[..., 1], d[..., 2])


def flip_numpy(ref, test, ppd=67.0):
    """LDR-FLIP of two linear RGB images in [0, 1] ((H, W, 3) float64), 2D kernels throughout."""
    r = int(np.ceil(3 * np.sqrt(0.04 / (2 * np.pi ** 2)) * ppd))
    x, y = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1))
    z = (x / ppd) ** 2 + (y / ppd) ** 2

    def csf(terms):
        s = sum(a * np.sqrt(np.pi / b) * np.exp(-np.pi ** 2 * z / b) for a, b in terms)
        return s / s.sum()

    kernels = [csf([(1, 0.0047)]), csf([(1, 0.0053)]), csf([(34.1, 0.04), (13.5, 0.025)])]
    sd = 0.5 * 0.082 * ppd
    rf = int(np.ceil(3 * sd))
    fx, fy = np.meshgrid(np.arange(-rf, rf + 1), np.arange(-rf, rf + 1))
    g = np.exp(-(fx ** 2 + fy ** 2) / (2 * sd * sd))
    detectors = []
    for k in (-fx * g, (fx ** 2 / (sd * sd) - 1) * g):
        detectors.append(np.where(k < 0, k / -k[k < 0].sum(), k / k[k > 0].sum()))

    def prepare(rgb):
        o = _ycxcz(rgb)
        filtered = np.stack([ndimage.correlate(o[..., c], kernels[c], mode="nearest")
                             for c in range(3)], -1)
        lab = _hunt_lab(np.clip(_rgb_from_ycxcz(filtered), 0, 1))
        achromatic = (o[..., 0] + 16) / 116
        features = [np.hypot(ndimage.correlate(achromatic, k, mode="nearest"),
                             ndimage.correlate(achromatic, k.T, mode="nearest"))
                    for k in detectors]
        return lab, features

    lab_r, (edge_r, point_r) = prepare(ref)
    lab_t, (edge_t, point_t) = prepare(test)
    cmax = _hyab(_hunt_lab(np.array([0.0, 1.0, 0.0])), _hunt_lab(np.array([0.0, 0.0, 1.0]))) ** 0.7
    knee = 0.4 * cmax
    e = _hyab(lab_r, lab_t) ** 0.7
    colour = np.where(e < knee, 0.95 / knee * e, 0.95 + (e - knee) / (cmax - knee) * 0.05)
    feature = (np.maximum(np.abs(edge_r - edge_t), np.abs(point_r - point_t)) / np.sqrt(2)) ** 0.5
    return colour ** (1 - feature)


@pytest.mark.parametrize("ppd", [67.0, 30.0])
def test_flip_matches_a_direct_implementation(renders, ppd):
    a, b = renders
    background = (0.1, 0.1, 0.1)
    mean, flip_map = dvrx.flip(a, b, background=background, pixels_per_degree=ppd)
    assert flip_map.shape == (80, 96) and flip_map.dtype == np.float32
    expected = flip_numpy(composite(a, background), composite(b, background), ppd)
    assert expected.mean() > 0.001  # the two algorithms differ
    assert np.max(np.abs(flip_map - expected)) < 1e-4
    assert mean == pytest.approx(expected.mean(), abs=1e-5)
    # Symmetric: the reference comes first only by convention in LDR-FLIP.
    mean_ba, map_ba = dvrx.flip(b, a, background=background, pixels_per_degree=ppd)
    assert np.array_equal(map_ba, flip_map)


def test_flip_black_against_white_and_bad_input():
    black = np.zeros((16, 20, 4), dtype=np.float32)
    black[..., 3] = 1.0
    white = np.ones((16, 20, 4), dtype=np.float32)
    mean, _ = dvrx.flip(black, white)
    assert mean == pytest.approx(0.96738, abs=2e-5)
    assert mean == pytest.approx(flip_numpy(np.zeros((16, 20, 3)), np.ones((16, 20, 3))).mean(),
                                 abs=1e-6)
    # Transparent black over a white background is white.
    assert dvrx.flip(white, np.zeros_like(white), background=(1, 1, 1))[0] == 0.0
    with pytest.raises(dvrx.InputError) as e:
        dvrx.flip(black, white, pixels_per_degree=-1)
    assert e.value.field == "pixels_per_degree"
    with pytest.raises(dvrx.InputError) as e:
        dvrx.flip(black, white[:, :19])
    assert e.value.field == "test"
