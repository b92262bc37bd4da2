// The JSON API of docs/serve.md. Every call throws an ApiError carrying the server's one-line
// "error" text (and "field"), so the page can show it. When the server needs its access token,
// the start URL (/?token=T) has set it as an HttpOnly cookie: every same-origin call here, the
// EventSource of a job and the downloads carry it; the page never sees the token itself.

export class ApiError extends Error {
    constructor(message, status, field) {
        super(message);
        this.status = status;
        this.field = field || '';
    }
}

async function errorFrom(response) {
    if (response.status === 401)
        return new ApiError('401: this server needs its access token: open the start URL that ' +
            'dvrx serve printed (http://HOST:PORT/?token=...) again', 401, 'token');
    let message = `${response.status} ${response.statusText}`;
    let field = '';
    try {
        const text = await response.text();
        try {
            const body = JSON.parse(text);
            if (body && body.error) message = body.error;
            if (body && body.field) field = body.field;
        } catch {
            if (text) message += `: ${text.slice(0, 200)}`;
        }
    } catch { /* keep the status line */ }
    return new ApiError(message, response.status, field);
}

async function call(method, url, body, as = 'json') {
    const init = { method, headers: {}, credentials: 'same-origin' };
    if (body instanceof FormData) {
        init.body = body;
    } else if (body !== undefined) {
        init.body = JSON.stringify(body);
        init.headers['Content-Type'] = 'application/json';
    }
    let response;
    try {
        response = await fetch(url, init);
    } catch (e) {
        throw new ApiError(`${method} ${url}: the server did not answer (${e.message})`, 0, '');
    }
    if (!response.ok) throw await errorFrom(response);
    if (as === 'json') return { status: response.status, data: await response.json() };
    if (as === 'blob') return { status: response.status, data: await response.blob() };
    if (as === 'buffer') return { status: response.status, data: await response.arrayBuffer() };
    return { status: response.status, data: await response.text() };
}

// Ids are [A-Za-z0-9:._-]: keep ':' readable in the paths.
const enc = (id) => encodeURIComponent(id).replace(/%3A/gi, ':');

export const api = {
    health: async () => (await call('GET', '/api/health')).data,
    algorithms: async () => (await call('GET', '/api/algorithms')).data,
    scenes: async () => (await call('GET', '/api/scenes')).data,
    scene: async (id) => (await call('GET', `/api/scenes/${enc(id)}`)).data,
    presets: async () => (await call('GET', '/api/presets')).data,
    submitJob: async (body) => (await call('POST', '/api/jobs', body)).data,
    job: async (id) => (await call('GET', `/api/jobs/${enc(id)}`)).data,
    cancelJob: async (id) => (await call('DELETE', `/api/jobs/${enc(id)}`)).data,
    jobEventsUrl: (id) => `/api/jobs/${enc(id)}/events`,
    result: async (rid) => (await call('GET', `/api/results/${enc(rid)}`)).data,
    /// One layer as a Float32Array (little-endian float32, row 0 at the top).
    layer: async (rid, name) => {
        const buffer = (await call('GET', `/api/results/${enc(rid)}/layers/${enc(name)}`, undefined, 'buffer')).data;
        if (buffer.byteLength % 4 !== 0)
            throw new ApiError(`layer ${name}: ${buffer.byteLength} bytes is not float32 data`, 200, name);
        return new Float32Array(buffer);
    },
    pixel: async (rid, x, y) => (await call('GET', `/api/results/${enc(rid)}/pixel?x=${x}&y=${y}`)).data,
    probePixel: async (rid, x, y) => (await call('GET', `/api/results/${enc(rid)}/probe/pixel?x=${x}&y=${y}`)).data,
    probeCell: async (rid, i, j, k) => (await call('GET', `/api/results/${enc(rid)}/probe/cell?i=${i}&j=${j}&k=${k}`)).data,
    fileUrl: (rid, name) => `/api/results/${enc(rid)}/files/${enc(name)}`,
    preview: async (body) => (await call('POST', '/api/preview', body, 'blob')).data,
    upload: async (formData) => (await call('POST', '/api/uploads', formData)).data,
};
