// The result viewer: A, B and A − B side by side, every layer of the result selectable, drawn
// client-side through the SPEC §7 colour maps, with colour bars, an exposure for colour
// images, hover values of every layer (like tev) and a pixel marker.

import { api } from './api.js';
import { paintScalar, paintColor, valueRange, drawColorBar, formatValue } from './colormaps.js';

const COLOR = ['R', 'G', 'B'];

/// Splits layer names into triplets (a.X, b.X, diff.X) and the rest.
function groupLayers(names) {
    const set = new Set(names);
    const suffixes = [];
    for (const n of names) {
        if (!n.startsWith('a.')) continue;
        const s = n.slice(2);
        if (set.has('b.' + s) && !suffixes.includes(s)) suffixes.push(s);
    }
    return suffixes;
}

export class Viewer {
    constructor(elements, onError) {
        this.el = elements; // {layer, colormap, exposure, exposureOut, panels: [{canvas, label, bar, min, max, marker}], hover, hoverPos}
        this.onError = onError;
        this.cache = new Map(); // `${rid}/${name}` → Promise<Float32Array>
        this.ranges = new Map(); // `${rid}/${names}/${map}` → [lo, hi]
        this.result = null;
        this.marked = null;
        this.onPixelClick = null;
        this.lastDrawMs = 0;
        this.drawn = Promise.resolve();
        this.allLayers = null; // Promise when every layer is being fetched
        this.el.layer.addEventListener('change', () => this.redraw());
        this.el.colormap.addEventListener('change', () => this.redraw());
        this.el.exposure.addEventListener('input', () => {
            this.el.exposureOut.textContent = Number(this.el.exposure.value).toFixed(1);
            this.redraw();
        });
        for (const panel of this.el.panels) {
            panel.canvas.addEventListener('mousemove', (e) => this.hover(e, panel.canvas));
            panel.canvas.addEventListener('click', (e) => {
                const p = this.pixelAt(e, panel.canvas);
                if (p && this.onPixelClick) this.onPixelClick(p.x, p.y);
            });
        }
    }

    /// Shows a new result: fills the layer list, draws the first view, then fetches every
    /// layer in the background for hover values and instant layer switches.
    async show(result, preferLayer) {
        this.result = result;
        this.marked = null;
        this.el.hover.textContent = 'Hover an image to read every layer\'s value there.';
        this.el.hoverPos.textContent = '';
        delete this.el.hover.dataset.pixel;
        this.names = (result.layer_info || []).map((l) => l.name);
        if (this.names.length === 0 && result.channels) this.names = result.channels.slice();
        this.info = new Map((result.layer_info || []).map((l) => [l.name, l]));
        const suffixes = groupLayers(this.names);
        const select = this.el.layer;
        const previous = preferLayer || select.value;
        select.innerHTML = '';
        const triplets = document.createElement('optgroup');
        triplets.label = 'a | b | a − b';
        const hasColor = COLOR.every((c) => suffixes.includes(c));
        if (hasColor) triplets.append(new Option('image (R, G, B)', 'rgb'));
        for (const s of suffixes)
            if (!(hasColor && COLOR.includes(s))) triplets.append(new Option(s, 'triplet:' + s));
        select.append(triplets);
        const singles = document.createElement('optgroup');
        singles.label = 'single layers';
        for (const n of this.names) singles.append(new Option(n, 'layer:' + n));
        select.append(singles);
        const values = [...select.options].map((o) => o.value);
        select.value = values.includes(previous) ? previous : values[0];
        for (const panel of this.el.panels) panel.marker.hidden = true;
        await this.redraw();
        // Fetch every layer once, lazily, after the first image is on screen.
        this.allLayers = Promise.all(this.names.map((n) => this.fetchLayer(n))).catch((e) => {
            this.onError(e);
        });
    }

    /// Starts fetching layers of a result before its JSON is in (the colour image of a run).
    prefetch(rid, names) {
        for (const n of names) this.fetchLayer(n, rid).catch(() => {});
    }

    fetchLayer(name, rid = this.result.id) {
        const key = `${rid}/${name}`;
        if (!this.cache.has(key)) {
            const p = api.layer(rid, name);
            p.then((a) => { p.settled = a; }, () => this.cache.delete(key));
            this.cache.set(key, p);
        }
        return this.cache.get(key);
    }

    /// What each panel shows for the current selection: [{title, names, kind}] with kind
    /// 'color' | 'color-diff' | 'scalar'.
    panelsFor(value) {
        if (value === 'rgb')
            return [
                { title: `a: ${this.result.a} (R, G, B)`, names: COLOR.map((c) => 'a.' + c), kind: 'color' },
                { title: `b: ${this.result.b} (R, G, B)`, names: COLOR.map((c) => 'b.' + c), kind: 'color' },
                { title: '|a − b| (R, G, B)', names: COLOR.map((c) => 'diff.' + c), kind: 'color-diff' },
            ];
        if (value.startsWith('triplet:')) {
            const s = value.slice(8);
            const third = this.names.includes('diff.' + s) ? ['diff.' + s] : [];
            return [
                { title: `a.${s} (${this.result.a})`, names: ['a.' + s], kind: 'scalar', group: 'ab' },
                { title: `b.${s} (${this.result.b})`, names: ['b.' + s], kind: 'scalar', group: 'ab' },
                third.length ? { title: `diff.${s} (a − b)`, names: third, kind: 'scalar' } : null,
            ];
        }
        const n = value.slice(6);
        return [{ title: n, names: [n], kind: 'scalar' }, null, null];
    }

    mapFor(name) {
        const chosen = this.el.colormap.value;
        if (chosen !== 'auto') return chosen;
        return name.startsWith('diff.') ? 'diverging' : 'rainbow';
    }

    /// Draws the selection. Uses cached layers when present (a switch on a cached result
    /// costs only the painting).
    redraw() {
        if (!this.result) return Promise.resolve();
        const t0 = performance.now();
        const value = this.el.layer.value;
        const specs = this.panelsFor(value);
        const needed = specs.filter(Boolean).flatMap((s) => s.names);
        this.drawn = Promise.all(needed.map((n) => this.fetchLayer(n)))
            .then((arrays) => {
                if (this.el.layer.value !== value) return; // a newer selection won
                const byName = new Map(needed.map((n, i) => [n, arrays[i]]));
                this.paint(specs, byName);
                this.lastDrawMs = performance.now() - t0;
                this.el.layer.dataset.drawMs = this.lastDrawMs.toFixed(1);
            })
            .catch((e) => this.onError(e));
        return this.drawn;
    }

    paint(specs, byName) {
        const W = this.result.width, H = this.result.height;
        const gain = Math.pow(2, Number(this.el.exposure.value));
        // a and b of a metric share one range, so their colours compare.
        const abMap = specs[0] && specs[0].kind === 'scalar' ? this.mapFor(specs[0].names[0]) : 'rainbow';
        const abRange = specs[0] && specs[0].group === 'ab'
            ? this.range([specs[0].names[0], specs[1].names[0]], byName, abMap) : null;
        specs.forEach((spec, i) => {
            const panel = this.el.panels[i];
            panel.box.hidden = !spec;
            if (!spec) return;
            const canvas = panel.canvas;
            if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
            const ctx = canvas.getContext('2d');
            if (!panel.image || panel.image.width !== W || panel.image.height !== H) panel.image = ctx.createImageData(W, H);
            const img = panel.image;
            panel.label.textContent = spec.title;
            if (spec.kind === 'scalar') {
                const name = spec.names[0];
                const values = byName.get(name);
                if (values.length !== W * H) throw new Error(`layer ${name}: ${values.length} values, expected ${W}×${H}`);
                const map = this.mapFor(name);
                const [lo, hi] = spec.group === 'ab' ? abRange : this.range([name], byName, map);
                paintScalar(img, values, map, lo, hi);
                drawColorBar(panel.bar, map);
                panel.min.textContent = formatValue(lo);
                panel.max.textContent = formatValue(hi);
                panel.mapName.textContent = map;
            } else {
                const [r, g, b] = spec.names.map((n) => byName.get(n));
                // |a − b| is small: scaled so that its largest value is white (times the exposure).
                let scale = 1;
                if (spec.kind === 'color-diff') {
                    const hi = this.range(spec.names, byName, 'diverging')[1];
                    scale = hi > 0 && hi < 1 ? 1 / hi : 1;
                }
                paintColor(img, r, g, b, gain * scale, spec.kind === 'color-diff');
                drawColorBar(panel.bar, 'srgb');
                panel.min.textContent = '0';
                panel.max.textContent = formatValue(1 / (gain * scale));
                panel.mapName.textContent = scale !== 1
                    ? `sRGB, |a − b| ×${formatValue(+scale.toPrecision(3))} (its max is white), exposure ×${formatValue(gain)}`
                    : `sRGB, exposure ×${formatValue(gain)}`;
            }
            ctx.putImageData(img, 0, 0);
            canvas.dataset.layers = spec.names.join(',');
        });
        this.placeMarkers();
    }

    /// The colour-map range of some layers, computed once per result.
    range(names, byName, map) {
        const key = `${this.result.id}/${names.join('+')}/${map}`;
        if (!this.ranges.has(key)) this.ranges.set(key, valueRange(names.map((n) => byName.get(n)), map));
        return this.ranges.get(key);
    }

    pixelAt(event, canvas) {
        if (!this.result) return null;
        const rect = canvas.getBoundingClientRect();
        const x = Math.floor(((event.clientX - rect.left) / rect.width) * this.result.width);
        const y = Math.floor(((event.clientY - rect.top) / rect.height) * this.result.height);
        if (x < 0 || y < 0 || x >= this.result.width || y >= this.result.height) return null;
        return { x, y };
    }

    hover(event, canvas) {
        const p = this.pixelAt(event, canvas);
        if (p) this.showValues(p.x, p.y);
    }

    /// Every layer's value at (x, y), from the cached float arrays (or the server's /pixel while
    /// they are still arriving).
    async showValues(x, y) {
        if (!this.result) return;
        const rid = this.result.id;
        this.el.hoverPos.textContent = `pixel (${x}, ${y})`;
        const i = y * this.result.width + x;
        const values = {};
        let complete = true;
        for (const n of this.names) {
            const p = this.cache.get(`${rid}/${n}`);
            if (p && p.settled) values[n] = p.settled[i];
            else complete = false;
        }
        if (!complete) {
            try {
                await Promise.all(this.names.map((n) => this.fetchLayer(n)));
            } catch (e) {
                // Fall back to the server's own lookup of every layer at the pixel.
                this.renderValues(x, y, (await api.pixel(rid, x, y)).values);
                return;
            }
            if (this.result.id !== rid) return;
            for (const n of this.names) {
                const p = this.cache.get(`${rid}/${n}`);
                if (p && p.settled) values[n] = p.settled[i];
            }
        }
        this.renderValues(x, y, values);
    }

    renderValues(x, y, values) {
        const names = this.names;
        const suffixes = groupLayers(names);
        const rows = [];
        rows.push(`<tr><th>layer</th><th>a</th><th>b</th><th>a − b</th></tr>`);
        const used = new Set();
        for (const s of suffixes) {
            const a = 'a.' + s, b = 'b.' + s, d = 'diff.' + s;
            [a, b, d].forEach((n) => used.add(n));
            rows.push(`<tr><td>${s}</td><td data-layer="${a}">${formatValue(values[a])}</td>` +
                `<td data-layer="${b}">${formatValue(values[b])}</td>` +
                `<td data-layer="${d}">${names.includes(d) ? formatValue(values[d]) : ''}</td></tr>`);
        }
        for (const n of names) {
            if (used.has(n)) continue;
            rows.push(`<tr><td>${n}</td><td colspan="3" data-layer="${n}">${formatValue(values[n])}</td></tr>`);
        }
        this.el.hover.innerHTML = `<table class="values">${rows.join('')}</table>`;
        this.el.hover.dataset.pixel = `${x},${y}`;
    }

    /// Marks a pixel on every panel (after a click or a jump to a max).
    mark(x, y) {
        this.marked = { x, y };
        this.placeMarkers();
    }

    placeMarkers() {
        for (const panel of this.el.panels) {
            if (!this.marked || !this.result) { panel.marker.hidden = true; continue; }
            const fx = (this.marked.x + 0.5) / this.result.width;
            const fy = (this.marked.y + 0.5) / this.result.height;
            panel.marker.style.left = `${fx * 100}%`;
            panel.marker.style.top = `${fy * 100}%`;
            panel.marker.hidden = false;
        }
    }

    /// Selects the view that shows a summary channel (diff.R → the colour image, diff.X → X).
    selectChannel(channel) {
        const s = channel.replace(/^(a|b|diff)\./, '');
        let value = COLOR.includes(s) ? 'rgb' : 'triplet:' + s;
        const values = [...this.el.layer.options].map((o) => o.value);
        if (!values.includes(value)) value = 'layer:' + channel;
        if (!values.includes(value)) return this.drawn;
        this.el.layer.value = value;
        return this.redraw();
    }
}
