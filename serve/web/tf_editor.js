// Transfer-function editor: control points [v, r, g, b, σ] (SPEC §2) drawn over the volume's
// histogram. Drag a point to move it (v across, σ up), double-click to add one, select one to
// edit its colour and numbers, "remove" to delete it; or pick a server preset instead.

const PAD = { left: 34, right: 8, top: 8, bottom: 18 };
const HIT = 8; // px

function clamp(v, lo, hi) { return Math.min(hi, Math.max(lo, v)); }

function toHex(r, g, b) {
    const h = (x) => Math.round(clamp(x, 0, 1) * 255).toString(16).padStart(2, '0');
    return `#${h(r)}${h(g)}${h(b)}`;
}

function fromHex(hex) {
    return [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255);
}

/// The points form of a scene's transfer_function (alpha_points converted to σ as SPEC §2).
export function pointsOf(tf) {
    if (!tf) return null;
    if (Array.isArray(tf.points)) return tf.points.map((p) => p.slice(0, 5).map(Number));
    if (Array.isArray(tf.alpha_points)) {
        const d = tf.unit_distance || 1;
        return tf.alpha_points.map(([v, r, g, b, a]) => [v, r, g, b, -Math.log(1 - Math.min(a, 1 - 1e-12)) / d]);
    }
    return null;
}

export class TfEditor {
    constructor(el, onChange) {
        this.el = el; // {canvas, preset, sigmaMax, v, color, sigma, remove, reset, note}
        this.onChange = onChange;
        this.points = [[0, 0, 0, 0, 0], [255, 1, 1, 1, 0.5]];
        this.scenePoints = null;
        this.sceneTf = null;
        this.histogram = null;
        this.range = [0, 255];
        this.selected = -1;
        this.dragging = false;
        this.topForDrag = 1;
        this.dirty = false; // changed by the user since the dataset was chosen
        const c = el.canvas;
        c.addEventListener('pointerdown', (e) => this.down(e));
        c.addEventListener('pointermove', (e) => this.move(e));
        c.addEventListener('pointerup', (e) => this.up(e));
        c.addEventListener('dblclick', (e) => this.add(e));
        el.remove.addEventListener('click', () => this.removeSelected());
        el.reset.addEventListener('click', () => this.resetToScene());
        el.preset.addEventListener('change', () => { this.dirty = true; this.draw(); this.changed(); });
        el.sigmaMax.addEventListener('change', () => { if (this.el.preset.value) { this.dirty = true; this.changed(); } });
        for (const input of [el.v, el.sigma, el.color])
            input.addEventListener('change', () => this.editSelected());
    }

    setPresets(names) {
        const sel = this.el.preset;
        sel.innerHTML = '';
        sel.append(new Option('control points (editor)', ''));
        for (const n of names) sel.append(new Option(`preset: ${n}`, n));
    }

    /// A newly chosen dataset: its histogram, value range and TF.
    setDataset(info) {
        const h = info.histogram || {};
        this.histogram = Array.isArray(h.counts) ? h.counts : null;
        this.range = (h.range || info.value_range || [0, 255]).slice();
        const tf = info.scene && info.scene.transfer_function;
        this.sceneTf = tf || null;
        this.scenePoints = pointsOf(tf);
        this.el.preset.value = tf && tf.preset && [...this.el.preset.options].some((o) => o.value === tf.preset) ? tf.preset : '';
        if (tf && tf.sigma_max) this.el.sigmaMax.value = tf.sigma_max;
        this.points = this.scenePoints ? this.scenePoints.map((p) => p.slice())
            : [[this.range[0], 0, 0, 0, 0], [this.range[1], 1, 1, 1, 0.5]];
        this.dirty = false;
        this.selected = -1;
        this.syncInputs();
        this.draw();
    }

    resetToScene() {
        this.points = this.scenePoints ? this.scenePoints.map((p) => p.slice()) : this.points;
        this.el.preset.value = this.sceneTf && this.sceneTf.preset ? this.sceneTf.preset : '';
        this.dirty = false;
        this.selected = -1;
        this.syncInputs();
        this.draw();
        this.onChange();
    }

    /// The body's transfer_function, or undefined while the scene's own TF is unchanged.
    value() {
        if (!this.dirty) return undefined;
        const preset = this.el.preset.value;
        if (preset) {
            const out = { preset, range: this.range.slice() };
            const s = Number(this.el.sigmaMax.value);
            if (s > 0) out.sigma_max = s;
            return out;
        }
        return { points: this.points.map((p) => p.slice()) };
    }

    changed() { this.dirty = true; this.onChange(); }

    // Screen mapping --------------------------------------------------------------------------
    vRange() {
        let lo = this.range[0], hi = this.range[1];
        for (const p of this.points) { lo = Math.min(lo, p[0]); hi = Math.max(hi, p[0]); }
        return hi > lo ? [lo, hi] : [lo, lo + 1];
    }
    sigmaTop() {
        const m = Math.max(...this.points.map((p) => p[4]), 0);
        return m > 0 ? m * 1.25 : 1;
    }
    toScreen(p) {
        const c = this.el.canvas;
        const [lo, hi] = this.vRange();
        const w = c.width - PAD.left - PAD.right, h = c.height - PAD.top - PAD.bottom;
        return [PAD.left + ((p[0] - lo) / (hi - lo)) * w, PAD.top + h - (p[4] / this.topForDrag) * h];
    }
    fromScreen(x, y) {
        const c = this.el.canvas;
        const [lo, hi] = this.vRange();
        const w = c.width - PAD.left - PAD.right, h = c.height - PAD.top - PAD.bottom;
        return [lo + ((x - PAD.left) / w) * (hi - lo), Math.max(0, ((PAD.top + h - y) / h) * this.topForDrag)];
    }
    eventXY(e) {
        const r = this.el.canvas.getBoundingClientRect();
        return [((e.clientX - r.left) / r.width) * this.el.canvas.width, ((e.clientY - r.top) / r.height) * this.el.canvas.height];
    }
    hit(x, y) {
        let best = -1, bestD = HIT;
        this.points.forEach((p, i) => {
            const [sx, sy] = this.toScreen(p);
            const d = Math.hypot(sx - x, sy - y);
            if (d <= bestD) { best = i; bestD = d; }
        });
        return best;
    }

    // Interaction ---------------------------------------------------------------------------
    editable() { return !this.el.preset.value; }
    down(e) {
        if (!this.editable()) return;
        const [x, y] = this.eventXY(e);
        this.selected = this.hit(x, y);
        this.dragging = this.selected >= 0;
        if (this.dragging) this.el.canvas.setPointerCapture(e.pointerId);
        this.syncInputs();
        this.draw();
    }
    move(e) {
        if (!this.dragging) return;
        const [x, y] = this.eventXY(e);
        const [v, sigma] = this.fromScreen(x, y);
        const i = this.selected;
        const [lo, hi] = this.vRange();
        const left = i > 0 ? this.points[i - 1][0] : lo;
        const right = i < this.points.length - 1 ? this.points[i + 1][0] : hi;
        this.points[i][0] = Number(clamp(v, left, right).toPrecision(6));
        this.points[i][4] = Number(sigma.toPrecision(4));
        this.syncInputs();
        this.draw();
    }
    up(e) {
        if (!this.dragging) return;
        this.dragging = false;
        this.draw();
        this.changed();
    }
    add(e) {
        if (!this.editable()) return;
        const [x, y] = this.eventXY(e);
        if (this.hit(x, y) >= 0) return;
        const [v, sigma] = this.fromScreen(x, y);
        const color = this.colorAt(v);
        let i = this.points.findIndex((p) => p[0] > v);
        if (i < 0) i = this.points.length;
        this.points.splice(i, 0, [Number(v.toPrecision(6)), ...color, Number(sigma.toPrecision(4))]);
        this.selected = i;
        this.syncInputs();
        this.draw();
        this.changed();
    }
    removeSelected() {
        if (!this.editable() || this.selected < 0 || this.points.length <= 1) return;
        this.points.splice(this.selected, 1);
        this.selected = -1;
        this.syncInputs();
        this.draw();
        this.changed();
    }
    editSelected() {
        const i = this.selected;
        if (i < 0) return;
        const p = this.points[i];
        const v = Number(this.el.v.value), s = Number(this.el.sigma.value);
        if (Number.isFinite(v)) {
            const left = i > 0 ? this.points[i - 1][0] : -Infinity;
            const right = i < this.points.length - 1 ? this.points[i + 1][0] : Infinity;
            p[0] = clamp(v, left, right);
        }
        if (Number.isFinite(s) && s >= 0) p[4] = s;
        const [r, g, b] = fromHex(this.el.color.value);
        p[1] = r; p[2] = g; p[3] = b;
        this.syncInputs();
        this.draw();
        this.changed();
    }
    syncInputs() {
        const p = this.points[this.selected];
        for (const input of [this.el.v, this.el.sigma, this.el.color, this.el.remove]) input.disabled = !p;
        if (p) {
            this.el.v.value = p[0];
            this.el.sigma.value = p[4];
            this.el.color.value = toHex(p[1], p[2], p[3]);
        }
    }
    colorAt(v) {
        const pts = this.points;
        if (v <= pts[0][0]) return pts[0].slice(1, 4);
        for (let i = 1; i < pts.length; ++i) {
            if (v < pts[i][0]) {
                const t = (v - pts[i - 1][0]) / (pts[i][0] - pts[i - 1][0] || 1);
                return [1, 2, 3].map((c) => pts[i - 1][c] * (1 - t) + pts[i][c] * t);
            }
        }
        return pts[pts.length - 1].slice(1, 4);
    }

    // Drawing -------------------------------------------------------------------------------
    draw() {
        const c = this.el.canvas;
        const ctx = c.getContext('2d');
        if (!this.dragging) this.topForDrag = this.sigmaTop(); // keep the scale still while dragging
        const w = c.width - PAD.left - PAD.right, h = c.height - PAD.top - PAD.bottom;
        ctx.clearRect(0, 0, c.width, c.height);
        ctx.fillStyle = '#fafafa';
        ctx.fillRect(PAD.left, PAD.top, w, h);
        // Histogram (log counts) over the histogram's own range.
        if (this.histogram && this.histogram.length) {
            const [lo, hi] = this.vRange();
            const [hlo, hhi] = this.range;
            const maxLog = Math.log1p(Math.max(...this.histogram));
            ctx.fillStyle = '#d0d4da';
            const n = this.histogram.length;
            this.histogram.forEach((count, i) => {
                const v0 = hlo + ((hhi - hlo) * i) / n, v1 = hlo + ((hhi - hlo) * (i + 1)) / n;
                const x0 = PAD.left + ((v0 - lo) / (hi - lo)) * w, x1 = PAD.left + ((v1 - lo) / (hi - lo)) * w;
                const bh = maxLog > 0 ? (Math.log1p(count) / maxLog) * h : 0;
                ctx.fillRect(x0, PAD.top + h - bh, Math.max(1, x1 - x0 - 0.5), bh);
            });
        }
        // Axes labels.
        ctx.fillStyle = '#333';
        ctx.font = '10px sans-serif';
        const [lo, hi] = this.vRange();
        ctx.textAlign = 'left';
        ctx.fillText(String(+lo.toPrecision(4)), PAD.left, c.height - 4);
        ctx.textAlign = 'right';
        ctx.fillText(String(+hi.toPrecision(4)), c.width - PAD.right, c.height - 4);
        ctx.fillText(`σ ${+this.topForDrag.toPrecision(3)}`, PAD.left - 2, PAD.top + 8);
        ctx.fillText('0', PAD.left - 2, PAD.top + h);
        if (!this.editable()) {
            ctx.textAlign = 'center';
            ctx.fillText(`preset "${this.el.preset.value}" (computed by the server)`, PAD.left + w / 2, PAD.top + h / 2);
            this.el.note.textContent = 'Preset: spread over the volume\'s value range, peak σ from "σ max".';
            return;
        }
        this.el.note.textContent = 'Drag points (v across, σ up); double-click to add; select to edit or remove.';
        // Curve: colour strip below, σ polyline on top.
        const screen = this.points.map((p) => this.toScreen(p));
        const first = [PAD.left, screen[0][1]], last = [PAD.left + w, screen[screen.length - 1][1]];
        const line = [first, ...screen, last];
        for (let x = 0; x < w; x += 2) {
            const v = lo + ((x + 1) / w) * (hi - lo);
            const [r, g, b] = this.colorAt(v);
            ctx.fillStyle = `rgb(${Math.round(clamp(r, 0, 1) * 255)},${Math.round(clamp(g, 0, 1) * 255)},${Math.round(clamp(b, 0, 1) * 255)})`;
            ctx.fillRect(PAD.left + x, PAD.top + h - 6, 2, 6);
        }
        ctx.strokeStyle = '#222';
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        line.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
        ctx.stroke();
        screen.forEach(([x, y], i) => {
            const p = this.points[i];
            ctx.beginPath();
            ctx.arc(x, y, i === this.selected ? 6 : 4.5, 0, 2 * Math.PI);
            ctx.fillStyle = toHex(p[1], p[2], p[3]);
            ctx.fill();
            ctx.lineWidth = i === this.selected ? 2.5 : 1;
            ctx.strokeStyle = i === this.selected ? '#d00' : '#000';
            ctx.stroke();
        });
    }
}
