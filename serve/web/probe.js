// Probes (SPEC §6). Pixel probe: both algorithms' segment lists along depth t — the data value
// s (s_in → s_out per segment), the segment opacity α and the accumulated A — drawn as SVG,
// with the segment table below. Data probe: one cell's contribution w to every pixel, per
// algorithm, as the server's PNGs.

import { api } from './api.js';
import { formatValue } from './colormaps.js';

const COLORS = ['#f28e2b', '#1f3f8f'];
const SVG = 'http://www.w3.org/2000/svg';

function svgEl(tag, attrs, text) {
    const e = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    return e;
}

export class Probe {
    constructor(el, onError) {
        this.el = el; // {plot, table, title, cellInput, cellGo, cellA, cellB, cellInfo}
        this.onError = onError;
        this.rid = null;
        this.threshold = null;
        el.cellGo.addEventListener('click', () => {
            const m = el.cellInput.value.trim().match(/^(\d+)\s*[, ]\s*(\d+)\s*[, ]\s*(\d+)$/);
            if (!m) return this.onError(new Error(`cell "${el.cellInput.value}": give i,j,k (three whole numbers)`));
            this.cell(+m[1], +m[2], +m[3]);
        });
        el.cellInput.addEventListener('keydown', (e) => { if (e.key === 'Enter') el.cellGo.click(); });
    }

    setResult(rid, threshold) {
        this.rid = rid;
        this.threshold = threshold;
        this.el.plot.innerHTML = '';
        this.el.table.innerHTML = '';
        this.el.title.textContent = 'Click a pixel of an image to probe it.';
        this.el.cellA.removeAttribute('src');
        this.el.cellB.removeAttribute('src');
        this.el.cellA.hidden = this.el.cellB.hidden = true;
        this.el.cellInfo.textContent = '';
    }

    async pixel(x, y) {
        if (!this.rid) return;
        const rid = this.rid;
        this.el.title.textContent = `pixel (${x}, ${y}): probing…`;
        try {
            const probe = await api.probePixel(rid, x, y);
            if (rid !== this.rid) return;
            this.draw(probe, x, y);
        } catch (e) {
            this.el.title.textContent = `pixel (${x}, ${y}): probe failed`;
            this.onError(e);
        }
    }

    draw(probe, x, y) {
        const algos = probe.algorithms || [];
        const same = probe.identical === true ? ' — segment lists identical' : probe.identical === false ? ' — segment lists differ' : '';
        this.el.title.textContent = `pixel (${x}, ${y}): ${algos.map((a) => `${a.name} ${a.segments.length} segments`).join(', ')}${same}`;
        this.plot(algos);
        this.tabulate(algos);
    }

    plot(algos) {
        const W = 640, rowH = 80, gap = 22, left = 52, right = 12, top = 34;
        const rows = [
            { key: 's', label: 'value s', get: (g) => [g.s_in, g.s_out] },
            { key: 'alpha', label: 'segment α', get: (g) => [g.alpha, g.alpha] },
            { key: 'A', label: 'accumulated A', get: (g) => [null, g.A] },
        ];
        const H = top + rows.length * (rowH + gap) + 14;
        const svg = svgEl('svg', { viewBox: `0 0 ${W} ${H}`, width: '100%', role: 'img', 'aria-label': 'pixel probe plot' });
        let t0 = Infinity, t1 = -Infinity;
        for (const a of algos) for (const g of a.segments) { t0 = Math.min(t0, g.t_in); t1 = Math.max(t1, g.t_out); }
        if (!Number.isFinite(t0)) {
            svg.setAttribute('viewBox', `0 0 ${W} 40`);
            svg.append(svgEl('text', { x: W / 2, y: 24, 'text-anchor': 'middle', 'font-size': 12 }, 'no segments: the ray misses the volume'));
            this.el.plot.replaceChildren(svg);
            return;
        }
        if (t1 <= t0) t1 = t0 + 1;
        const sx = (t) => left + ((t - t0) / (t1 - t0)) * (W - left - right);
        // Legend.
        algos.forEach((a, n) => {
            svg.append(svgEl('rect', { x: left + n * 220, y: 4, width: 12, height: 10, fill: COLORS[n % 2] }));
            svg.append(svgEl('text', { x: left + n * 220 + 16, y: 13, 'font-size': 11 }, `${n ? 'b' : 'a'}: ${a.name}`));
        });
        rows.forEach((row, r) => {
            const y0 = top + r * (rowH + gap);
            let lo = Infinity, hi = -Infinity;
            for (const a of algos) for (const g of a.segments) for (const v of row.get(g)) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
            if (row.key !== 's') lo = 0;
            if (row.key === 'A') hi = Math.max(hi, this.threshold || 0, 1e-9);
            if (!(hi > lo)) hi = lo + 1;
            const sy = (v) => y0 + rowH - ((v - lo) / (hi - lo)) * rowH;
            svg.append(svgEl('rect', { x: left, y: y0, width: W - left - right, height: rowH, fill: '#fbfbfb', stroke: '#ccc' }));
            svg.append(svgEl('text', { x: left, y: y0 - 4, 'font-size': 10, 'font-weight': 600 }, row.label));
            svg.append(svgEl('text', { x: left - 3, y: y0 + 10, 'font-size': 9, 'text-anchor': 'end' }, formatValue(hi)));
            svg.append(svgEl('text', { x: left - 3, y: y0 + rowH, 'font-size': 9, 'text-anchor': 'end' }, formatValue(lo)));
            if (row.key === 'A' && this.threshold) {
                svg.append(svgEl('line', { x1: left, x2: W - right, y1: sy(this.threshold), y2: sy(this.threshold), stroke: '#888', 'stroke-dasharray': '4 3' }));
                svg.append(svgEl('text', { x: left + 4, y: sy(this.threshold) + 11, 'font-size': 9 }, `T = ${this.threshold}`));
            }
            algos.forEach((a, n) => {
                const color = COLORS[n % 2];
                let d = '';
                if (row.key === 'A') {
                    let prev = 0;
                    a.segments.forEach((g, i) => {
                        d += `${i ? 'L' : 'M'}${sx(g.t_in).toFixed(1)},${sy(prev).toFixed(1)}L${sx(g.t_out).toFixed(1)},${sy(g.A).toFixed(1)}`;
                        prev = g.A;
                    });
                } else {
                    for (const g of a.segments) {
                        const [v0, v1] = row.get(g);
                        d += `M${sx(g.t_in).toFixed(1)},${sy(v0).toFixed(1)}L${sx(g.t_out).toFixed(1)},${sy(v1).toFixed(1)}`;
                    }
                }
                // a wide and light, b thin and dark on top: identical lists show as one line.
                svg.append(svgEl('path', { d, fill: 'none', stroke: color, 'stroke-width': n ? 1.1 : 3.5,
                    'stroke-dasharray': n ? '5 3' : 'none', 'data-algo': a.name }));
            });
        });
        const yAxis = top + rows.length * (rowH + gap) - gap + 12;
        svg.append(svgEl('text', { x: left, y: yAxis, 'font-size': 10 }, `t = ${formatValue(t0)}`));
        svg.append(svgEl('text', { x: W - right, y: yAxis, 'font-size': 10, 'text-anchor': 'end' }, `t = ${formatValue(t1)} (depth along the ray, world units)`));
        this.el.plot.replaceChildren(svg);
    }

    tabulate(algos) {
        const limit = 300;
        const n = Math.max(0, ...algos.map((a) => a.segments.length));
        const head = ['#'];
        algos.forEach((a, k) => head.push(`${k ? 'b' : 'a'} cell (i,j,k)`, 't_in', 't_out', 's_in → s_out', 'α', 'A'));
        const rows = [`<tr>${head.map((h) => `<th>${h}</th>`).join('')}</tr>`];
        for (let i = 0; i < Math.min(n, limit); ++i) {
            const cells = [`<td>${i}</td>`];
            let differ = false;
            algos.forEach((a, k) => {
                const g = a.segments[i];
                const other = algos[1 - k] && algos[1 - k].segments[i];
                if (!g) { cells.push('<td colspan="6"></td>'); differ = true; return; }
                if (!other || other.cell !== g.cell) differ = true;
                cells.push(`<td><a href="#" class="cell-link" data-ijk="${g.i},${g.j},${g.k}">${g.i},${g.j},${g.k}</a></td>`,
                    `<td>${formatValue(g.t_in)}</td>`, `<td>${formatValue(g.t_out)}</td>`,
                    `<td>${formatValue(g.s_in)} → ${formatValue(g.s_out)}</td>`,
                    `<td>${formatValue(g.alpha)}</td>`, `<td>${formatValue(g.A)}</td>`);
            });
            rows.push(`<tr class="${differ ? 'differ' : ''}">${cells.join('')}</tr>`);
        }
        if (n > limit) rows.push(`<tr><td colspan="13">… ${n - limit} more segments</td></tr>`);
        this.el.table.innerHTML = `<table class="probe">${rows.join('')}</table>`;
        for (const a of this.el.table.querySelectorAll('a.cell-link')) {
            a.addEventListener('click', (e) => {
                e.preventDefault();
                const [i, j, k] = a.dataset.ijk.split(',').map(Number);
                this.el.cellInput.value = a.dataset.ijk;
                this.cell(i, j, k);
            });
        }
    }

    async cell(i, j, k) {
        if (!this.rid) return this.onError(new Error('run a comparison first: the data probe needs a result'));
        this.el.cellInfo.textContent = `cell (${i}, ${j}, ${k}): probing…`;
        try {
            const c = await api.probeCell(this.rid, i, j, k);
            this.el.cellA.src = c.a.png;
            this.el.cellB.src = c.b.png;
            this.el.cellA.hidden = this.el.cellB.hidden = false;
            this.el.cellA.alt = `cell contribution w, ${c.a.name}`;
            this.el.cellB.alt = `cell contribution w, ${c.b.name}`;
            this.el.cellA.title = `${c.a.name}: max ${formatValue(c.a.max)}, sum ${formatValue(c.a.sum)}`;
            this.el.cellB.title = `${c.b.name}: max ${formatValue(c.b.max)}, sum ${formatValue(c.b.sum)}`;
            this.el.cellInfo.textContent = `cell ${c.cell} (${(c.ijk || [i, j, k]).join(', ')}), contribution w over the ${c.width}×${c.height} image — ` +
                `a ${c.a.name}: max ${formatValue(c.a.max)}, Σ ${formatValue(c.a.sum)}; b ${c.b.name}: max ${formatValue(c.b.max)}, Σ ${formatValue(c.b.sum)}`;
        } catch (e) {
            this.el.cellInfo.textContent = `cell (${i}, ${j}, ${k}): probe failed`;
            this.onError(e);
        }
    }
}
