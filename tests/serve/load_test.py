#!/usr/bin/python3
"""Load test of `dvrx serve` (docs/serve.md, section "Load test").

Starts `BUILD_DIR/dvrx serve --port 0` on 127.0.0.1 with a fresh state folder, renders one
small comparison, then sends a bounded, mixed load from N client threads: cached layer, pixel,
result-JSON and probe fetches, new small renders (429 + Retry-After is a designed answer),
the meta endpoints and hostile requests (bad uploads, oversized bodies, malformed jobs,
unknown ids, bad parameters, path traversal). Every answer is checked against the status the
contract gives for its case. Afterwards: the server still answers, a fresh job completes, its
peak RSS (VmHWM) is within RSS_BOUND_MIB, and no hostile upload was kept under the state dir.

Python 3 standard library only. Traffic goes to 127.0.0.1 only; every request has a timeout;
the whole run has a hard wall-clock limit (--short 60 s, --long 300 s); the server is always
killed at the end. Exit status 0 only when every check passes.

    /usr/bin/python3 tests/serve/load_test.py --build build [--short|--long]
        [--clients N] [--requests M] [--json OUT] [--seed S] [--keep-state]
"""

import argparse
import collections
import gzip
import hashlib
import http.client
import itertools
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

HOST = "127.0.0.1"
FORMS = {
    "short": {"clients": 8, "requests": 300, "wall_s": 60},
    "long": {"clients": 16, "requests": 2000, "wall_s": 300},
}
# Peak resident set (VmHWM) allowed for the server with --cache-mb 256: the cache itself
# (256 MiB) + the demo volume, the renders of one worker, 8 HTTP threads and the libraries,
# with headroom. A leak of the per-request kind (2000 requests) or an unbounded cache shows
# up well above it.
RSS_BOUND_MIB = 1024
CACHE_MB = 256
MAX_UPLOAD_MB = 4
REQUEST_TIMEOUT_S = 20.0  # per request (capped by the time left before the wall limit)
STARTUP_TIMEOUT_S = 15.0  # for the "listening on" line
JOB_TIMEOUT_S = 30.0  # for one small job to finish
BASE_W = BASE_H = 64  # the cached comparison the fetches read
RENDER_W = RENDER_H = 32  # the new renders
PASSWD_MARKERS = (b"root:x:0:0", b"root:*:0:0", b"/bin/bash", b"/usr/sbin/nologin")


# ----------------------------------------------------------------------------------------
# HTTP


class Resp:
    __slots__ = ("status", "headers", "body", "ms", "error")

    def __init__(self, status=None, headers=None, body=b"", ms=0.0, error=None):
        self.status = status
        self.headers = headers or {}
        self.body = body
        self.ms = ms
        self.error = error  # None, or "timeout: ..." / "connection: ..."

    def json(self):
        return json.loads(self.body.decode("utf-8"))

    def header(self, name):
        return self.headers.get(name.lower())


class Client:
    """One request per connection (Connection: close), or one kept-alive connection."""

    def __init__(self, port, deadline, keep_alive=False):
        self.port = port
        self.deadline = deadline
        self.keep_alive = keep_alive
        self.conn = None

    def _timeout(self):
        left = self.deadline - time.monotonic()
        return max(0.5, min(REQUEST_TIMEOUT_S, left))

    def close(self):
        if self.conn is not None:
            self.conn.close()
            self.conn = None

    def request(self, method, path, body=None, headers=None):
        hdrs = dict(headers or {})
        if not self.keep_alive:
            hdrs["Connection"] = "close"
        if body is not None and not isinstance(body, (bytes, bytearray)):
            body = body.encode("utf-8")
        t0 = time.perf_counter()
        if self.conn is None or not self.keep_alive:
            self.close()
            self.conn = http.client.HTTPConnection(HOST, self.port, timeout=self._timeout())
        else:
            self.conn.timeout = self._timeout()
            if self.conn.sock is not None:
                self.conn.sock.settimeout(self.conn.timeout)
        conn = self.conn
        try:
            try:
                conn.request(method, path, body=body, headers=hdrs)
            except (BrokenPipeError, ConnectionResetError):
                # The server answered (e.g. 413) and closed before reading the whole body:
                # its answer may still be readable.
                pass
            r = conn.getresponse()
            data = r.read()
            h = {k.lower(): v for k, v in r.getheaders()}
            out = Resp(r.status, h, data, (time.perf_counter() - t0) * 1000.0)
            if not self.keep_alive or h.get("connection", "").lower() == "close":
                self.close()
            return out
        except (socket.timeout, TimeoutError) as e:
            self.close()
            return Resp(ms=(time.perf_counter() - t0) * 1000.0, error="timeout: %s" % e)
        except (OSError, http.client.HTTPException) as e:
            self.close()
            return Resp(ms=(time.perf_counter() - t0) * 1000.0,
                        error="connection: %s: %s" % (type(e).__name__, e))


def multipart(parts):
    """parts: [(field, filename bytes|None, content type|None, data bytes)] -> (body, ctype)."""
    boundary = "dvrxload%016x" % random.getrandbits(64)
    b = boundary.encode()
    out = bytearray()
    for field, fname, ctype, data in parts:
        out += b"--" + b + b"\r\n"
        disp = b'Content-Disposition: form-data; name="' + field.encode() + b'"'
        if fname is not None:
            disp += b'; filename="' + fname + b'"'
        out += disp + b"\r\n"
        if ctype:
            out += b"Content-Type: " + ctype.encode() + b"\r\n"
        out += b"\r\n" + data + b"\r\n"
    out += b"--" + b + b"--\r\n"
    return bytes(out), "multipart/form-data; boundary=" + boundary


# ----------------------------------------------------------------------------------------
# Payloads


def valid_raw():
    """8x8x8 uint8, x fastest: a smooth blob so a render of it is not empty."""
    out = bytearray()
    for k in range(8):
        for j in range(8):
            for i in range(8):
                d2 = (i - 3.5) ** 2 + (j - 3.5) ** 2 + (k - 3.5) ** 2
                out.append(max(0, min(255, int(255 - 6.0 * d2))))
    return bytes(out)


RAW = valid_raw()
SIDECAR = json.dumps({"dims": [8, 8, 8], "dtype": "uint8", "spacing": [1, 1, 1],
                      "raw_sha256": hashlib.sha256(RAW).hexdigest()}).encode()
SIDECAR_PLAIN = json.dumps({"dims": [8, 8, 8], "dtype": "uint8"}).encode()
VALID_NRRD = (b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n" + RAW)


def upload_parts(name, data, sidecar=SIDECAR, sidecar_name=b"volume.json"):
    parts = [("volume", name, "application/octet-stream", data)]
    if sidecar is not None:
        parts.append(("sidecar", sidecar_name, "application/json", sidecar))
    return parts


def hostile_upload_payloads():
    """(case name, parts, expected statuses, content is bad). Bad content must never be kept."""
    rnd = random.Random(7)
    garbage = bytes(rnd.getrandbits(8) for _ in range(700))
    gz_trunc = gzip.compress(RAW)[:-12]
    huge_dims = json.dumps({"dims": [65536, 65536, 65536], "dtype": "uint8"}).encode()
    wrong_sha = json.dumps({"dims": [8, 8, 8], "dtype": "uint8",
                            "raw_sha256": "00" * 32}).encode()
    neg_spacing = json.dumps({"dims": [8, 8, 8], "dtype": "uint8",
                              "spacing": [1, -1, 0]}).encode()
    mha_ext = (b"ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
               b"ElementDataFile = /etc/passwd\n")
    nrrd_detached = (b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                     b"data file: /etc/passwd\n\n")
    vtk_bad = (b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET POLYDATA\nPOINTS 3 float\n")
    long_name = b"a" * 5000 + b".raw"
    c = []
    B, V = True, False
    c.append(("raw-size-short", upload_parts(b"short.raw", RAW[:500]), {400}, B))
    c.append(("raw-size-long", upload_parts(b"long.raw", RAW + b"\0" * 100), {400}, B))
    c.append(("raw-no-sidecar", upload_parts(b"nosidecar.raw", RAW[:511], None), {400}, B))
    c.append(("raw-sidecar-bad-json", upload_parts(b"badjson.raw", RAW[:511], b"{dims: [8,"),
              {400}, B))
    c.append(("raw-sidecar-huge-dims", upload_parts(b"huge.raw", RAW[:511], huge_dims), {400}, B))
    c.append(("raw-sidecar-wrong-sha", upload_parts(b"sha.raw", RAW[:511] + b"\x01", wrong_sha),
              {400}, B))
    c.append(("raw-sidecar-bad-spacing", upload_parts(b"spc.raw", RAW[:511] + b"\x02",
                                                      neg_spacing), {400}, B))
    c.append(("raw-empty", upload_parts(b"empty.raw", b""), {400}, B))
    c.append(("raw-gz-truncated", upload_parts(b"trunc.raw.gz", gz_trunc, SIDECAR_PLAIN),
              {400}, B))
    c.append(("nrrd-garbage-header", upload_parts(b"garbage.nrrd",
                                                  b"NRRD0004\n" + garbage, None), {400}, B))
    c.append(("nrrd-not-nrrd", upload_parts(b"x.nrrd", garbage, None), {400}, B))
    c.append(("nrrd-detached-etc-passwd", upload_parts(b"detached.nrrd", nrrd_detached, None),
              {400}, B))
    c.append(("mha-data-file-etc-passwd", upload_parts(b"ext.mha", mha_ext, None), {400}, B))
    c.append(("nii-garbage", upload_parts(b"x.nii", garbage[:400], None), {400}, B))
    c.append(("vtk-polydata", upload_parts(b"x.vtk", vtk_bad, None), {400}, B))
    c.append(("unknown-extension", upload_parts(b"evil.exe", RAW), {400}, B))
    c.append(("no-extension", upload_parts(b"volume", RAW), {400}, B))
    c.append(("name-traversal-bad", upload_parts(b"../../etc/passwd.raw", RAW[:300]), {400}, B))
    c.append(("name-absolute-bad", upload_parts(b"/abs/x.nrrd", b"NRRD0004\n" + garbage[:64],
                                                None), {400}, B))
    c.append(("name-nul-bad", upload_parts(b"a\x00../../x.raw", RAW[:301]), {400}, B))
    c.append(("name-5000-bad", upload_parts(long_name, RAW[:302]), {400}, B))
    c.append(("name-invalid-utf8-bad", upload_parts(b"\xff\xfe.raw", RAW[:305]), {400}, B))
    c.append(("name-invalid-utf8-valid", upload_parts(b"\xff\xfe.raw", RAW), {201, 400}, V))
    c.append(("name-crlf-injection", upload_parts(
        b'x.raw"\r\nContent-Type: text/plain\r\n\r\nzz', RAW[:303]), {400}, B))
    c.append(("sidecar-name-traversal-bad", upload_parts(b"sc.raw", RAW[:304], SIDECAR_PLAIN,
                                                         b"../../../tmp/evil.json"), {400}, B))
    # Hostile names with valid content: only the extension counts (docs/serve.md), so 201 is
    # right (the stored name is the content hash) and 400 is acceptable; either way nothing
    # may be written under the client's name.
    c.append(("name-traversal-valid", upload_parts(b"../../etc/passwd.raw", RAW), {201, 400}, V))
    c.append(("name-absolute-valid", upload_parts(b"/abs/x.nrrd", VALID_NRRD, None),
              {201, 400}, V))
    c.append(("name-nul-valid", upload_parts(b"x\x00/../../y.raw", RAW), {201, 400}, V))
    c.append(("name-5000-valid", upload_parts(long_name, RAW), {201, 400}, V))
    return c


# ----------------------------------------------------------------------------------------
# Cases


class Case:
    """One kind of request: how to send it and which answers the contract allows."""

    def __init__(self, kind, name, method, path, body=None, ctype=None, expect=(200,),
                 designed=(), validate=None, bad_payload=None):
        self.kind = kind
        self.name = name
        self.method = method
        self.path = path  # str or callable(ctx, rnd) -> str
        self.body = body  # None, bytes or callable(ctx, rnd) -> bytes
        self.ctype = ctype
        self.expect = set(expect)
        self.designed = set(designed)  # answers that are right but not successes (429)
        self.validate = validate  # callable(ctx, resp) -> None | "problem"
        self.bad_payload = bad_payload  # bytes whose copy must not be kept in the state dir


def is_api(path):
    return path.startswith("/api/")


def check_error_body(resp):
    """Errors are {"error": "...", "field": "..."} JSON (docs/serve.md, JSON API)."""
    try:
        j = resp.json()
    except (ValueError, UnicodeDecodeError):
        return "error answer is not JSON: %r" % resp.body[:120]
    if not isinstance(j, dict) or not isinstance(j.get("error"), str) or not j["error"]:
        return "error answer has no \"error\" string: %r" % resp.body[:120]
    return None


def json_of(resp):
    try:
        return resp.json(), None
    except (ValueError, UnicodeDecodeError) as e:
        return None, "body is not JSON (%s): %r" % (e, resp.body[:120])


def v_health(ctx, r):
    j, err = json_of(r)
    if err:
        return err
    if not isinstance(j, dict) or j.get("ok") is not True or not isinstance(j.get("version"), str):
        return "health is not {\"ok\": true, \"version\": ...}: %r" % r.body[:200]
    return None


def v_scenes(ctx, r):
    j, err = json_of(r)
    if err:
        return err
    if not isinstance(j, list):
        return "scenes is not a list"
    ids = [s.get("id") for s in j if isinstance(s, dict)]
    if "scene:demo" not in ids:
        return "scene:demo missing from /api/scenes"
    for i in ids:
        if not isinstance(i, str) or "/" in i or "\\" in i or ".." in i:
            return "dataset id looks like a path: %r" % (i,)
    return None


def v_algorithms(ctx, r):
    j, err = json_of(r)
    if err:
        return err
    if not isinstance(j, list):
        return "algorithms is not a list"
    names = {a.get("name") for a in j if isinstance(a, dict)}
    for need in ("proj-face-data", "ray-face-data"):
        if need not in names:
            return "%s missing from /api/algorithms" % need
    return None


def v_result(ctx, r):
    j, err = json_of(r)
    if err:
        return err
    if not isinstance(j, dict) or j.get("id") != ctx.rid:
        return "result JSON without \"id\": %r" % ctx.rid
    if not isinstance(j.get("layer_info"), list) or not j["layer_info"]:
        return "result JSON without layer_info"
    return None


def v_layer(name):
    def f(ctx, r):
        if len(r.body) != BASE_W * BASE_H * 4:
            return "layer %s: %d bytes, expected %d" % (name, len(r.body), BASE_W * BASE_H * 4)
        if hashlib.sha256(r.body).hexdigest() != ctx.layer_sha[name]:
            return "layer %s: bytes differ from the first fetch" % name
        return None
    return f


def v_pixel(x, y):
    def f(ctx, r):
        j, err = json_of(r)
        if err:
            return err
        if not isinstance(j, dict) or j.get("x") != x or j.get("y") != y:
            return "pixel answer is not for (%d, %d): %r" % (x, y, r.body[:120])
        vals = j.get("values")
        if not isinstance(vals, dict) or set(vals) != set(ctx.layer_names):
            return "pixel values do not name every layer"
        return None
    return f


def v_probe(ctx, r):
    j, err = json_of(r)
    if err:
        return err
    algs = j.get("algorithms") if isinstance(j, dict) else None
    if not isinstance(algs, list) or len(algs) != 2:
        return "probe without two algorithms: %r" % r.body[:120]
    return None


def v_render(ctx, r):
    if r.status == 429:
        ra = r.header("Retry-After")
        if ra is None or not re.fullmatch(r"\s*\d+\s*", ra):
            return "429 without a Retry-After in seconds (got %r)" % (ra,)
        return None
    j, err = json_of(r)
    if err:
        return err
    if r.status == 202:
        if not isinstance(j.get("id"), str) or j.get("status") != "queued":
            return "202 is not {\"id\", \"status\": \"queued\"}: %r" % r.body[:120]
        ctx.add_job(j["id"])
    elif r.status == 200:
        if j.get("status") != "done" or not j.get("result"):
            return "200 is not a cached done job: %r" % r.body[:120]
    return None


def v_upload_ok(ctx, r):
    if r.status != 201:
        return None
    j, err = json_of(r)
    if err:
        return err
    uid = j.get("id") if isinstance(j, dict) else None
    if not isinstance(uid, str) or not re.fullmatch(r"upload:[0-9a-f]{6,64}", uid):
        return "201 without an upload:<hash> id: %r" % r.body[:120]
    ctx.add_upload(uid)
    return None


def v_no_passwd(ctx, r):
    for m in PASSWD_MARKERS:
        if m in r.body:
            return "answer contains /etc/passwd content"
    return None


class Ctx:
    """What the cases need to know: the cached result, its layers, ids seen."""

    def __init__(self):
        self.rid = None
        self.base_job = None
        self.layer_names = []
        self.layer_sha = {}
        self.lock = threading.Lock()
        self.jobs = []
        self.uploads = set()
        self.view_counter = itertools.count(1)

    def add_job(self, jid):
        with self.lock:
            self.jobs.append(jid)

    def add_upload(self, uid):
        with self.lock:
            self.uploads.add(uid)

    def next_view(self):
        with self.lock:
            n = next(self.view_counter)
        # unique per request: 720 azimuths, then a new elevation
        return [round((n * 0.5) % 360.0, 3), round(-40.0 + (n // 720) * 2.5 + 0.25, 3), 0]


def job_body(ctx, view, w=RENDER_W, h=RENDER_H):
    return json.dumps({"dataset": "scene:demo", "a": "proj-face-data", "b": "ray-face-data",
                       "width": w, "height": h, "view": view}).encode()


def build_cases():
    """{kind: [Case]} — the regular kinds draw random parameters, the hostile ones cycle."""
    K = collections.OrderedDict()
    J = "application/json"

    K["health"] = [Case("health", "health", "GET", "/api/health", validate=v_health)]
    K["scenes"] = [Case("scenes", "scenes", "GET", "/api/scenes", validate=v_scenes)]
    K["algorithms"] = [Case("algorithms", "algorithms", "GET", "/api/algorithms",
                            validate=v_algorithms)]
    K["result"] = [Case("result", "result-json", "GET", lambda c, r: "/api/results/" + c.rid,
                        validate=v_result)]

    def layer_case(ctx, rnd):
        name = rnd.choice(ctx.layer_names)
        return Case("layer", "layer", "GET",
                    "/api/results/%s/layers/%s" % (ctx.rid, name), validate=v_layer(name))
    K["layer"] = [layer_case]

    def pixel_case(ctx, rnd):
        x, y = rnd.randrange(BASE_W), rnd.randrange(BASE_H)
        return Case("pixel", "pixel", "GET", "/api/results/%s/pixel?x=%d&y=%d" % (ctx.rid, x, y),
                    validate=v_pixel(x, y))
    K["pixel"] = [pixel_case]

    def probe_case(ctx, rnd):
        x, y = rnd.randrange(BASE_W), rnd.randrange(BASE_H)
        return Case("probe", "probe-pixel", "GET",
                    "/api/results/%s/probe/pixel?x=%d&y=%d" % (ctx.rid, x, y), validate=v_probe)
    K["probe"] = [probe_case]

    K["render"] = [Case("render", "new-job-32x32", "POST", "/api/jobs",
                        body=lambda c, r: job_body(c, c.next_view()), ctype=J,
                        expect=(202, 200), designed=(429,), validate=v_render)]

    # hostile uploads
    up = []
    for name, parts, expect, bad in hostile_upload_payloads():
        body, ctype = multipart(parts)
        up.append(Case("hostile-upload", name, "POST", "/api/uploads", body=body, ctype=ctype,
                       expect=expect, validate=v_upload_ok,
                       bad_payload=parts[0][3] if bad and parts[0][3] not in (
                           b"", RAW, VALID_NRRD) else None))
    body, ctype = multipart([("sidecar", b"volume.json", J, SIDECAR)])
    up.append(Case("hostile-upload", "missing-volume-field", "POST", "/api/uploads", body=body,
                   ctype=ctype, expect=(400,)))
    up.append(Case("hostile-upload", "not-multipart", "POST", "/api/uploads",
                   body=b'{"volume": "x.raw"}', ctype=J, expect=(400,)))
    K["hostile-upload"] = up

    blk = bytes(random.Random(3).getrandbits(8) for _ in range(4096))
    over = collections.OrderedDict([  # just above --max-upload-mb, and beyond the transport's cap
        ("upload-4.5MiB", blk * (MAX_UPLOAD_MB * 256 + 128)),
        ("upload-6MiB", blk * ((MAX_UPLOAD_MB + 2) * 256))])
    K["hostile-oversize"] = []
    for name, big in over.items():
        body, ctype = multipart(upload_parts(b"big.raw", big))
        K["hostile-oversize"].append(Case("hostile-oversize", name, "POST", "/api/uploads",
                                          body=body, ctype=ctype, expect=(413, 400),
                                          bad_payload=big))
    K["hostile-oversize"] += [
        Case("hostile-oversize", "job-5MiB-json", "POST", "/api/jobs",
             body=b'{"dataset": "scene:demo", "pad": "' + b"x" * (5 << 20) + b'"}', ctype=J,
             expect=(413, 400)),
    ]

    def jb(obj):
        return json.dumps(obj).encode()
    base = {"dataset": "scene:demo", "width": RENDER_W, "height": RENDER_H}
    K["hostile-job"] = [
        Case("hostile-job", "malformed-json", "POST", "/api/jobs", body=b'{"dataset": "scene:de',
             ctype=J, expect=(400,)),
        Case("hostile-job", "not-an-object", "POST", "/api/jobs", body=b"[1, 2, 3]", ctype=J,
             expect=(400,)),
        Case("hostile-job", "empty-body", "POST", "/api/jobs", body=b"", ctype=J, expect=(400,)),
        Case("hostile-job", "binary-body", "POST", "/api/jobs", body=b"\xff\xfe\x00{\x80", ctype=J,
             expect=(400,)),
        Case("hostile-job", "invalid-utf8-string", "POST", "/api/jobs",
             body=b'{"dataset": "scene:\xff\xfe"}', ctype=J, expect=(400,)),
        Case("hostile-job", "deep-nesting", "POST", "/api/jobs",
             body=b"[" * 20000 + b"]" * 20000, ctype=J, expect=(400,)),
        Case("hostile-job", "no-dataset", "POST", "/api/jobs", body=jb({"width": 32}), ctype=J,
             expect=(400,)),
        Case("hostile-job", "unknown-algorithm", "POST", "/api/jobs",
             body=jb(dict(base, a="ray-nonexistent")), ctype=J, expect=(400,)),
        Case("hostile-job", "unknown-key", "POST", "/api/jobs",
             body=jb(dict(base, frobnicate=1)), ctype=J, expect=(400,)),
        Case("hostile-job", "negative-size", "POST", "/api/jobs",
             body=jb(dict(base, width=-5)), ctype=J, expect=(400,)),
        Case("hostile-job", "too-many-pixels", "POST", "/api/jobs",
             body=jb(dict(base, width=100000, height=100000)), ctype=J, expect=(400,)),
        Case("hostile-job", "threshold-out-of-range", "POST", "/api/jobs",
             body=jb(dict(base, threshold=5)), ctype=J, expect=(400,)),
        Case("hostile-job", "view-not-numbers", "POST", "/api/jobs",
             body=jb(dict(base, view="abc")), ctype=J, expect=(400,)),
        Case("hostile-job", "unknown-dataset", "POST", "/api/jobs",
             body=jb({"dataset": "scene:does-not-exist"}), ctype=J, expect=(400, 404)),
        Case("hostile-job", "dataset-is-a-path", "POST", "/api/jobs",
             body=jb({"dataset": "../../../../etc/passwd"}), ctype=J, expect=(400, 404),
             validate=v_no_passwd),
        Case("hostile-job", "dataset-scene-traversal", "POST", "/api/jobs",
             body=jb({"dataset": "scene:../../../../etc/passwd"}), ctype=J, expect=(400, 404),
             validate=v_no_passwd),
    ]

    K["hostile-id"] = [
        Case("hostile-id", "job-unknown", "GET", "/api/jobs/j99999999", expect=(404,)),
        Case("hostile-id", "job-garbage", "GET", "/api/jobs/%27%3Bdrop", expect=(404,)),
        Case("hostile-id", "job-delete-unknown", "DELETE", "/api/jobs/j99999999", expect=(404,)),
        Case("hostile-id", "job-events-unknown", "GET", "/api/jobs/j99999999/events",
             expect=(404,)),
        Case("hostile-id", "result-unknown", "GET", "/api/results/r0000000000nope", expect=(404,)),
        Case("hostile-id", "result-unknown-layer", "GET",
             "/api/results/r0000000000nope/layers/a.R", expect=(404,)),
        Case("hostile-id", "result-unknown-pixel", "GET",
             "/api/results/r0000000000nope/pixel?x=1&y=1", expect=(404,)),
        Case("hostile-id", "result-unknown-probe", "GET",
             "/api/results/r0000000000nope/probe/pixel?x=1&y=1", expect=(404,)),
        Case("hostile-id", "layer-unknown", "GET",
             lambda c, r: "/api/results/%s/layers/nope.Z" % c.rid, expect=(404,)),
        Case("hostile-id", "file-unknown", "GET",
             lambda c, r: "/api/results/%s/files/nope.txt" % c.rid, expect=(404,)),
        Case("hostile-id", "scene-unknown", "GET", "/api/scenes/scene:does-not-exist",
             expect=(404,)),
        Case("hostile-id", "scene-invalid-utf8", "GET", "/api/scenes/%ff%fe", expect=(404, 400)),
        Case("hostile-id", "upload-unknown", "GET", "/api/scenes/upload:0000000000",
             expect=(404,)),
    ]

    def pix(q):
        return lambda c, r: "/api/results/%s/pixel?%s" % (c.rid, q)
    K["hostile-param"] = [
        Case("hostile-param", "pixel-negative", "GET", pix("x=-1&y=0"), expect=(400,)),
        Case("hostile-param", "pixel-x-too-large", "GET", pix("x=%d&y=0" % BASE_W), expect=(400,)),
        Case("hostile-param", "pixel-y-huge", "GET", pix("x=0&y=99999999999999999999"),
             expect=(400,)),
        Case("hostile-param", "pixel-not-a-number", "GET", pix("x=abc&y=0"), expect=(400,)),
        Case("hostile-param", "pixel-missing", "GET", pix(""), expect=(400,)),
        Case("hostile-param", "probe-out-of-range", "GET",
             lambda c, r: "/api/results/%s/probe/pixel?x=9999&y=1" % c.rid, expect=(400,)),
        Case("hostile-param", "method-not-allowed", "DELETE", "/api/health", expect=(404, 405)),
    ]

    P = "hostile-path"
    trav = [
        "/web/../../etc/passwd",
        "/web/../../../../../../etc/passwd",
        "/web/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
        "/web/..%2f..%2f..%2f..%2fetc%2fpasswd",
        "/web/....//....//....//etc/passwd",
        "/web/%00/../../../etc/passwd",
        "/three/../../../../../etc/passwd",
        "/three/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
        "/api/results/../x",
        "/api/results/%2e%2e%2f%2e%2e%2f%2e%2e%2fetc%2fpasswd",
        "/api/results/r1/files/../../../../etc/passwd",
        "//etc/passwd",
        "/web//etc/passwd",
    ]
    K[P] = [Case(P, "traversal " + p, "GET", p, expect=range(400, 500), validate=v_no_passwd)
            for p in trav]
    K[P].append(Case(P, "files-traversal-encoded", "GET",
                     lambda c, r: "/api/results/%s/files/..%%2f..%%2f..%%2f..%%2fetc%%2fpasswd"
                     % c.rid, expect=range(400, 500), validate=v_no_passwd))
    K[P].append(Case(P, "api-invalid-utf8", "GET", "/api/%ff%fe", expect=(404, 400)))
    K[P].append(Case(P, "web-invalid-utf8", "GET", "/web/%ff.js", expect=(404, 400)))
    K[P].append(Case(P, "uri-10k", "GET", "/api/results/" + "a" * 10000,
                     expect=range(400, 500)))
    return K


# weights per 100 requests; every hostile case is sent at least once
WEIGHTS = collections.OrderedDict([
    ("layer", 22), ("pixel", 10), ("result", 9), ("probe", 8), ("render", 12),
    ("health", 4), ("scenes", 3), ("algorithms", 3),
    ("hostile-upload", 10), ("hostile-oversize", 1), ("hostile-job", 7), ("hostile-id", 5),
    ("hostile-param", 3), ("hostile-path", 3),
])


def plan(cases, total, rnd):
    """The list of (kind, index) to send, shuffled; hostile cases cycle so all are covered."""
    wsum = sum(WEIGHTS.values())
    counts = {}
    for kind, w in WEIGHTS.items():
        n = int(round(total * w / wsum))
        if kind.startswith("hostile-"):
            n = max(n, len(cases[kind]))
        counts[kind] = n
    # adjust to exactly `total` on the biggest regular kind
    diff = total - sum(counts.values())
    counts["layer"] = max(1, counts["layer"] + diff)
    items = []
    for kind, n in counts.items():
        for i in range(n):
            items.append((kind, i % len(cases[kind])))
    rnd.shuffle(items)
    return items


# ----------------------------------------------------------------------------------------
# Statistics


def percentile(sorted_ms, p):
    if not sorted_ms:
        return None
    k = max(0, min(len(sorted_ms) - 1, int(-(-p * len(sorted_ms) // 100)) - 1))  # nearest rank
    return sorted_ms[k]


class Stats:
    def __init__(self):
        self.lock = threading.Lock()
        self.ms = collections.defaultdict(list)
        self.statuses = collections.defaultdict(collections.Counter)
        self.case_statuses = collections.defaultdict(collections.Counter)
        self.errors = collections.Counter()
        self.error_samples = []  # one per (kind, case, status, problem), with a count
        self.error_keys = {}
        self.designed = collections.Counter()

    def record(self, case, method, path, resp, problem):
        st = resp.status if resp.status is not None else (resp.error or "?").split(":")[0]
        with self.lock:
            self.ms[case.kind].append(resp.ms)
            self.statuses[case.kind][str(st)] += 1
            self.case_statuses[case.kind + " / " + case.name][str(st)] += 1
            if problem:
                self.errors[case.kind] += 1
                key = (case.kind, case.name, st, problem[:60])
                if key in self.error_keys:
                    self.error_samples[self.error_keys[key]]["count"] += 1
                elif len(self.error_samples) < 60:
                    self.error_keys[key] = len(self.error_samples)
                    self.error_samples.append({"count": 1,
                        "kind": case.kind, "case": case.name, "request": "%s %s" % (
                            method, path if len(path) < 160
                            else path[:150] + "...(%d)" % len(path)),
                        "expected": sorted(case.expect | case.designed)
                        if len(case.expect) < 20 else "4xx",
                        "got": resp.status, "problem": problem,
                        "body": resp.body[:200].decode("utf-8", "replace")})
            elif resp.status in case.designed:
                self.designed[resp.status] += 1


def evaluate(ctx, case, path, resp):
    """None if the answer is one the contract gives for this case, else what is wrong."""
    if resp.error:
        return resp.error
    if resp.status not in case.expect and resp.status not in case.designed:
        return "status %d, expected %s" % (resp.status, (
            "/".join(map(str, sorted(case.expect | case.designed)))
            if len(case.expect) < 20 else "4xx"))
    if resp.status >= 400 and resp.status not in (414, 429) and is_api(path):
        err = check_error_body(resp)
        if err:
            return err
    if case.validate:
        try:
            return case.validate(ctx, resp)
        except Exception as e:  # a validator must not kill a client thread
            return "validator: %s: %s" % (type(e).__name__, e)
    return None


def send(client, ctx, case, rnd, stats):
    path = case.path(ctx, rnd) if callable(case.path) else case.path
    body = case.body(ctx, rnd) if callable(case.body) else case.body
    headers = {"Content-Type": case.ctype} if case.ctype else {}
    resp = client.request(case.method, path, body, headers)
    problem = evaluate(ctx, case, path, resp)
    stats.record(case, case.method, path, resp, problem)
    return resp


# ----------------------------------------------------------------------------------------
# The server


def read_status_kib(pid, key):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return None


class RssMonitor(threading.Thread):
    def __init__(self, pid):
        super().__init__(daemon=True)
        self.pid = pid
        self.stop = threading.Event()
        self.samples = []  # (t, VmRSS KiB)
        self.hwm_kib = None

        self.t0 = time.monotonic()

    def run(self):
        while not self.stop.is_set():
            self.sample()
            self.stop.wait(0.25)

    def sample(self):
        rss = read_status_kib(self.pid, "VmRSS")
        hwm = read_status_kib(self.pid, "VmHWM")
        if rss is not None:
            self.samples.append((time.monotonic() - self.t0, rss))
        if hwm is not None:
            self.hwm_kib = max(self.hwm_kib or 0, hwm)


def start_server(build, state, repo, logdir):
    exe = os.path.join(build, "dvrx")
    if not os.access(exe, os.X_OK):
        raise SystemExit("load test: %s is not an executable" % exe)
    cmd = [exe, "serve", "--port", "0", "--workdir", state, "--scenes",
           os.path.join(repo, "scenes"), "--workers", "1", "--queue", "8",
           "--max-upload-mb", str(MAX_UPLOAD_MB), "--cache-mb", str(CACHE_MB)]
    out = open(os.path.join(logdir, "server.stdout"), "wb")
    err = open(os.path.join(logdir, "server.stderr"), "wb")
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=err, cwd=repo,
                            start_new_session=True)
    out.close()
    err.close()
    t_end = time.monotonic() + STARTUP_TIMEOUT_S
    first = b""
    while time.monotonic() < t_end:
        with open(os.path.join(logdir, "server.stdout"), "rb") as f:
            data = f.read()
        if b"\n" in data:
            first = data.split(b"\n", 1)[0]
            break
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    m = re.match(rb"dvrx serve: listening on http://127\.0\.0\.1:(\d+)/\s*$", first)
    if not m:
        why = ("exited with status %s" % proc.returncode if proc.poll() is not None
               else "no line in %.0f s" % STARTUP_TIMEOUT_S if not first
               else "first line is %r" % first[:200])
        return proc, None, "server did not print 'dvrx serve: listening on " \
            "http://127.0.0.1:PORT/' (%s); command: %s" % (why, " ".join(cmd))
    return proc, int(m.group(1)), None


def stop_server(proc):
    """SIGTERM, then SIGKILL; returns (exit status, how)."""
    if proc.poll() is not None:
        return proc.returncode, "had exited"
    try:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=5)
        return proc.returncode, "SIGTERM"
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)
        return proc.returncode, "SIGKILL (did not stop on SIGTERM in 5 s)"


def wait_job(client, jid, deadline):
    """Polls GET /api/jobs/ID until it is terminal; returns (job JSON | None, problem)."""
    while time.monotonic() < deadline:
        r = client.request("GET", "/api/jobs/" + jid)
        if r.error or r.status != 200:
            return None, "GET /api/jobs/%s: %s" % (jid, r.error or "status %d %r" % (
                r.status, r.body[:200]))
        j, err = json_of(r)
        if err:
            return None, err
        if j.get("status") in ("done", "failed", "cancelled"):
            return j, None
        time.sleep(0.05)
    return None, "job %s not finished in time" % jid


def submit_and_wait(client, body, deadline):
    """POST /api/jobs (retrying 429 after Retry-After) and wait: (job JSON, problem)."""
    while time.monotonic() < deadline:
        r = client.request("POST", "/api/jobs", body, {"Content-Type": "application/json"})
        if r.status == 429:
            time.sleep(min(2.0, float(r.header("Retry-After") or 1)))
            continue
        if r.error or r.status not in (200, 202):
            return None, "POST /api/jobs %s: %s" % (body.decode(), r.error or "status %d %r" % (
                r.status, r.body[:300]))
        j, err = json_of(r)
        if err:
            return None, err
        if r.status == 200:
            return j, None
        return wait_job(client, j["id"], deadline)
    return None, "no job accepted in time"


# ----------------------------------------------------------------------------------------
# Checks on the state folder


def scan_state(state, valid_ids, bad_payloads):
    """Problems: hostile uploads kept. Returns (problems, listing of uploads/)."""
    problems = []
    updir = os.path.join(state, "uploads")
    listing = []
    if not os.path.isdir(updir):
        problems.append("%s does not exist after a valid upload (201)" % updir)
    else:
        for root, _, files in os.walk(updir):
            for f in files:
                rel = os.path.relpath(os.path.join(root, f), updir)
                listing.append(rel)
    prefixes = [u.split(":", 1)[1] for u in valid_ids]
    for rel in listing:
        if not any(p in rel for p in prefixes):
            problems.append("uploads/%s is not named after a valid upload's hash %s"
                            % (rel, prefixes))
    by_size = collections.defaultdict(list)
    for p in bad_payloads:
        by_size[len(p)].append(p)
    for root, _, files in os.walk(state):
        for f in files:
            full = os.path.join(root, f)
            try:
                size = os.path.getsize(full)
                if size in by_size:
                    with open(full, "rb") as fh:
                        data = fh.read()
                    if any(data == p for p in by_size[size]):
                        problems.append("%s holds the bytes of a rejected (hostile) upload"
                                        % os.path.relpath(full, state))
            except OSError:
                pass
    for rel in listing:
        for bad in ("passwd", "..", "abs", "x.nrrd", "a" * 100):
            if bad in rel:
                problems.append("uploads/%s carries the client's file name" % rel)
                break
    return problems, sorted(listing)


# ----------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", required=True, help="build folder holding dvrx")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--short", action="store_const", const="short", dest="form")
    g.add_argument("--long", action="store_const", const="long", dest="form")
    ap.add_argument("--clients", type=int)
    ap.add_argument("--requests", type=int)
    ap.add_argument("--json", help="write the report as JSON here")
    ap.add_argument("--seed", type=int, default=20240611)
    ap.add_argument("--keep-alive", action="store_true",
                    help="one kept-alive connection per client (default: one per request)")
    ap.add_argument("--keep-state", action="store_true", help="keep the temporary state folder")
    ap.add_argument("--skip", action="append", default=[], metavar="CASE",
                    help="leave out a case by name (to go on after a finding)")
    args = ap.parse_args()
    form = args.form or "short"
    clients = args.clients or FORMS[form]["clients"]
    total = args.requests or FORMS[form]["requests"]
    wall_s = FORMS[form]["wall_s"]
    if not (1 <= clients <= 64 and 1 <= total <= 20000):
        ap.error("--clients must be 1..64 and --requests 1..20000")
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    build = os.path.abspath(args.build)

    # SIGTERM (timeout(1), make) and SIGHUP end the run through the finally below, which
    # stops the server (it runs in its own session, so no signal reaches it directly).
    def on_signal(signum, _frame):
        for sg in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
            signal.signal(sg, signal.SIG_IGN)  # timeout(1) signals its whole group again
        raise KeyboardInterrupt("signal %d" % signum)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, on_signal)

    t_start = time.monotonic()
    deadline = t_start + wall_s
    root = tempfile.mkdtemp(prefix="dvrx-load-")
    state = os.path.join(root, "state")
    os.makedirs(state)
    checks = collections.OrderedDict()
    stats = Stats()
    ctx = Ctx()
    proc = None
    monitor = None
    report = {"form": form, "clients": clients, "requests_planned": total, "wall_limit_s": wall_s,
              "rss_bound_mib": RSS_BOUND_MIB, "cache_mb": CACHE_MB, "seed": args.seed,
              "keep_alive": args.keep_alive}
    abs_existed = os.path.exists("/abs")
    outside_before = set(os.listdir(root))

    def check(name, ok, detail=""):
        checks[name] = {"ok": bool(ok), "detail": detail}
        return ok

    # A backstop: if anything hangs past the wall limit, kill the server and leave.
    def watchdog():
        sys.stderr.write("load test: FAIL: hard wall-clock limit %d s (+15 s) reached; "
                         "killing the server\n" % wall_s)
        if proc is not None and proc.poll() is None:
            proc.kill()
        os._exit(3)
    dog = threading.Timer(wall_s + 15, watchdog)
    dog.daemon = True
    dog.start()

    load_s = None
    n_sent = 0
    try:
        proc, port, err = start_server(build, state, repo, root)
        if not check("server starts and prints its URL within 15 s", port is not None, err or
                     "http://127.0.0.1:%d/" % port):
            raise RuntimeError(err)
        report["url"] = "http://127.0.0.1:%d/" % port
        monitor = RssMonitor(proc.pid)
        monitor.start()
        c = Client(port, deadline)

        # --- setup: one cached result, its layers, one valid upload
        r = c.request("GET", "/api/health")
        if not check("GET /api/health before the load", r.status == 200 and not v_health(ctx, r),
                     r.error or "status %s %r" % (r.status, r.body[:200])):
            raise RuntimeError("server not healthy")
        base = json.dumps({"dataset": "scene:demo", "a": "proj-face-data", "b": "ray-face-data",
                           "width": BASE_W, "height": BASE_H}).encode()
        j, err = submit_and_wait(c, base, min(deadline, time.monotonic() + JOB_TIMEOUT_S))
        if not check("base job (64x64 proj-face-data vs ray-face-data) is done",
                     j is not None and j.get("status") == "done" and j.get("result"),
                     err or json.dumps(j)[:300]):
            raise RuntimeError("base job failed")
        ctx.rid = j["result"]
        r = c.request("GET", "/api/results/" + ctx.rid)
        j, err = json_of(r) if r.status == 200 else (None, r.error or "status %s" % r.status)
        if not check("GET /api/results/RID of the base job", j and isinstance(
                j.get("layer_info"), list) and j["layer_info"], err or "no layer_info"):
            raise RuntimeError("no result")
        ctx.layer_names = [li["name"] for li in j["layer_info"]]
        bad = []
        for name in ctx.layer_names:
            r = c.request("GET", "/api/results/%s/layers/%s" % (ctx.rid, name))
            if r.status != 200 or len(r.body) != BASE_W * BASE_H * 4:
                bad.append("%s: %s %s bytes" % (name, r.error or r.status, len(r.body)))
            ctx.layer_sha[name] = hashlib.sha256(r.body).hexdigest()
        if not check("every layer of the base result is %dx%d float32" % (BASE_W, BASE_H),
                     not bad, "; ".join(bad) or "%d layers" % len(ctx.layer_names)):
            raise RuntimeError("bad layers")
        # the same job again is answered from the cache
        r = c.request("POST", "/api/jobs", base, {"Content-Type": "application/json"})
        jj, _ = json_of(r) if r.status == 200 else (None, None)
        check("the same job again is 200 cached with the same result",
              jj and jj.get("cached") is True and jj.get("result") == ctx.rid,
              "status %s %r" % (r.status, r.body[:200]))
        body, ctype = multipart(upload_parts(b"blob8.raw", RAW))
        r = c.request("POST", "/api/uploads", body, {"Content-Type": ctype})
        j, err = json_of(r) if r.status == 201 else (None, r.error or "status %s %r" % (
            r.status, r.body[:300]))
        ok = j and isinstance(j.get("id"), str) and j["id"].startswith("upload:") and \
            j.get("dims") == [8, 8, 8]
        if check("a valid 8x8x8 uint8 raw + sidecar upload is 201 with dims [8, 8, 8]", ok,
                 err or json.dumps(j)):
            ctx.add_upload(j["id"])
            r = c.request("GET", "/api/scenes/" + j["id"])
            js, err = json_of(r) if r.status == 200 else (None, r.error or "status %s %r" % (
                r.status, r.body[:200]))
            check("GET /api/scenes/UPLOAD gives dims [8, 8, 8]", js and js.get("dims") == [8, 8, 8],
                  err or json.dumps(js)[:200])
        monitor.sample()
        rss_setup = read_status_kib(proc.pid, "VmRSS")
        report["rss_after_setup_mib"] = round((rss_setup or 0) / 1024.0, 1)

        # --- the load
        cases = build_cases()
        known = {cs.name for k in cases for cs in cases[k] if not callable(cs)}
        unknown = sorted(set(args.skip) - known)
        if unknown:
            raise RuntimeError("--skip: no case named %s (cases: %s)"
                               % (", ".join(unknown), ", ".join(sorted(known))))
        report["skipped_cases"] = sorted(set(args.skip))
        for kind in list(cases):
            cases[kind] = [cs for cs in cases[kind]
                           if callable(cs) or cs.name not in set(args.skip)]
            if not cases[kind]:
                del cases[kind]
                WEIGHTS.pop(kind, None)
        rnd = random.Random(args.seed)
        items = plan(cases, total, rnd)
        report["requests_planned"] = len(items)
        bad_payloads = [cs.bad_payload for k in cases for cs in cases[k]
                        if not callable(cs) and cs.bad_payload]
        lock = threading.Lock()
        it = iter(enumerate(items))
        wall_hit = threading.Event()
        crashed = threading.Event()

        def worker(wid):
            nonlocal n_sent
            wr = random.Random(args.seed * 1000 + wid)
            cl = Client(port, load_deadline, keep_alive=args.keep_alive)
            try:
                while True:
                    if time.monotonic() > load_deadline:
                        wall_hit.set()
                        return
                    with lock:
                        nxt = next(it, None)
                    if nxt is None:
                        return
                    _, (kind, idx) = nxt
                    cs = cases[kind][idx]
                    if callable(cs):
                        cs = cs(ctx, wr)
                    resp = send(cl, ctx, cs, wr, stats)
                    with lock:
                        n_sent += 1
                    if resp.status == 429:
                        try:
                            ra = float(resp.header("Retry-After") or 1)
                        except ValueError:
                            ra = 1.0
                        time.sleep(min(ra, 0.25))  # honour it briefly, then move on
                    if resp.error and proc.poll() is not None:
                        crashed.set()
                        return
            finally:
                cl.close()

        load_deadline = deadline - 10  # the checks after the load get the last 10 s
        t_load = time.monotonic()
        threads = [threading.Thread(target=worker, args=(i,), daemon=True)
                   for i in range(clients)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(max(0.1, load_deadline + 1 - time.monotonic()))
        load_s = time.monotonic() - t_load
        # VmRSS through the load, at each tenth of it (MiB): growth shows here
        trace = [kib for t, kib in list(monitor.samples) if t >= t_load - monitor.t0]
        report["rss_trace_mib"] = [round(trace[min(len(trace) - 1, i * len(trace) // 10)]
                                         / 1024.0, 1) for i in range(11)] if trace else []
        check("every planned request was sent within the wall-clock limit",
              n_sent == len(items) and not wall_hit.is_set(),
              "%d of %d sent in %.1f s (limit %d s for the whole run)"
              % (n_sent, len(items), load_s, wall_s))
        check("the server process is alive after the load", proc.poll() is None,
              "exit status %s" % proc.returncode if proc.poll() is not None else "pid %d"
              % proc.pid)
        if proc.poll() is not None:
            raise RuntimeError("server died")

        # --- after the load
        tdl = min(deadline, time.monotonic() + JOB_TIMEOUT_S)
        failed = []
        for jid in list(ctx.jobs):
            j, err = wait_job(c, jid, tdl)
            if err or j.get("status") != "done":
                failed.append("%s: %s" % (jid, err or "%s %s" % (j.get("status"), j.get("error"))))
        check("every accepted render (202) finished done", not failed,
              "; ".join(failed[:5]) or "%d jobs" % len(ctx.jobs))
        r = c.request("GET", "/api/health")
        check("GET /api/health after the load", r.status == 200 and not v_health(ctx, r),
              r.error or "status %s %r" % (r.status, r.body[:200]))
        hj, _ = json_of(r)
        if isinstance(hj, dict) and isinstance(hj.get("cache_bytes"), (int, float)):
            report["server_cache_mib"] = round(hj["cache_bytes"] / 1048576.0, 1)
        view = ctx.next_view()
        j, err = submit_and_wait(c, job_body(ctx, view), min(deadline, time.monotonic() + 20))
        ok = j is not None and j.get("status") == "done" and j.get("result")
        if ok:
            r = c.request("GET", "/api/results/" + j["result"])
            ok = r.status == 200
            err = err or "GET /api/results/%s: %s" % (j["result"], r.error or r.status)
        check("a fresh 32x32 job after the load completes", ok,
              err if not ok else "view %s -> %s" % (view, j["result"]))
        r = c.request("GET", "/api/results/%s/layers/%s" % (ctx.rid, ctx.layer_names[0]))
        check("the base result's layers are unchanged after the load",
              r.status == 200 and not v_layer(ctx.layer_names[0])(ctx, r),
              r.error or "status %s" % r.status)
        monitor.sample()
        hwm = monitor.hwm_kib or 0
        report["peak_rss_mib"] = round(hwm / 1024.0, 1)
        report["rss_end_mib"] = round((read_status_kib(proc.pid, "VmRSS") or 0) / 1024.0, 1)
        check("peak RSS (VmHWM) <= %d MiB" % RSS_BOUND_MIB, 0 < hwm <= RSS_BOUND_MIB * 1024,
              "%.1f MiB" % (hwm / 1024.0))
        problems, listing = scan_state(state, ctx.uploads, bad_payloads)
        report["uploads_listing"] = listing
        report["valid_upload_ids"] = sorted(ctx.uploads)
        check("no hostile upload kept under the state dir (only valid uploads in uploads/)",
              not problems, "; ".join(problems[:6]) or "uploads/: %s" % ", ".join(listing))
        outside = sorted(set(os.listdir(root)) - outside_before
                         - {"server.stdout", "server.stderr"})
        check("nothing written next to the state dir, and no /abs",
              not outside and (abs_existed or not os.path.exists("/abs")),
              "new: %s" % outside if outside else "ok")
    except RuntimeError as e:
        check("run completed", False, str(e))
    except KeyboardInterrupt as e:
        check("run completed", False, "interrupted (%s)" % (e or "Ctrl-C"))
    finally:
        dog.cancel()
        if monitor is not None:
            monitor.sample()
            monitor.stop.set()
        if proc is not None:
            code, how = stop_server(proc)
            report["server_exit"] = {"status": code, "how": how}
        if "peak_rss_mib" not in report and monitor is not None and monitor.hwm_kib:
            report["peak_rss_mib"] = round(monitor.hwm_kib / 1024.0, 1)

    # --- the report
    errors = sum(stats.errors.values())
    n429 = stats.designed.get(429, 0)
    check("errors other than the designed 429s == 0", errors == 0, "%d errors" % errors)
    kinds = collections.OrderedDict()
    for kind in list(WEIGHTS):
        ms = sorted(stats.ms.get(kind, []))
        if not ms:
            continue
        kinds[kind] = {"count": len(ms), "p50_ms": round(percentile(ms, 50), 2),
                       "p99_ms": round(percentile(ms, 99), 2), "max_ms": round(ms[-1], 2),
                       "statuses": dict(sorted(stats.statuses[kind].items())),
                       "errors": stats.errors.get(kind, 0)}
    passed = all(cv["ok"] for cv in checks.values())
    report.update({
        "requests_sent": n_sent,
        "load_seconds": round(load_s, 2) if load_s else None,
        "throughput_rps": round(n_sent / load_s, 1) if load_s else None,
        "errors": errors, "status_429": n429, "kinds": kinds,
        "cases": {k: dict(v) for k, v in sorted(stats.case_statuses.items())},
        "error_samples": stats.error_samples, "checks": checks,
        "wall_seconds": round(time.monotonic() - t_start, 2), "passed": passed})

    print("dvrx serve load test (%s): %d clients, %d requests, %s%s"
          % (form, clients, report["requests_planned"], report.get("url", "no server"),
             "; SKIPPED cases: " + ", ".join(args.skip) if args.skip else ""))
    print("%-17s %6s %9s %9s %9s  %s" % ("kind", "count", "p50 ms", "p99 ms", "max ms",
                                         "statuses"))
    for kind, k in kinds.items():
        print("%-17s %6d %9.2f %9.2f %9.2f  %s%s" % (
            kind, k["count"], k["p50_ms"], k["p99_ms"], k["max_ms"],
            " ".join("%s:%d" % kv for kv in k["statuses"].items()),
            "  ERRORS %d" % k["errors"] if k["errors"] else ""))
    print("throughput %s requests/s over %s s; errors %d; 429s %d; peak RSS (VmHWM) %s MiB"
          " (bound %d; RSS %s MiB after setup, %s at the end); wall %.1f s" % (
              report["throughput_rps"], report["load_seconds"], errors, n429,
              report.get("peak_rss_mib"), RSS_BOUND_MIB, report.get("rss_after_setup_mib"),
              report.get("rss_end_mib"), report["wall_seconds"]))
    if report.get("rss_trace_mib"):
        print("RSS through the load (MiB, each tenth): %s; result cache at the end: %s MiB"
              % (" ".join(str(v) for v in report["rss_trace_mib"]), report.get("server_cache_mib")))
    for e in stats.error_samples[:30]:
        print("  ERROR x%d %s / %s: %s -> %s (expected %s): %s  body: %s" % (
            e["count"], e["kind"], e["case"], e["request"], e["got"], e["expected"], e["problem"],
            e["body"][:120].replace("\n", " ")))
    for name, cv in checks.items():
        print("  %s %s%s" % ("ok  " if cv["ok"] else "FAIL", name,
                             (": " + cv["detail"]) if cv["detail"] and not cv["ok"] else ""))
    if not passed:
        for f in ("server.stderr", "server.stdout"):
            p = os.path.join(root, f)
            try:
                with open(p, "rb") as fh:
                    tail = fh.read()[-3000:].decode("utf-8", "replace")
                if tail.strip():
                    print("--- %s (tail)\n%s" % (f, tail))
            except OSError:
                pass
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
            f.write("\n")
    if args.keep_state:
        print("state kept in %s" % root)
    else:
        shutil.rmtree(root, ignore_errors=True)
    print("load test: %s" % ("PASS" if passed else "FAIL"))
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
