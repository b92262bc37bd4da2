#!/usr/bin/env python3
"""Tests of `make data` (scripts/fetch-data.py), offline: ctest meta:fetch-data runs the short form.

  tests/fetch_data_test.py --shared ../shared/data [--full]

1. The manifest against the local copy: every file's size and SHA-256, every payload's
   raw_sha256 (the sidecars'), and for .raw.gz that gzip -9 (mtime 0) of the payload gives the
   manifest's file bit for bit, so a download reproduces the file the scenes use.
2. A local mirror folder, --offline: files copied and verified, sidecars written; a second run
   does nothing (no file rewritten); a damaged file in data/ is replaced; a damaged or missing
   local copy is an error naming the file, and nothing is left in data/.
3. Downloads from a local HTTP server (python3 -m http.server on 127.0.0.1, a free port, started
   and stopped here, every wait bounded): the test writes each dataset's original files as the
   sources hold them (SLC with its border and run-length slices, a legacy VTK file, NRRD, VTK
   XML ImageData with zlib blocks, MetaImage with zlib, NIfTI .nii.gz, 93 slice files) from the
   local copy, with writers of its own; the tool downloads, unpacks and checks them and must
   produce the manifest's files bit for bit. A corrupted source (SHA-256 mismatch) and a missing
   one (HTTP 404) fail with a clear message and leave nothing in data/; a missing first source
   falls back to the second; a Git LFS pointer is followed to the media URL.
4. When VTK's Python module is importable (Debian python3-vtk9; optional): the files written in 3
   read back through VTK's own readers as the payload (all but NRRD), and files written by VTK's writers (VTI
   in every data mode, compressed or not, UInt32/UInt64 headers; MetaImage; NIfTI; legacy VTK)
   unpack through the tool to the array VTK wrote.

--full covers all 15 datasets in 3 (about 60 MiB of payload); the short form a subset that uses
every unpack method. Exit 0 when every check passes.
"""

import argparse
import gzip
import hashlib
import importlib.util
import json
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import urllib.parse
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOL = os.path.join(ROOT, "scripts", "fetch-data.py")
MANIFEST = os.path.join(ROOT, "data", "MANIFEST.json")
SHORT = ["bucky", "headsq", "neghip", "ironprot", "tooth", "hydrogen_orbital", "mri_t1_stroke"]
RUN_TIMEOUT = 300

failures = []
checks = 0


def check(cond, what):
    global checks
    checks += 1
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


def sha(data):
    return hashlib.sha256(data).hexdigest()


def sha_file(path):
    with open(path, "rb") as f:
        return sha(f.read())


def payload_of(shared, entry):
    data = open(os.path.join(shared, entry["file"]), "rb").read()
    return gzip.decompress(data) if entry["file"].endswith(".gz") else data


def run_tool(*args, env=None):
    e = dict(os.environ)
    e.pop("DVRX_DATA_MIRROR", None)
    e.update(env or {})
    p = subprocess.run([sys.executable, TOOL, "--manifest", MANIFEST] + list(args),
                       capture_output=True, text=True, timeout=RUN_TIMEOUT, env=e)
    return p.returncode, p.stdout, p.stderr


def leftovers(folder):
    return [n for n in os.listdir(folder) if n.startswith(".tmp-")] if os.path.isdir(folder) else []


# ---------------------------------------------------------------------------------------------
# Writers of the original formats (independent of the tool's readers).


def rle_slice(plane):
    """SLC run-length code: 0x80|n then n literal bytes, or n then one repeated byte; 0 ends."""
    out, i = bytearray(), 0
    while i < len(plane):
        j = i
        while j < len(plane) and j - i < 127 and plane[j] == plane[i]:
            j += 1
        if j - i >= 3:
            out += bytes([j - i, plane[i]])
            i = j
            continue
        j = i
        while j < len(plane) and j - i < 127 and not (
                j + 2 < len(plane) and plane[j] == plane[j + 1] == plane[j + 2]):
            j += 1
        j = max(j, i + 1)
        out += bytes([0x80 | (j - i)]) + plane[i:j]
        i = j
    return bytes(out + b"\x00")


def write_slc(payload, dims):
    """An SLC file of the payload with a one-voxel zero border on every side (as neghip.slc)."""
    nx, ny, nz = (d + 2 for d in dims)
    vol = bytearray(nx * ny * nz)
    for z in range(dims[2]):
        for y in range(dims[1]):
            src = (z * dims[1] + y) * dims[0]
            dst = ((z + 1) * ny + (y + 1)) * nx + 1
            vol[dst:dst + dims[0]] = payload[src:src + dims[0]]
    out = bytearray(b"11111\n%d %d %d 8\n1.0 1.0 1.0\n0 0 0\n1\n4 4 X" % (nx, ny, nz))
    out += bytes(range(48))  # the 4x4 icon: R, G and B planes
    for z in range(nz):
        code = rle_slice(bytes(vol[z * nx * ny:(z + 1) * nx * ny]))
        out += b"%d X" % len(code) + code
    return bytes(out), bytes(vol)


def write_vtk_legacy(payload, dims):
    head = ("# vtk DataFile Version 3.0\nIron protein\nBINARY\nDATASET STRUCTURED_POINTS\n"
            "DIMENSIONS %d %d %d\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA %d\n"
            "SCALARS scalars unsigned_char 1\nLOOKUP_TABLE default\n"
            % (dims[0], dims[1], dims[2], len(payload)))
    return head.encode() + payload + b"\n"


NRRD_TYPES = {"uint8": "uint8_t", "uint16": "uint16_t", "float32": "float", "float64": "double"}
VTK_XML_TYPES = {"uint8": "UInt8", "uint16": "UInt16", "float32": "Float32", "float64": "Float64"}
META_TYPES = {"uint8": "MET_UCHAR", "uint16": "MET_USHORT", "float32": "MET_FLOAT",
              "float64": "MET_DOUBLE"}


def write_nrrd(payload, dims, dtype):
    head = ("NRRD0004\n# Complete NRRD file format specification at:\ntype: %s\ndimension: 3\n"
            "sizes: %d %d %d\nspacings: 1 1 1\nendian: little\nencoding: raw\n\n"
            % (NRRD_TYPES[dtype], dims[0], dims[1], dims[2]))
    return head.encode() + payload


def write_vti(payload, dims, dtype, array):
    """VTK XML ImageData, appended raw, zlib blocks of 32 KiB, UInt64 headers, with a second
    array before the wanted one (so the offset and the choice by name matter)."""
    decoy = bytes(len(payload))

    def blob(data):
        bs = 32768
        blocks = [zlib.compress(data[i:i + bs]) for i in range(0, len(data), bs)]
        last = len(data) % bs
        head = struct.pack("<%dQ" % (3 + len(blocks)), len(blocks), bs, last,
                           *[len(b) for b in blocks])
        return head + b"".join(blocks)

    first, second = blob(decoy), blob(payload)
    ext = "0 %d 0 %d 0 %d" % (dims[0] - 1, dims[1] - 1, dims[2] - 1)
    xml = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" '
           'byte_order="LittleEndian" header_type="UInt64" compressor="vtkZLibDataCompressor">\n'
           '  <ImageData WholeExtent="%s" Origin="0 0 0" Spacing="1 1 1">\n'
           '    <Piece Extent="%s">\n      <PointData Scalars="%s">\n'
           '        <DataArray type="UInt8" Name="decoy" format="appended" offset="0"/>\n'
           '        <DataArray type="%s" Name="%s" format="appended" offset="%d"/>\n'
           '      </PointData>\n    </Piece>\n  </ImageData>\n'
           '  <AppendedData encoding="raw">\n   _'
           % (ext, ext, array, VTK_XML_TYPES[dtype], array, len(first)))
    return xml.encode() + first + second + b"\n  </AppendedData>\n</VTKFile>\n"


def write_metaimage(payload, dims, dtype):
    body = zlib.compress(payload, 9)
    head = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
            "CompressedData = True\nCompressedDataSize = %d\nTransformMatrix = 1 0 0 0 -1 0 0 0 -1\n"
            "DimSize = %d %d %d\nElementSpacing = 1.40625 1.40625 2.5\nElementType = %s\n"
            "ElementDataFile = LOCAL\n" % (len(body), dims[0], dims[1], dims[2], META_TYPES[dtype]))
    return head.encode() + body


def write_nifti_gz(payload, dims):
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, dims[0], dims[1], dims[2], 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 2, 8)  # datatype uint8, bitpix 8
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 0, 0, 0, 0)
    struct.pack_into("<f", h, 108, 352.0)
    struct.pack_into("<f", h, 112, 1.0)  # scl_slope
    h[344:348] = b"n+1\0"
    return gzip.compress(bytes(h) + payload, mtime=0)


def original_files(entry, payload):
    """{url: bytes} of the entry's first source, as the original repository holds it."""
    src = entry["sources"][0]
    method = src["unpack"]["method"]
    dims, dtype = entry["dims"], entry["dtype"]
    urls = src["urls"]
    if method == "copy" and len(urls) > 1:  # slices
        n = len(payload) // len(urls)
        return {u: payload[i * n:(i + 1) * n] for i, u in enumerate(urls)}
    data = {"copy": lambda: payload,
            "slc": lambda: write_slc(payload, dims)[0],
            "vtk-legacy": lambda: write_vtk_legacy(payload, dims),
            "nrrd": lambda: write_nrrd(payload, dims, dtype),
            "vti": lambda: write_vti(payload, dims, dtype,
                                     src["unpack"].get("array", "ImageScalars")),
            "metaimage": lambda: write_metaimage(payload, dims, dtype),
            "nifti": lambda: write_nifti_gz(payload, dims)}[method]()
    return {urls[0]: data}


def put(root, url, data):
    parts = urllib.parse.urlsplit(url)
    path = os.path.join(root, parts.netloc, parts.path.lstrip("/"))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)
    return path


class Server:
    """python3 -m http.server on 127.0.0.1, port chosen by the OS, stopped on exit."""

    def __init__(self, root):
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "http.server", "0", "--bind", "127.0.0.1",
             "--directory", root], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        deadline = time.time() + 20
        self.port = None
        while time.time() < deadline and self.port is None:
            line = self.proc.stdout.readline()
            if not line:
                break
            if "port" in line:
                self.port = int(line.split("port")[1].split()[0])
        if self.port is None:
            self.stop()
            raise RuntimeError("the HTTP server did not start")

    def base(self, sub):
        return "http://127.0.0.1:%d/%s" % (self.port, sub)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)


# ---------------------------------------------------------------------------------------------


def test_manifest(entries, shared, full):
    for e in entries:
        path = os.path.join(shared, e["file"])
        if not check(os.path.isfile(path), "manifest: %s is in the local copy" % e["file"]):
            continue
        data = open(path, "rb").read()
        check(len(data) == e["bytes"] and sha(data) == e["sha256"],
              "manifest: %s size %d and SHA-256 match" % (e["file"], e["bytes"]))
        side = json.load(open(os.path.join(shared, e["file"].split(".raw")[0] + ".json")))
        check(side["raw_sha256"] == e["raw_sha256"] and side["dims"] == e["dims"]
              and side["dtype"] == e["dtype"], "manifest: %s agrees with its sidecar" % e["name"])
        if e["file"].endswith(".gz") and (full or e["name"] in SHORT):
            payload = gzip.decompress(data)
            check(sha(payload) == e["raw_sha256"] and len(payload) == e["raw_bytes"],
                  "manifest: %s payload has raw_sha256" % e["name"])
            check(sha(gzip.compress(payload, compresslevel=9, mtime=0)) == e["sha256"],
                  "manifest: gzip -9 (mtime 0) of %s's payload is the manifest's file" % e["name"])
        elif not e["file"].endswith(".gz"):
            check(e["sha256"] == e["raw_sha256"], "manifest: %s is its payload" % e["name"])


def test_mirror(entries, shared, tmp):
    names = [e["name"] for e in entries if e["name"] in ("bucky", "headsq", "mri_t1_stroke",
                                                         "neghip")]
    dest = os.path.join(tmp, "mirror-dest")
    rc, out, err = run_tool("--mirror", shared, "--offline", "--dest", dest, "--only",
                            ",".join(names))
    check(rc == 0 and "%d copied" % len(names) in out,
          "mirror: %d datasets copied offline (rc %d) %s" % (len(names), rc, err.strip()))
    by_name = {e["name"]: e for e in entries}
    for n in names:
        e = by_name[n]
        path = os.path.join(dest, e["file"])
        check(os.path.isfile(path) and sha_file(path) == e["sha256"], "mirror: %s verified" % n)
        side = json.load(open(os.path.join(dest, e["file"].split(".raw")[0] + ".json")))
        check(side["dims"] == e["dims"] and side["raw_sha256"] == e["raw_sha256"]
              and side["file"] == e["file"], "mirror: %s sidecar written" % n)
    stamps = {f: os.stat(os.path.join(dest, f)).st_mtime_ns for f in os.listdir(dest)}
    rc, out, err = run_tool("--mirror", shared, "--offline", "--dest", dest, "--only",
                            ",".join(names))
    after = {f: os.stat(os.path.join(dest, f)).st_mtime_ns for f in os.listdir(dest)}
    check(rc == 0 and "%d present" % len(names) in out and stamps == after,
          "mirror: a second run does nothing (%s)" % out.strip().splitlines()[-1])
    # A damaged file in data/ is fetched again.
    bucky = os.path.join(dest, by_name["bucky"]["file"])
    with open(bucky, "r+b") as f:
        f.seek(100)
        b = f.read(1)
        f.seek(100)
        f.write(bytes([b[0] ^ 0xFF]))
    rc, out, err = run_tool("--mirror", shared, "--offline", "--dest", dest, "--only", "bucky")
    check(rc == 0 and "copied" in out and sha_file(bucky) == by_name["bucky"]["sha256"],
          "mirror: a damaged file in data/ is replaced")
    # A damaged local copy: an error naming it, nothing left in data/.
    bad = os.path.join(tmp, "bad-mirror")
    os.makedirs(bad)
    raw = bytearray(open(os.path.join(shared, by_name["bucky"]["file"]), "rb").read())
    raw[5] ^= 1
    open(os.path.join(bad, by_name["bucky"]["file"]), "wb").write(raw)
    dest2 = os.path.join(tmp, "mirror-dest-2")
    rc, out, err = run_tool("--mirror", bad, "--offline", "--dest", dest2, "--only", "bucky")
    check(rc == 1 and "SHA-256 mismatch" in err and bad in err,
          "mirror: a damaged local copy is refused: %s" % err.strip().splitlines()[0])
    check(not os.path.exists(os.path.join(dest2, by_name["bucky"]["file"]))
          and not leftovers(dest2), "mirror: nothing left in data/ after the refusal")
    # Not in the local copy and --offline: an error.
    rc, out, err = run_tool("--mirror", bad, "--offline", "--dest", dest2, "--only", "neghip")
    check(rc == 1 and "not in the local copy" in err and not leftovers(dest2)
          and not os.listdir(dest2), "mirror: a file missing offline is an error, nothing left")
    # DVRX_DATA_MIRROR names the local copy.
    dest3 = os.path.join(tmp, "mirror-dest-3")
    rc, out, err = run_tool("--offline", "--dest", dest3, "--only", "nucleon",
                            env={"DVRX_DATA_MIRROR": shared})
    check(rc == 0 and "copied" in out, "mirror: DVRX_DATA_MIRROR=folder is used")


def test_http(entries, shared, tmp, full):
    chosen = [e for e in entries if full or e["name"] in SHORT]
    by_name = {e["name"]: e for e in entries}
    web = os.path.join(tmp, "web")
    good, bad, missing, lfs = (os.path.join(web, s) for s in ("good", "bad", "missing", "lfs"))
    for e in chosen:
        for url, data in original_files(e, payload_of(shared, e)).items():
            put(good, url, data)
    # bad: bucky with one byte changed; missing: tooth absent from both sources, neghip only at
    # its second source (Open SciVis); lfs: bucky's raw URL holds an LFS pointer.
    bucky = by_name["bucky"]
    braw = bytearray(payload_of(shared, bucky))
    braw[1000] ^= 0x40
    put(bad, bucky["sources"][0]["urls"][0], bytes(braw))
    neghip = by_name["neghip"]
    put(missing, neghip["sources"][1]["urls"][0], payload_of(shared, neghip))
    os.makedirs(missing, exist_ok=True)
    url = bucky["sources"][0]["urls"][0]
    put(lfs, url, b"version https://git-lfs.github.com/spec/v1\noid sha256:%s\nsize %d\n"
        % (bucky["sha256"].encode(), bucky["bytes"]))
    put(lfs, "https://media.githubusercontent.com/media" + urllib.parse.urlsplit(url).path,
        payload_of(shared, bucky))

    server = Server(web)
    try:
        dest = os.path.join(tmp, "http-dest")
        t0 = time.time()
        rc, out, err = run_tool("--no-mirror", "--url-base", server.base("good"), "--dest", dest,
                                "--only", ",".join(e["name"] for e in chosen), "--timeout", "30")
        check(rc == 0 and "%d downloaded" % len(chosen) in out,
              "http: %d datasets downloaded, unpacked, verified (%.1f s) %s"
              % (len(chosen), time.time() - t0, err.strip()[-300:]))
        for e in chosen:
            path = os.path.join(dest, e["file"])
            check(os.path.isfile(path) and sha_file(path) == e["sha256"],
                  "http: %s (%s) is the manifest's file bit for bit"
                  % (e["name"], e["sources"][0]["unpack"]["method"]))
        check(not leftovers(dest), "http: no temporary file left")
        rc, out, err = run_tool("--no-mirror", "--url-base", server.base("good"), "--dest", dest,
                                "--only", ",".join(e["name"] for e in chosen))
        check(rc == 0 and "downloading" not in out, "http: a second run downloads nothing")

        dest = os.path.join(tmp, "http-bad")
        rc, out, err = run_tool("--no-mirror", "--url-base", server.base("bad"), "--dest", dest,
                                "--only", "bucky", "--timeout", "30")
        check(rc == 1 and "SHA-256 mismatch" in err and "bucky" in err,
              "http: a corrupted download is refused: %s" % err.strip().splitlines()[0][:160])
        check(not os.listdir(dest), "http: nothing left in data/ after the corrupted download")

        dest = os.path.join(tmp, "http-missing")
        rc, out, err = run_tool("--no-mirror", "--url-base", server.base("missing"), "--dest",
                                dest, "--only", "tooth", "--timeout", "30")
        check(rc == 1 and "HTTP 404" in err and "tooth.nrrd" in err,
              "http: a missing file is an error naming the URL: %s"
              % err.strip().splitlines()[0][:160])
        check(not os.listdir(dest), "http: nothing left in data/ after the missing file")
        rc, out, err = run_tool("--no-mirror", "--url-base", server.base("missing"), "--dest",
                                dest, "--only", "neghip", "--timeout", "30")
        path = os.path.join(dest, neghip["file"])
        check(rc == 0 and os.path.isfile(path) and sha_file(path) == neghip["sha256"],
              "http: the first source missing, the second (Open SciVis) is used")

        dest = os.path.join(tmp, "http-lfs")
        rc, out, err = run_tool("--no-mirror", "--url-base", server.base("lfs"), "--dest", dest,
                                "--only", "bucky", "--timeout", "30")
        path = os.path.join(dest, bucky["file"])
        check(rc == 0 and "media.githubusercontent.com" in out and os.path.isfile(path)
              and sha_file(path) == bucky["sha256"], "http: a Git LFS pointer is followed")
    finally:
        server.stop()
    check(server.proc.poll() is not None, "http: the server is stopped")
    return good


def load_tool():
    spec = importlib.util.spec_from_file_location("fetch_data", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_with_vtk(entries, shared, good, tmp):
    try:
        import numpy as np
        import vtk
        from vtk.util import numpy_support
    except ImportError:
        print("skip  vtk: VTK's Python module is not importable (python3-vtk9): the writers "
              "and the tool's readers are not cross-checked against VTK here")
        return
    tool = load_tool()
    by_name = {e["name"]: e for e in entries}
    vtk.vtkObject.GlobalWarningDisplayOff()

    def scalars(reader, path):
        reader.SetFileName(path)
        reader.Update()
        out = reader.GetOutput()
        return numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).tobytes(), \
            list(out.GetDimensions())

    # No NRRD: Debian's VTK 9.1 replaces vtkNrrdReader by vtkPNrrdReader, which fails without
    # MPI. (The NRRD writer's header is the one dvrx's teem reader is tested with.)
    readers = {"slc": vtk.vtkSLCReader, "vtk-legacy": vtk.vtkStructuredPointsReader,
               "vti": vtk.vtkXMLImageDataReader,
               "metaimage": vtk.vtkMetaImageReader, "nifti": vtk.vtkNIFTIImageReader}
    for e in entries:
        src = e["sources"][0]
        method = src["unpack"]["method"]
        url = src["urls"][0]
        parts = urllib.parse.urlsplit(url)
        path = os.path.join(good, parts.netloc, parts.path.lstrip("/"))
        if method not in readers or not os.path.isfile(path):
            continue
        payload = payload_of(shared, e)
        got, dims = scalars(readers[method](), path)
        if method == "slc":
            want, want_dims = write_slc(payload, e["dims"])[1], [d + 2 for d in e["dims"]]
        else:
            want, want_dims = payload, e["dims"]
        check(got == want and dims == want_dims,
              "vtk: %s as the test wrote it reads through VTK's %s as the payload"
              % (e["name"], readers[method].__name__))

    # VTK's writers → the tool's readers.
    rng = np.random.default_rng(7)
    dims = (17, 9, 13)
    cases = 0
    ok = True
    for dt, vt in ((np.uint8, vtk.VTK_UNSIGNED_CHAR), (np.uint16, vtk.VTK_UNSIGNED_SHORT),
                   (np.float32, vtk.VTK_FLOAT), (np.float64, vtk.VTK_DOUBLE)):
        a = (rng.random(dims[::-1]) * 200).astype(dt)
        img = vtk.vtkImageData()
        img.SetDimensions(*dims)
        arr = numpy_support.numpy_to_vtk(a.ravel(), deep=True, array_type=vt)
        arr.SetName("velocityMag")
        decoy = numpy_support.numpy_to_vtk(np.ones(a.size, np.float32), deep=True)
        decoy.SetName("decoy")
        img.GetPointData().AddArray(decoy)
        img.GetPointData().SetScalars(arr)
        path = os.path.join(tmp, "w.vti")
        for mode in ("appended-raw", "appended-base64", "binary"):
            for comp in (True, False):
                for hdr in (vtk.vtkXMLWriter.UInt32, vtk.vtkXMLWriter.UInt64):
                    w = vtk.vtkXMLImageDataWriter()
                    w.SetFileName(path)
                    w.SetInputData(img)
                    if mode == "binary":
                        w.SetDataModeToBinary()
                    else:
                        w.SetDataModeToAppended()
                        w.SetEncodeAppendedData(mode == "appended-base64")
                    if comp:
                        w.SetCompressorTypeToZLib()
                        w.SetBlockSize(1000)
                    else:
                        w.SetCompressorTypeToNone()
                    w.SetHeaderType(hdr)
                    w.Write()
                    for recipe in ({"method": "vti"}, {"method": "vti", "array": "velocityMag"}):
                        got, gd = tool.unpack_vti(open(path, "rb").read(), recipe)
                        cases += 1
                        ok &= got == a.tobytes() and gd == list(dims)
    check(ok, "vtk: %d VTI files from vtkXMLImageDataWriter (3 data modes, zlib or none, "
          "UInt32/UInt64 headers, 4 types) unpack to the array" % cases)

    a = (rng.random(dims[::-1]) * 255).astype(np.uint8)
    img = vtk.vtkImageData()
    img.SetDimensions(*dims)
    arr = numpy_support.numpy_to_vtk(a.ravel(), deep=True, array_type=vtk.VTK_UNSIGNED_CHAR)
    img.GetPointData().SetScalars(arr)
    mha = os.path.join(tmp, "w.mha")
    w = vtk.vtkMetaImageWriter()
    w.SetFileName(mha)
    w.SetInputData(img)
    w.SetCompression(True)
    w.Write()
    got, gd = tool.unpack_metaimage(open(mha, "rb").read(), {})
    check(got == a.tobytes() and gd == list(dims), "vtk: a compressed .mha from "
          "vtkMetaImageWriter unpacks to the array")
    nii = os.path.join(tmp, "w.nii.gz")
    w = vtk.vtkNIFTIImageWriter()
    w.SetFileName(nii)
    w.SetInputData(img)
    w.Write()
    got, gd = tool.unpack_nifti(open(nii, "rb").read(), {})
    check(got[:a.size] == a.tobytes() and gd == list(dims), "vtk: a .nii.gz from "
          "vtkNIFTIImageWriter unpacks to the array")
    legacy = os.path.join(tmp, "w.vtk")
    for name in ("scalars", None):  # SCALARS + LOOKUP_TABLE, or COLOR_SCALARS when unnamed
        arr.SetName(name)
        sp = vtk.vtkStructuredPoints()
        sp.DeepCopy(img)
        w = vtk.vtkStructuredPointsWriter()
        w.SetFileName(legacy)
        w.SetInputData(sp)
        w.SetFileTypeToBinary()
        w.Write()
        got, gd = tool.unpack_vtk_legacy(open(legacy, "rb").read(), {})
        check(got[:a.size] == a.tobytes() and gd == list(dims), "vtk: a binary legacy .vtk "
              "from vtkStructuredPointsWriter (%s) unpacks to the array"
              % ("SCALARS" if name else "COLOR_SCALARS"))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--shared", required=True, help="the local copy (../shared/data)")
    p.add_argument("--full", action="store_true", help="every dataset over HTTP")
    p.add_argument("--keep", action="store_true", help="keep the scratch folder")
    args = p.parse_args()
    if not os.path.isfile(os.path.join(args.shared, "neghip_64x64x64_uint8.json")):
        print("fetch-data test: SKIPPED: no local copy at %s" % args.shared)
        return 0
    entries = json.load(open(MANIFEST))["datasets"]
    tmp = tempfile.mkdtemp(prefix="dvrx-fetch-data-")
    start = time.time()
    try:
        test_manifest(entries, args.shared, args.full)
        test_mirror(entries, args.shared, tmp)
        good = test_http(entries, args.shared, tmp, args.full)
        test_with_vtk(entries, args.shared, good, tmp)
    finally:
        if args.keep:
            print("scratch kept: %s" % tmp)
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print("fetch-data test: %d checks, %d failed (%.1f s)" % (checks, len(failures),
                                                            time.time() - start))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
