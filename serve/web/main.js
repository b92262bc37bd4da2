// The workbench page: wires the controls to the JSON API of docs/serve.md and the parts
// (viewer.js, tf_editor.js, probe.js, surface.js). Nothing runs until the user presses Run.

import { api } from './api.js';
import { formatValue } from './colormaps.js';
import { Viewer } from './viewer.js';
import { TfEditor } from './tf_editor.js';
import { Probe } from './probe.js';
import { Surface } from './surface.js';

const $ = (id) => document.getElementById(id);
const METRICS = ['ncells', 'vdist', 'pdepth', 'nsamples', 'reached', 'vmax', 'vmin', 'first']; // SPEC §6
const FILES = ['result.exr', 'report.html', 'sculpted.a.wrl', 'sculpted.a.glb', 'sculpted.b.wrl', 'sculpted.b.glb', 'command.txt'];

const state = {
    algorithms: [],
    datasets: [],
    dataset: null, // GET /api/scenes/ID
    job: null, // {id, events}
    result: null,
    runStarted: 0,
};
const timings = { runToDone: null, runToFirstImage: null, lastLayerSwitch: null };

// Errors: every failed call is shown in the page ---------------------------------------------
function showError(e) {
    const text = e && e.message ? e.message : String(e);
    const box = $('errors');
    const row = document.createElement('div');
    const span = document.createElement('span');
    span.textContent = (e && e.field ? `${e.field}: ` : '') + text;
    const close = document.createElement('button');
    close.type = 'button';
    close.textContent = '×';
    close.title = 'dismiss';
    close.addEventListener('click', () => row.remove());
    row.append(span, close);
    box.prepend(row);
    while (box.children.length > 5) box.lastChild.remove();
}
window.addEventListener('unhandledrejection', (e) => showError(e.reason));
window.addEventListener('error', (e) => showError(e.error || e.message));

function setStatus(text) { $('status').textContent = text; }

// Parts ---------------------------------------------------------------------------------------
function panel(id) {
    const fig = $(id);
    return {
        box: fig, canvas: fig.querySelector('canvas'), label: fig.querySelector('.panel-label'),
        bar: fig.querySelector('.bar-canvas'), min: fig.querySelector('.bar-min'), max: fig.querySelector('.bar-max'),
        mapName: fig.querySelector('.bar-map'), marker: fig.querySelector('.marker'),
    };
}
const viewer = new Viewer({
    layer: $('layer'), colormap: $('colormap'), exposure: $('exposure'), exposureOut: $('exposure-out'),
    panels: [panel('panel-a'), panel('panel-b'), panel('panel-diff')], hover: $('hover-values'), hoverPos: $('hover-pos'),
}, showError);
const tf = new TfEditor({
    canvas: $('tf-canvas'), preset: $('tf-preset'), sigmaMax: $('tf-sigma-max'), v: $('tf-v'), color: $('tf-color'),
    sigma: $('tf-sigma'), remove: $('tf-remove'), reset: $('tf-reset'), note: $('tf-note'),
}, () => schedulePreview());
const probe = new Probe({
    plot: $('probe-plot'), table: $('probe-table'), title: $('probe-title'), cellInput: $('cell-ijk'),
    cellGo: $('cell-go'), cellA: $('cell-a'), cellB: $('cell-b'), cellInfo: $('cell-info'),
}, showError);
const surface = new Surface({ view: $('surface'), note: $('surface-note'), which: $('surface-which'),
    metric: $('surface-metric') });
viewer.onPixelClick = (x, y) => {
    viewer.mark(x, y);
    viewer.showValues(x, y);
    probe.pixel(x, y);
};
$('layer').addEventListener('change', () => {
    const t0 = performance.now();
    viewer.drawn.then(() => { timings.lastLayerSwitch = performance.now() - t0; });
});
window.dvrx = { state, timings, viewer, tf, probe, surface };

// Datasets and algorithms ------------------------------------------------------------------
function algo(name) { return state.algorithms.find((a) => a.name === name); }

function fillAlgorithms() {
    for (const id of ['algo-a', 'algo-b', 'preview-algo']) {
        const sel = $(id);
        const keep = sel.value;
        sel.innerHTML = '';
        for (const a of state.algorithms) {
            const o = new Option(a.name, a.name);
            o.title = a.description || [a.basis, a.interpolation, a.sampling].filter(Boolean).join(', ');
            sel.append(o);
        }
        if (keep) sel.value = keep;
    }
    if (algo('ray-face-color')) $('preview-algo').value = 'ray-face-color';
}

/// Marks B's options that are A's reciprocal partner ("⇄") and says what the pair means.
function updatePair() {
    const a = algo($('algo-a').value);
    const bName = $('algo-b').value;
    for (const o of $('algo-b').options) {
        const rec = a && a.reciprocal === o.value;
        o.textContent = rec ? `⇄ ${o.value} (reciprocal of ${a.name})` : o.value;
    }
    for (const o of $('algo-a').options) {
        const other = algo(o.value);
        o.textContent = other && other.reciprocal ? `${o.value}  (⇄ ${other.reciprocal})` : o.value;
    }
    const b = algo(bName);
    const note = $('pair-note');
    if (a && b && a.reciprocal === b.name) {
        note.innerHTML = `⇄ <b>reciprocal pair</b>: ${a.name} and ${b.name} must give the same segments per pixel; ` +
            'the result has the agreement layers (agree.*) and a cross-validation verdict.';
    } else if (a && b) {
        const what = (x) => [x.basis, x.interpolation || x.model, x.sampling].filter(Boolean).join(', ');
        note.textContent = `${a.name} (${what(a)}) against ${b.name} (${what(b)}): not a reciprocal pair, ` +
            'so differences are expected; ⇄ marks A\'s partner in the B list.';
    }
    const step = (a && a.takes_step) || (b && b.takes_step);
    $('step').disabled = !step;
    $('step').title = step ? '' : 'only for algorithms with regular samples (takes_step)';
}

function fillDatasets(selectId) {
    const sel = $('dataset');
    const keep = selectId || sel.value;
    sel.innerHTML = '';
    const groups = { scene: 'scenes', volume: 'data folder', upload: 'uploads' };
    for (const [kind, label] of Object.entries(groups)) {
        const items = state.datasets.filter((d) => d.kind === kind);
        if (!items.length) continue;
        const g = document.createElement('optgroup');
        g.label = label;
        for (const d of items) g.append(new Option(d.name && d.name !== d.id ? `${d.name} (${d.id})` : d.id, d.id));
        sel.append(g);
    }
    const ids = state.datasets.map((d) => d.id);
    sel.value = ids.includes(keep) ? keep : ids.includes('scene:demo') ? 'scene:demo' : ids[0] || '';
}

async function loadDataset(id) {
    if (!id) return;
    const entry = state.datasets.find((d) => d.id === id);
    $('dataset-info').textContent = 'loading…';
    let info;
    try {
        info = await api.scene(id);
    } catch (e) {
        $('dataset-info').textContent = '';
        showError(e);
        return;
    }
    if ($('dataset').value !== id) return;
    state.dataset = info;
    const sc = info.scene || {};
    const dims = info.dims ? info.dims.join('×') : '?';
    const range = info.value_range ? `values ${formatValue(info.value_range[0])} … ${formatValue(info.value_range[1])}` : '';
    $('dataset-info').textContent = `${info.kind || ''} ${dims} ${range}. ${(entry && entry.description) || ''}`;
    // The scene's own values become the defaults.
    const pair = (entry && entry.compare) || sc.compare;
    if (pair && algo(pair.a) && algo(pair.b)) { $('algo-a').value = pair.a; $('algo-b').value = pair.b; }
    if (sc.threshold !== undefined) $('threshold').value = sc.threshold;
    else if (sc.stop && sc.stop.value !== undefined) $('threshold').value = sc.stop.value;
    if (sc.step !== undefined) $('step').value = sc.step;
    if (sc.image) { $('width').value = sc.image.width; $('height').value = sc.image.height; }
    const cam = sc.camera || {};
    if (cam.projection) $('projection').value = cam.projection;
    for (const k of ['azimuth', 'elevation', 'roll', 'zoom']) if (cam[k] !== undefined) setSlider(k, cam[k]);
    tf.setDataset(info);
    updatePair();
}

// View and preview ------------------------------------------------------------------------
function setSlider(k, v) {
    $(k).value = v;
    $(`${k}-out`).textContent = formatValue(Number($(k).value));
}
for (const k of ['azimuth', 'elevation', 'roll', 'zoom'])
    $(k).addEventListener('input', () => { setSlider(k, $(k).value); schedulePreview(); });

let previewTimer = 0, previewBusy = false, previewAgain = false, previewUrl = null;
function schedulePreview() {
    clearTimeout(previewTimer);
    previewTimer = setTimeout(runPreview, 150);
}
async function runPreview() {
    if (previewBusy) { previewAgain = true; return; }
    previewBusy = true;
    const body = jobBody();
    delete body.a; delete body.b; delete body.metrics;
    body.algo = $('preview-algo').value;
    const scale = Math.min(1, 128 / Math.max(body.width, body.height));
    body.width = Math.max(1, Math.round(body.width * scale));
    body.height = Math.max(1, Math.round(body.height * scale));
    const t0 = performance.now();
    try {
        const blob = await api.preview(body);
        if (previewUrl) URL.revokeObjectURL(previewUrl);
        previewUrl = URL.createObjectURL(blob);
        $('preview').src = previewUrl;
        $('preview-status').textContent = `${body.width}×${body.height} ${body.algo} in ${Math.round(performance.now() - t0)} ms`;
    } catch (e) {
        $('preview-status').textContent = 'preview failed';
        showError(e);
    } finally {
        previewBusy = false;
        if (previewAgain) { previewAgain = false; schedulePreview(); }
    }
}
$('preview-refresh').addEventListener('click', runPreview);
$('preview-algo').addEventListener('change', schedulePreview);
{
    // Drag on the preview to orbit: right/left turns the azimuth, up/down the elevation.
    const img = $('preview');
    let drag = null;
    img.addEventListener('pointerdown', (e) => {
        drag = { x: e.clientX, y: e.clientY, az: Number($('azimuth').value), el: Number($('elevation').value) };
        img.setPointerCapture(e.pointerId);
        img.style.cursor = 'grabbing';
    });
    img.addEventListener('pointermove', (e) => {
        if (!drag) return;
        let az = drag.az - (e.clientX - drag.x) * 1.0;
        az = ((((az + 180) % 360) + 360) % 360) - 180;
        const el = Math.max(-90, Math.min(90, drag.el + (e.clientY - drag.y) * 1.0));
        setSlider('azimuth', Math.round(az));
        setSlider('elevation', Math.round(el));
        schedulePreview();
    });
    const end = () => { drag = null; img.style.cursor = 'grab'; };
    img.addEventListener('pointerup', end);
    img.addEventListener('pointercancel', end);
}

// Parameters ------------------------------------------------------------------------------
{
    const box = $('metrics-list');
    for (const m of METRICS) {
        const label = document.createElement('label');
        label.innerHTML = `<input type="checkbox" value="${m}" checked> ${m}`;
        box.append(label);
    }
    $('metrics-mode').addEventListener('change', () => { box.hidden = $('metrics-mode').value !== 'list'; });
}

function metricsValue() {
    const mode = $('metrics-mode').value;
    if (mode !== 'list') return mode;
    const chosen = [...$('metrics-list').querySelectorAll('input:checked')].map((i) => i.value);
    return chosen.length ? chosen.join(',') : 'none';
}

/// The POST /api/jobs body from the controls (docs/serve.md).
function jobBody() {
    const body = {
        dataset: $('dataset').value,
        a: $('algo-a').value,
        b: $('algo-b').value,
        width: Number($('width').value),
        height: Number($('height').value),
        view: ['azimuth', 'elevation', 'roll'].map((k) => Number($(k).value)),
        zoom: Number($('zoom').value),
        projection: $('projection').value,
        threshold: Number($('threshold').value),
        threads: Number($('threads').value),
        metrics: metricsValue(),
    };
    if (!$('step').disabled) body.step = Number($('step').value);
    if ($('crossval').checked) body.crossval = true;
    const t = tf.value();
    if (t) body.transfer_function = t;
    return body;
}

// Run, progress, cancel -------------------------------------------------------------------
function setRunning(running) {
    $('run').disabled = running;
    $('cancel').disabled = !running;
}

function closeEvents() {
    if (state.job && state.job.events) { state.job.events.close(); state.job.events = null; }
    if (state.job && state.job.poll) { clearInterval(state.job.poll); state.job.poll = 0; }
}

async function run() {
    closeEvents();
    state.runStarted = performance.now();
    timings.runToFirstImage = null;
    $('progress').value = 0;
    setStatus('submitting…');
    setRunning(true);
    let job;
    try {
        state.lastBody = jobBody();
        job = await api.submitJob(state.lastBody);
    } catch (e) {
        setRunning(false);
        setStatus(`not started: ${e.message}`);
        showError(e);
        return;
    }
    state.job = { id: job.id };
    if (job.status === 'done' && job.result) return finished(job);
    setStatus(`${job.id} ${job.status}`);
    follow(job.id);
}

/// Follows a job's Server-Sent Events; falls back to polling when the stream breaks.
function follow(id) {
    const events = new EventSource(api.jobEventsUrl(id));
    state.job.events = events;
    events.addEventListener('progress', (e) => {
        const d = JSON.parse(e.data);
        $('progress').value = d.progress || 0;
        setStatus(`${id} ${d.status} ${Math.round(100 * (d.progress || 0))} %`);
    });
    for (const kind of ['done', 'failed', 'cancelled'])
        events.addEventListener(kind, (e) => { closeEvents(); finished(JSON.parse(e.data)); });
    events.onerror = () => {
        if (!state.job || state.job.id !== id || !state.job.events) return;
        closeEvents();
        state.job.poll = setInterval(async () => {
            try {
                const j = await api.job(id);
                $('progress').value = j.progress || 0;
                if (['done', 'failed', 'cancelled'].includes(j.status)) { closeEvents(); finished(j); }
            } catch (err) { closeEvents(); setRunning(false); showError(err); }
        }, 500);
    };
}

async function finished(job) {
    setRunning(false);
    if (state.runStarted) timings.runToDone = performance.now() - state.runStarted;
    if (job.status === 'cancelled') { setStatus(`${job.id} cancelled`); $('progress').value = 0; return; }
    if (job.status === 'failed') {
        setStatus(`${job.id} failed: ${job.error}`);
        showError({ message: job.error || 'the job failed', field: job.field });
        return;
    }
    $('progress').value = 1;
    const secs = job.seconds ? ` in ${formatValue(job.seconds)} s` : '';
    setStatus(`${job.id} done${secs}${job.cached ? ' (cached)' : ''}; loading result ${job.result}…`);
    await showResult(job.result);
    const first = timings.runToFirstImage;
    setStatus(`${job.id} done${secs}${job.cached ? ' (cached)' : ''}: result ${job.result}` +
        (first !== null ? `, first image ${Math.round(first)} ms after Run` : ''));
}

$('run').addEventListener('click', run);
$('cancel').addEventListener('click', async () => {
    if (!state.job) return;
    const id = state.job.id;
    try {
        const r = await api.cancelJob(id);
        if (r.status === 'cancelled') { closeEvents(); setRunning(false); setStatus(`${id} cancelled`); $('progress').value = 0; }
        else if (r.status === 'cancelling') setStatus(`${id} cancelling…`); // the final event follows
    } catch (e) { showError(e); }
});

// Result ----------------------------------------------------------------------------------
async function showResult(rid) {
    let result;
    // The colour image is what appears first: fetch it while the result JSON comes.
    viewer.prefetch(rid, ['a', 'b', 'diff'].flatMap((p) => ['R', 'G', 'B'].map((c) => `${p}.${c}`)));
    const t0 = performance.now();
    try {
        result = await api.result(rid);
    } catch (e) { showError(e); return; }
    timings.resultJsonMs = performance.now() - t0;
    if (!result.id) result.id = rid;
    state.result = result;
    probe.setResult(rid, (state.lastBody && state.lastBody.threshold) || Number($('threshold').value));
    await viewer.show(result);
    timings.showMs = performance.now() - t0;
    $('result-info').textContent = `result ${rid}: ${result.dataset || ''} ${result.a} vs ${result.b}, ${result.width}×${result.height}`;
    if (state.runStarted) timings.runToFirstImage = performance.now() - state.runStarted;
    state.runStarted = 0;
    renderVerdict(result);
    renderSummary(result);
    renderDownloads(result);
    fillSurfaceMetrics(result);
    surface.load(rid);
}

function renderVerdict(r) {
    const layers = r.layers || [];
    const over = layers.filter((l) => l.over_tolerance > 0).length;
    const tol = r.tolerances ? `fail tolerance ${formatValue(r.tolerances.fail)}` : '';
    if (r.pass === undefined) $('verdict').textContent = 'no verdict in this result';
    else $('verdict').innerHTML = r.pass
        ? `<span class="verdict-pass">PASS</span> — every summary layer within tolerance (${tol}).`
        : `<span class="verdict-fail">DIFFER</span> — ${over} of ${layers.length} summary layers have pixels over tolerance (${tol}).`;
    const g = r.agreement;
    if (g) {
        $('agreement').innerHTML = `<h2>Agreement (reciprocal pair)</h2><table>
          <tr><td>verdict</td><td class="${g.pass ? 'verdict-pass' : 'verdict-fail'}">${g.pass ? 'agree' : 'disagree'}</td></tr>
          <tr><td>cell sequences agree</td><td>${g.cells_agree} / ${g.pixels} pixels</td></tr>
          <tr><td>ties</td><td>${g.ties}</td></tr>
          <tr><td>max |Δt| over matched segments</td><td>${formatValue(g.max_depth)}</td></tr>
          <tr><td>max |ΔRGBA|</td><td>${formatValue(g.max_rgba)}</td></tr></table>`;
    } else {
        $('agreement').innerHTML = '';
    }
    renderCrossval(r);
    const s = r.seconds || {};
    $('timings').textContent = `${r.width}×${r.height}; render time a ${formatValue(s.a)} s, b ${formatValue(s.b)} s`;
}

/// The metrics the sculpted surface can be coloured by: those computed for a (a.<metric>).
function fillSurfaceMetrics(r) {
    const select = $('surface-metric');
    const previous = select.value || 'ncells';
    const metrics = (r.layer_info || []).map((l) => l.name)
        .filter((n) => n.startsWith('a.') && !['a.R', 'a.G', 'a.B', 'a.A', 'a.err'].includes(n))
        .map((n) => n.slice(2));
    select.replaceChildren(...metrics.map((m) => new Option(m, m, false, m === previous)));
}

/// Every reciprocal pair's cross-validation verdict (the job's "crossval" option).
function renderCrossval(r) {
    const box = $('crossval-verdicts');
    if (!Array.isArray(r.crossval)) { box.innerHTML = ''; return; }
    const rows = r.crossval.map((p) => {
        const worst = p.worst && p.worst.pixel ? ` worst pixel (${p.worst.pixel.join(', ')}): ${p.worst.reason || ''}` : '';
        return `<tr><td>${p.a} ⇄ ${p.b}</td>
          <td class="${p.pass ? 'verdict-pass' : 'verdict-fail'}">${p.pass ? 'agree' : 'disagree'}</td>
          <td>${p.cells_agree} / ${p.pixels}</td><td>${formatValue(p.max_rgba)}</td><td>${formatValue(p.max_depth)}</td>
          <td class="note">${worst}</td></tr>`;
    }).join('');
    box.innerHTML = `<h2>Cross-validation (every reciprocal pair)</h2><table>
      <tr><th>pair</th><th>verdict</th><th>cell sequences agree</th><th>max |ΔRGBA|</th><th>max |Δt|</th><th></th></tr>${rows}</table>`;
}

function renderSummary(r) {
    const rows = (r.layers || []).map((l) => {
        const [mx, my] = l.max_pixel || [0, 0];
        return `<tr><td><a href="#" class="layer-link" data-channel="${l.channel}">${l.channel}</a></td>` +
            `<td>${formatValue(l.rms)}</td><td>${formatValue(l.mean_abs)}</td>` +
            `<td><a href="#" class="max-link" data-channel="${l.channel}" data-x="${mx}" data-y="${my}" title="select this layer and probe the pixel">${formatValue(l.max_abs)} at (${mx}, ${my})</a></td>` +
            `<td>${formatValue(l.psnr)}</td><td>${l.over_tolerance} / ${l.pixels}</td><td>${l.non_finite || 0}</td></tr>`;
    });
    $('summary').innerHTML = `<table><tr><th>layer</th><th>RMS</th><th>mean |Δ|</th><th>max |Δ| (pixel)</th><th>PSNR dB</th>` +
        `<th>pixels over tolerance</th><th>non-finite</th></tr>${rows.join('')}</table>`;
    for (const a of $('summary').querySelectorAll('a.max-link')) {
        a.addEventListener('click', async (e) => {
            e.preventDefault();
            const x = Number(a.dataset.x), y = Number(a.dataset.y);
            await viewer.selectChannel(a.dataset.channel);
            viewer.onPixelClick(x, y);
        });
    }
    for (const a of $('summary').querySelectorAll('a.layer-link')) {
        a.addEventListener('click', (e) => { e.preventDefault(); viewer.selectChannel(a.dataset.channel); });
    }
}

function renderDownloads(r) {
    // "downloads" is {name: url}; fall back to the standard names.
    const d = r.downloads && typeof r.downloads === 'object' && !Array.isArray(r.downloads) ? r.downloads : {};
    const names = Object.keys(d).length ? Object.keys(d) : FILES;
    $('downloads').innerHTML = names.map((n) =>
        `<li><a href="${typeof d[n] === 'string' ? d[n] : api.fileUrl(r.id, n)}" download="${r.id}.${n}">${n}</a></li>`).join('');
    $('command').textContent = r.command || '';
    $('copy-command').disabled = !r.command;
}
$('copy-command').addEventListener('click', async () => {
    const text = $('command').textContent;
    try {
        await navigator.clipboard.writeText(text);
        $('copy-command').textContent = 'Copied';
    } catch {
        // Without clipboard permission: select the text for Ctrl+C.
        const range = document.createRange();
        range.selectNodeContents($('command'));
        getSelection().removeAllRanges();
        getSelection().addRange(range);
        $('copy-command').textContent = 'Selected: press Ctrl+C';
    }
    setTimeout(() => { $('copy-command').textContent = 'Copy command'; }, 1500);
});

// Uploads ---------------------------------------------------------------------------------
$('upload-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    $('upload-error').textContent = '';
    const file = $('upload-file').files[0];
    if (!file) { $('upload-error').textContent = 'choose a volume file first'; return; }
    const form = new FormData();
    form.append('volume', file, file.name);
    const side = $('upload-sidecar').files[0];
    if (side) form.append('sidecar', side, side.name);
    $('upload-status').textContent = `uploading ${file.name} (${file.size} bytes)…`;
    try {
        const up = await api.upload(form);
        $('upload-status').textContent = `uploaded ${up.name || file.name} as ${up.id}${up.dims ? `, ${up.dims.join('×')}` : ''}`;
        state.datasets = await api.scenes();
        fillDatasets(up.id);
        await loadDataset(up.id);
    } catch (err) {
        $('upload-status').textContent = '';
        $('upload-error').textContent = err.message;
    }
});

// Start -----------------------------------------------------------------------------------
$('dataset').addEventListener('change', () => loadDataset($('dataset').value));
$('algo-a').addEventListener('change', updatePair);
$('algo-b').addEventListener('change', updatePair);

async function start() {
    const [health, algorithms, presets, datasets] = await Promise.all([
        api.health().catch((e) => { showError(e); return null; }),
        api.algorithms(),
        api.presets().catch((e) => { showError(e); return { presets: [] }; }),
        api.scenes(),
    ]);
    if (health) $('version').textContent = `dvrx ${health.version}`;
    surface.setHealth(health);
    state.algorithms = algorithms;
    fillAlgorithms();
    tf.setPresets(presets.presets || []);
    state.datasets = datasets;
    fillDatasets();
    updatePair();
    await loadDataset($('dataset').value);
    setStatus('ready: choose, then press Run');
    document.body.dataset.ready = '1';
}
start().catch((e) => { showError(e); setStatus('the page could not start: ' + e.message); });
