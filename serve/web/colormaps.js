// Colour maps of SPEC §7, the same anchors as io/colormap.cpp (sRGB bytes at equal spacing over
// [0, 1], interpolated linearly in byte space), so the page and the PNG previews agree.

const ANCHORS = {
    // The paper's rainbow: HSV hue from 240° (blue) down to 0° (red).
    rainbow: [[0, 0, 255], [0, 255, 255], [0, 255, 0], [255, 255, 0], [255, 0, 0]],
    grey: [[0, 0, 0], [255, 255, 255]],
    // matplotlib's viridis at 16 equally spaced points.
    viridis: [
        [0x44, 0x01, 0x54], [0x48, 0x1a, 0x6c], [0x47, 0x2f, 0x7d], [0x41, 0x44, 0x87],
        [0x39, 0x56, 0x8c], [0x31, 0x68, 0x8e], [0x2a, 0x78, 0x8e], [0x23, 0x88, 0x8e],
        [0x1f, 0x98, 0x8b], [0x22, 0xa8, 0x84], [0x35, 0xb7, 0x79], [0x54, 0xc5, 0x68],
        [0x7a, 0xd1, 0x51], [0xa5, 0xdb, 0x36], [0xd2, 0xe2, 0x1b], [0xfd, 0xe7, 0x25]],
    // ColorBrewer RdBu reversed (blue negative, red positive), pure white at the centre.
    diverging: [
        [0x05, 0x30, 0x61], [0x21, 0x66, 0xac], [0x43, 0x93, 0xc3], [0x92, 0xc5, 0xde],
        [0xd1, 0xe5, 0xf0], [0xff, 0xff, 0xff], [0xfd, 0xdb, 0xc7], [0xf4, 0xa5, 0x82],
        [0xd6, 0x60, 0x4d], [0xb2, 0x18, 0x2b], [0x67, 0x00, 0x1f]],
};

export const MAP_NAMES = Object.keys(ANCHORS);

const lutCache = new Map();

/// A 256-entry RGB lookup table (Uint8Array of 768 bytes) for a map name.
export function lut(name) {
    if (lutCache.has(name)) return lutCache.get(name);
    const table = ANCHORS[name] || ANCHORS.grey;
    const out = new Uint8Array(256 * 3);
    for (let n = 0; n < 256; ++n) {
        const position = (n / 255) * (table.length - 1);
        const i = Math.min(Math.floor(position), table.length - 2);
        const t = position - i;
        for (let c = 0; c < 3; ++c)
            out[3 * n + c] = Math.round((1 - t) * table[i][c] + t * table[i + 1][c]);
    }
    lutCache.set(name, out);
    return out;
}

/// The range a map uses for some values: finite min/max, symmetric about 0 for the diverging
/// map, and [v, v + 1] for a constant layer (as io/png_preview.cpp does).
export function valueRange(arrays, mapName) {
    let lo = Infinity, hi = -Infinity;
    for (const values of arrays) {
        for (let i = 0; i < values.length; ++i) {
            const v = values[i];
            if (v < lo) lo = v;
            if (v > hi) hi = v;
        }
    }
    if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
    if (mapName === 'diverging') {
        const m = Math.max(Math.abs(lo), Math.abs(hi)) || 1;
        return [-m, m];
    }
    if (hi <= lo) hi = lo + 1;
    return [lo, hi];
}

const lut32Cache = new Map();

/// The LUT as packed RGBA words in the byte order of the platform (ImageData is RGBA bytes).
function lut32(name) {
    if (lut32Cache.has(name)) return lut32Cache.get(name);
    const table = lut(name);
    const out = new Uint32Array(256);
    const bytes = new Uint8Array(out.buffer);
    for (let n = 0; n < 256; ++n) {
        bytes[4 * n] = table[3 * n];
        bytes[4 * n + 1] = table[3 * n + 1];
        bytes[4 * n + 2] = table[3 * n + 2];
        bytes[4 * n + 3] = 255;
    }
    lut32Cache.set(name, out);
    return out;
}

/// Paints a float layer into an ImageData through a map over [lo, hi].
export function paintScalar(imageData, values, mapName, lo, hi) {
    const table = lut32(mapName);
    const px = new Uint32Array(imageData.data.buffer);
    const scale = 255 / (hi - lo);
    for (let i = 0; i < values.length; ++i) {
        const f = (values[i] - lo) * scale;
        px[i] = table[f > 0 ? (f < 255 ? (f + 0.5) | 0 : 255) : 0]; // NaN → 0
    }
}

function srgbByte(linear) {
    if (!(linear > 0)) return 0;
    if (linear >= 1) return 255;
    const s = linear <= 0.0031308 ? 12.92 * linear : 1.055 * Math.pow(linear, 1 / 2.4) - 0.055;
    return Math.round(255 * s);
}

const srgbLut = (() => {
    const t = new Uint8Array(4096);
    for (let i = 0; i < 4096; ++i) t[i] = srgbByte(i / 4095);
    return t;
})();

/// Paints premultiplied linear R, G, B over black with an exposure gain, sRGB-encoded (as tev
/// shows an EXR). With `absolute`, |v| is shown (for a − b).
export function paintColor(imageData, r, g, b, gain, absolute) {
    const px = imageData.data;
    const k = 4095 * gain;
    const code = (v) => {
        if (absolute && v < 0) v = -v;
        const c = v * k;
        return srgbLut[c > 0 ? (c < 4095 ? (c + 0.5) | 0 : 4095) : 0];
    };
    for (let i = 0, o = 0; i < r.length; ++i, o += 4) {
        px[o] = code(r[i]);
        px[o + 1] = code(g[i]);
        px[o + 2] = code(b[i]);
        px[o + 3] = 255;
    }
}

/// Draws a horizontal colour bar into a canvas (map name, or 'srgb' for a grey exposure ramp).
export function drawColorBar(canvas, mapName) {
    if (canvas.dataset.map === mapName) return;
    canvas.dataset.map = mapName;
    const ctx = canvas.getContext('2d');
    const w = canvas.width, h = canvas.height;
    const img = ctx.createImageData(w, h);
    const table = lut(mapName === 'srgb' ? 'grey' : mapName);
    for (let x = 0; x < w; ++x) {
        const f = x / (w - 1);
        const n = mapName === 'srgb' ? srgbByte(f) : Math.round(f * 255);
        const rgb = mapName === 'srgb' ? [n, n, n] : [table[3 * n], table[3 * n + 1], table[3 * n + 2]];
        for (let y = 0; y < h; ++y) {
            const o = 4 * (y * w + x);
            img.data[o] = rgb[0]; img.data[o + 1] = rgb[1]; img.data[o + 2] = rgb[2]; img.data[o + 3] = 255;
        }
    }
    ctx.putImageData(img, 0, 0);
}

/// A number for a label: short, but exact for small integers.
export function formatValue(v) {
    if (v === undefined || v === null) return '–';
    if (!Number.isFinite(v)) return String(v);
    if (Number.isInteger(v) && Math.abs(v) < 1e7) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(3);
    return v.toPrecision(5).replace(/(\.\d*?)0+$/, '$1').replace(/\.$/, '');
}
