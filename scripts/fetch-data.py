#!/usr/bin/env python3
"""make data: fill the project's data/ folder with the datasets the scenes use (SPEC §9).

For each entry of data/MANIFEST.json (name, file, size, SHA-256, original sources and how to
unpack them), in this order:

  1. data/FILE is there and its SHA-256 is the manifest's: nothing to do.
  2. A local copy exists (DVRX_DATA_MIRROR=folder or --mirror folder, else ../shared/data beside
     the clone): it is copied when its SHA-256 is the manifest's; a copy that differs is an error
     (nothing is downloaded in its place unless --download-on-mismatch).
  3. Otherwise each source of the entry is tried in turn: downloaded from its original URL,
     unpacked (the recipe in the manifest: the payload of an SLC, NRRD, VTK, VTI, MetaImage or
     NIfTI file, slices concatenated, a sub-block kept), the payload checked against raw_bytes
     and raw_sha256, then gzipped when the file the scenes use is .raw.gz, and that file checked
     against sha256.

Every file is written under a temporary name in data/ and renamed when verified, so a failure
or a Ctrl-C leaves nothing partial; the sidecar NAME.json (dims, dtype, spacing, provenance) is
written from the manifest after its data file. Exit status: 0 when every dataset is present and
verified, 1 when one could not be fetched or verified (each says why), 2 on bad arguments.
Python 3 standard library only. docs/inputs.md, "Where data files are found".
"""

import argparse
import base64
import gzip
import hashlib
import json
import os
import re
import shutil
import signal
import struct
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
import xml.etree.ElementTree as ET
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DTYPE_BYTES = {"uint8": 1, "int8": 1, "uint16": 2, "int16": 2, "uint32": 4, "int32": 4,
               "float32": 4, "float64": 8}
CHUNK = 1 << 20


class FetchError(Exception):
    """One dataset could not be fetched or verified; the message says which and why."""


def sha256_bytes(data):
    return hashlib.sha256(data).hexdigest()


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(CHUNK), b""):
            h.update(block)
    return h.hexdigest()


def temp_name(dest, name):
    return os.path.join(dest, ".tmp-%s-%d" % (name, os.getpid()))


def write_atomically(path, data):
    """Write bytes to a temporary name beside `path`, fsync, rename."""
    tmp = temp_name(os.path.dirname(path), os.path.basename(path))
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# ---------------------------------------------------------------------------------------------
# Downloads


def map_url(url, url_base):
    """With --url-base B, https://HOST/PATH is fetched from B/HOST/PATH (a local test server)."""
    if not url_base:
        return url
    parts = urllib.parse.urlsplit(url)
    return url_base.rstrip("/") + "/" + parts.netloc + parts.path


def lfs_media_url(url):
    """raw.githubusercontent.com serves a Git LFS pointer for LFS files; the content is here."""
    parts = urllib.parse.urlsplit(url)
    if parts.netloc != "raw.githubusercontent.com":
        return None
    return "https://media.githubusercontent.com/media" + parts.path


def download(url, args, limit):
    """The bytes at `url` (at most `limit`), following a Git LFS pointer once."""
    for attempt in range(2):
        real = map_url(url, args.url_base)
        if not args.quiet:
            print("  downloading %s" % real, flush=True)
        try:
            req = urllib.request.Request(real, headers={"User-Agent": "dvrx-make-data/1"})
            with urllib.request.urlopen(req, timeout=args.timeout) as r:
                data = r.read(limit + 1)
        except urllib.error.HTTPError as e:
            raise FetchError("%s: HTTP %d %s" % (real, e.code, e.reason))
        except (urllib.error.URLError, OSError) as e:
            reason = getattr(e, "reason", e)
            raise FetchError("%s: cannot download (%s)" % (real, reason))
        if len(data) > limit:
            raise FetchError("%s: larger than the %d bytes expected of it" % (real, limit))
        if data.startswith(b"version https://git-lfs.github.com/spec/") and attempt == 0:
            media = lfs_media_url(url)
            if not media:
                raise FetchError("%s: a Git LFS pointer, not the data" % real)
            url = media
            continue
        return data
    raise FetchError("%s: a Git LFS pointer again" % url)


# ---------------------------------------------------------------------------------------------
# Unpacking: each returns (payload bytes, dims of that payload or None).


def need(cond, what):
    if not cond:
        raise FetchError(what)


def unpack_copy(data, recipe):
    return data, None


def unpack_gunzip(data, recipe):
    try:
        return gzip.decompress(data), None
    except (OSError, EOFError, zlib.error) as e:
        raise FetchError("not a valid gzip stream (%s)" % e)


def unpack_nrrd(data, recipe):
    """The payload of an attached-header NRRD (encoding raw or gzip)."""
    need(data.startswith(b"NRRD000"), "not a NRRD file (no NRRD000x magic)")
    end = data.find(b"\n\n")
    need(end > 0, "NRRD header has no blank line before the data")
    fields = {}
    for line in data[:end].decode("latin-1").splitlines()[1:]:
        if line.startswith("#") or ":" not in line:
            continue
        key, _, value = line.partition(":")
        fields[key.strip().lower()] = value.lstrip("=").strip()
    need("data file" not in fields and "datafile" not in fields, "detached NRRD data")
    body = data[end + 2:]
    enc = fields.get("encoding", "raw").lower()
    if enc in ("gzip", "gz"):
        body = gzip.decompress(body)
    else:
        need(enc == "raw", "NRRD encoding %r is not raw or gzip" % enc)
    dims = [int(x) for x in fields.get("sizes", "").split()] or None
    return body, dims


def unpack_vtk_legacy(data, recipe):
    """The binary payload of a legacy VTK STRUCTURED_POINTS file (after the LOOKUP_TABLE line
    of SCALARS, or the COLOR_SCALARS line)."""
    need(data.startswith(b"# vtk DataFile"), "not a legacy VTK file")
    m = re.search(rb"\n(LOOKUP_TABLE|COLOR_SCALARS) [^\n]*\n", data)
    need(m is not None, "legacy VTK file without a LOOKUP_TABLE or COLOR_SCALARS line")
    d = re.search(rb"\nDIMENSIONS\s+(\d+)\s+(\d+)\s+(\d+)", data[:m.start() + 1])
    dims = [int(x) for x in d.groups()] if d else None
    # Legacy VTK binary is big-endian; swap_bytes below makes it little-endian.
    return data[m.end():], dims


def unpack_nifti(data, recipe):
    """The voxels of a NIfTI-1 file (.nii or .nii.gz) from vox_offset on."""
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    need(len(data) >= 352, "too short for a NIfTI-1 header")
    little = struct.unpack("<i", data[:4])[0] == 348
    need(little or struct.unpack(">i", data[:4])[0] == 348, "not a NIfTI-1 file (sizeof_hdr)")
    e = "<" if little else ">"
    dim = struct.unpack(e + "8h", data[40:56])
    vox_offset = int(struct.unpack(e + "f", data[108:112])[0])
    need(352 <= vox_offset <= len(data), "NIfTI vox_offset %d is outside the file" % vox_offset)
    return data[vox_offset:], list(dim[1:1 + min(dim[0], 3)])


def unpack_metaimage(data, recipe):
    """The payload of a MetaImage .mha with ElementDataFile = LOCAL (zlib when compressed)."""
    fields, pos = {}, 0
    while True:
        nl = data.find(b"\n", pos)
        need(nl >= 0 and nl - pos < 65536, "MetaImage header without ElementDataFile")
        key, _, value = data[pos:nl].decode("latin-1").partition("=")
        fields[key.strip()] = value.strip()
        pos = nl + 1
        if key.strip() == "ElementDataFile":
            break
    need(fields["ElementDataFile"] == "LOCAL", "MetaImage data is not LOCAL")
    body = data[pos:]
    if fields.get("CompressedData", "False").lower() == "true":
        try:
            body = zlib.decompress(body)
        except zlib.error as e:
            raise FetchError("MetaImage zlib data is corrupt (%s)" % e)
    dims = [int(x) for x in fields.get("DimSize", "").split()] or None
    return body, dims


def unpack_slc(data, recipe):
    """The voxels of an SLC file (as vtkSLCReader reads it: an ASCII header, an RGB icon, then
    each z slice raw or run-length encoded)."""
    pos = 0

    def token():
        nonlocal pos
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        need(pos > start, "SLC header ends early")
        return data[start:pos].decode("latin-1")

    def literal_x():
        nonlocal pos
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        need(data[pos:pos + 1] == b"X", "SLC: expected 'X' at byte %d" % pos)
        pos += 1

    need(token() == "11111", "not an SLC file (magic 11111)")
    nx, ny, nz, bits = (int(token()) for _ in range(4))
    need(bits == 8, "SLC with %d bits per voxel" % bits)
    for _ in range(3 + 3):  # spacing, unit type, data origin, data modulation
        token()
    compression = int(token())
    iw, ih = int(token()), int(token())
    literal_x()
    pos += 3 * iw * ih  # the icon's R, G and B planes
    plane = nx * ny
    out = bytearray()
    for z in range(nz):
        if compression == 0:
            need(pos + plane <= len(data), "SLC slice %d is truncated" % z)
            out += data[pos:pos + plane]
            pos += plane
            continue
        need(compression == 1, "unknown SLC compression %d" % compression)
        size = int(token())
        literal_x()
        chunk, pos = data[pos:pos + size], pos + size
        need(len(chunk) == size, "SLC slice %d is truncated" % z)
        start, i = len(out), 0
        while i < len(chunk):
            c = chunk[i]
            i += 1
            run = c & 0x7F
            if not run:
                break
            if c & 0x80:
                out += chunk[i:i + run]
                i += run
            else:
                out += bytes([chunk[i]]) * run
                i += 1
        need(len(out) - start == plane, "SLC slice %d decodes to %d bytes, not %d"
             % (z, len(out) - start, plane))
    return bytes(out), [nx, ny, nz]


VTK_TYPES = {"Int8": 1, "UInt8": 1, "Int16": 2, "UInt16": 2, "Int32": 4, "UInt32": 4,
             "Int64": 8, "UInt64": 8, "Float32": 4, "Float64": 8}
VTK_DTYPES = {"UInt8": "uint8", "Int8": "int8", "UInt16": "uint16", "Int16": "int16",
              "UInt32": "uint32", "Int32": "int32", "Float32": "float32", "Float64": "float64"}


def unpack_vti(data, recipe):
    """One point-data array of a VTK XML ImageData file: inline or appended, raw or base64,
    plain or zlib-compressed (vtkZLibDataCompressor), UInt32 or UInt64 headers."""
    # The XML part ends where the appended data starts (raw bytes are not XML).
    cut = data.find(b"<AppendedData")
    appended = b""
    if cut >= 0:
        under = data.find(b"_", data.find(b">", cut)) + 1
        need(under > 0, "VTI AppendedData without '_'")
        tail = data.rfind(b"</AppendedData>")
        need(tail >= under, "VTI AppendedData is not closed")
        appended = data[under:tail]  # binary: each array's length comes from its header
        xml_text = data[:cut] + b"</VTKFile>"
        encoding = re.search(rb'encoding="(\w+)"', data[cut:under])
        appended_b64 = bool(encoding) and encoding.group(1) == b"base64"
    else:
        xml_text, appended_b64 = data, False
    try:
        root = ET.fromstring(xml_text)
    except ET.ParseError as e:
        raise FetchError("VTI XML does not parse (%s)" % e)
    need(root.get("type") == "ImageData", "not a VTK ImageData file")
    little = root.get("byte_order", "LittleEndian") == "LittleEndian"
    header = {"UInt32": "I", "UInt64": "Q"}[root.get("header_type", "UInt32")]
    e = "<" if little else ">"
    hsize = struct.calcsize(header)
    compressed = root.get("compressor") is not None
    need(not compressed or root.get("compressor") == "vtkZLibDataCompressor",
         "VTI compressor %s" % root.get("compressor"))
    piece = root.find("ImageData/Piece")
    need(piece is not None, "VTI without a Piece")
    extent = [int(x) for x in piece.get("Extent").split()]
    dims = [extent[1] - extent[0] + 1, extent[3] - extent[2] + 1, extent[5] - extent[4] + 1]
    arrays = piece.findall("PointData/DataArray")
    want = recipe.get("array") or piece.find("PointData").get("Scalars")
    chosen = [a for a in arrays if a.get("Name") == want] if want else arrays
    need(len(chosen) == 1, "VTI: cannot choose the array (%s; found %s)"
         % (want or "no name", [a.get("Name") for a in arrays]))
    arr = chosen[0]
    need(int(arr.get("NumberOfComponents", "1")) == 1, "VTI array has several components")
    fmt = arr.get("format")

    def words(raw, n):
        return struct.unpack_from(e + header * n, raw, 0)

    def blocks(sizes, nblocks, bsize, last, body):
        out, off = bytearray(), 0
        for i, size in enumerate(sizes):
            try:
                block = zlib.decompress(body[off:off + size])
            except zlib.error as err:
                raise FetchError("VTI block %d is corrupt (%s)" % (i, err))
            want_len = last if (i == nblocks - 1 and last) else bsize
            need(len(block) == want_len, "VTI block %d has %d bytes, not %d"
                 % (i, len(block), want_len))
            out += block
            off += size
        return bytes(out)

    def b64run(text, at, nbytes):
        """`nbytes` bytes of the base64 run starting at character `at`; (bytes, chars used)."""
        chars = 4 * ((nbytes + 2) // 3)
        try:
            raw = base64.b64decode(text[at:at + chars], validate=True)
        except ValueError as err:
            raise FetchError("VTI base64 data is corrupt (%s)" % err)
        need(len(raw) >= nbytes, "VTI base64 data ends early")
        return raw[:nbytes], chars

    def from_raw(raw):
        """Appended raw bytes: the header words, then the data."""
        if not compressed:
            (nbytes,) = words(raw, 1)
            need(len(raw) >= hsize + nbytes, "VTI appended data ends early")
            return raw[hsize:hsize + nbytes]
        nblocks, bsize, last = words(raw, 3)
        sizes = struct.unpack_from(e + header * nblocks, raw, 3 * hsize)
        start = (3 + nblocks) * hsize
        return blocks(sizes, nblocks, bsize, last, raw[start:])

    def from_base64(text):
        """Base64 (inline or appended): uncompressed, the header and data are one run;
        compressed, the header is one run and the blocks another (vtkXMLWriter)."""
        if not compressed:
            (nbytes,) = words(b64run(text, 0, hsize)[0], 1)
            return b64run(text, 0, hsize + nbytes)[0][hsize:]
        nblocks, bsize, last = words(b64run(text, 0, 3 * hsize)[0], 3)
        head, used = b64run(text, 0, (3 + nblocks) * hsize)
        sizes = struct.unpack_from(e + header * nblocks, head, 3 * hsize)
        return blocks(sizes, nblocks, bsize, last, b64run(text, used, sum(sizes))[0])

    if fmt == "appended":
        offset = int(arr.get("offset"))
        if appended_b64:
            return from_base64(re.sub(rb"\s", b"", appended)[offset:]), dims
        return from_raw(appended[offset:]), dims
    need(fmt == "binary", "VTI array format %r (ascii is not supported)" % fmt)
    return from_base64(re.sub(r"\s", "", arr.text or "").encode()), dims


UNPACK = {"copy": unpack_copy, "gunzip": unpack_gunzip, "nrrd": unpack_nrrd,
          "vtk-legacy": unpack_vtk_legacy, "nifti": unpack_nifti, "metaimage": unpack_metaimage,
          "slc": unpack_slc, "vti": unpack_vti}


def swap_bytes(payload, size):
    """Big-endian samples of `size` bytes to little-endian."""
    if size == 1:
        return payload
    out = bytearray(payload)
    for k in range(size):
        out[k::size] = payload[size - 1 - k::size]
    return bytes(out)


def crop(payload, dims, size, box):
    """Keep [x0,x1)×[y0,y1)×[z0,z1) of a C-order [z][y][x] array of `dims`."""
    need(dims is not None and len(dims) == 3, "crop needs the source's dims")
    nx, ny, nz = dims
    need(len(payload) >= nx * ny * nz * size, "payload shorter than its dims %s" % dims)
    (x0, x1), (y0, y1), (z0, z1) = box
    need(0 <= x0 < x1 <= nx and 0 <= y0 < y1 <= ny and 0 <= z0 < z1 <= nz,
         "crop %s outside dims %s" % (box, dims))
    out = bytearray()
    for z in range(z0, z1):
        for y in range(y0, y1):
            row = ((z * ny + y) * nx) * size
            out += payload[row + x0 * size:row + x1 * size]
    return bytes(out)


def payload_from_source(entry, source, args):
    """Download and unpack one source of an entry: the payload the sidecar's raw_sha256 names."""
    recipe = source.get("unpack", {"method": "copy"})
    method = recipe.get("method", "copy")
    need(method in UNPACK, "manifest: unknown unpack method %r" % method)
    limit = int(source.get("max_bytes", 4 * entry["raw_bytes"] + (1 << 20)))
    data = b"".join(download(u, args, limit) for u in source["urls"])
    payload, dims = UNPACK[method](data, recipe)
    size = DTYPE_BYTES[entry["dtype"]]
    if recipe.get("big_endian", method == "vtk-legacy"):
        payload = swap_bytes(payload[:(len(payload) // size) * size], size)
    if "crop" in recipe:
        payload = crop(payload, dims, size, recipe["crop"])
    if recipe.get("trim", method in ("vtk-legacy", "nifti")):
        payload = payload[:entry["raw_bytes"]]  # what follows the samples is not data
    need(len(payload) == entry["raw_bytes"], "the unpacked payload has %d bytes, not %d"
         % (len(payload), entry["raw_bytes"]))
    got = sha256_bytes(payload)
    need(got == entry["raw_sha256"], "SHA-256 mismatch: the unpacked payload has %s, the "
         "manifest says %s" % (got, entry["raw_sha256"]))
    return payload


# ---------------------------------------------------------------------------------------------
# One dataset


def file_ok(path, entry):
    """Present and the manifest's file: its SHA-256, or for a .gz written by another zlib (a
    different stream of the same payload) the payload's raw_sha256."""
    if not os.path.isfile(path):
        return False
    if os.path.getsize(path) == entry["bytes"] and sha256_file(path) == entry["sha256"]:
        return True
    if not entry["file"].endswith(".gz"):
        return False
    try:
        with gzip.open(path, "rb") as f:
            return sha256_bytes(f.read(entry["raw_bytes"] + 1)) == entry["raw_sha256"]
    except (OSError, EOFError, zlib.error):
        return False


def sidecar_text(entry):
    side = {"file": entry["file"]}
    side.update(entry["sidecar"])
    side["raw_sha256"] = entry["raw_sha256"]
    return json.dumps(side, indent=2) + "\n"


def write_sidecar(dest, entry):
    path = os.path.join(dest, entry["file"].split(".raw")[0] + ".json")
    text = sidecar_text(entry).encode()
    if not (os.path.isfile(path) and open(path, "rb").read() == text):
        write_atomically(path, text)


def fetch_one(entry, dest, mirror, args):
    """Make dest/FILE the manifest's file; returns how ("present", "copied", "downloaded")."""
    target = os.path.join(dest, entry["file"])
    if file_ok(target, entry):
        write_sidecar(dest, entry)
        return "present"
    if os.path.exists(target) and not args.quiet:
        print("  %s is there but is not the manifest's file: fetching it again" % target)

    # A local copy: taken only when it is exactly the manifest's file.
    if mirror:
        local = os.path.join(mirror, entry["file"])
        if os.path.isfile(local):
            got = sha256_file(local)
            if got == entry["sha256"] and os.path.getsize(local) == entry["bytes"]:
                tmp = temp_name(dest, entry["file"])
                try:
                    shutil.copyfile(local, tmp)
                    need(sha256_file(tmp) == entry["sha256"], "%s changed while copied" % local)
                    os.replace(tmp, target)
                finally:
                    if os.path.exists(tmp):
                        os.unlink(tmp)
                write_sidecar(dest, entry)
                return "copied"
            if not args.download_on_mismatch:
                raise FetchError("SHA-256 mismatch: the local copy %s has %s, the manifest says "
                                 "%s (a damaged copy? remove it, or pass --download-on-mismatch)"
                                 % (local, got, entry["sha256"]))
    if args.offline:
        raise FetchError("not in the local copy %s and --offline forbids downloading"
                         % (mirror or "(none)"))

    # The original sources, in turn.
    errors = []
    for source in entry["sources"]:
        try:
            payload = payload_from_source(entry, source, args)
        except FetchError as e:
            errors.append(str(e))
            if not args.quiet:
                print("  %s" % e)
            continue
        data = gzip.compress(payload, compresslevel=9, mtime=0) \
            if entry["file"].endswith(".gz") else payload
        if sha256_bytes(data) != entry["sha256"] and not args.quiet:
            # The payload is verified; only the gzip stream (another zlib) differs.
            print("  note: the payload is verified; this zlib's gzip stream differs from the "
                  "manifest's %s" % entry["sha256"])
        write_atomically(target, data)
        write_sidecar(dest, entry)
        return "downloaded"
    raise FetchError("; ".join(errors) or "no source in the manifest")


def on_terminate(signum, frame):
    raise KeyboardInterrupt


def default_mirror():
    env = os.environ.get("DVRX_DATA_MIRROR")
    if env:
        return env
    beside = os.path.join(os.path.dirname(ROOT), "shared", "data")
    return beside if os.path.isdir(beside) else None


def main():
    p = argparse.ArgumentParser(description="Fetch the datasets the scenes use into data/ "
                                "(make data; docs/inputs.md).")
    p.add_argument("--manifest", default=os.path.join(ROOT, "data", "MANIFEST.json"))
    p.add_argument("--dest", help="the folder to fill (default: the manifest's folder)")
    p.add_argument("--mirror", help="a local copy to take files from (default: "
                   "$DVRX_DATA_MIRROR, else ../shared/data beside the clone when there)")
    p.add_argument("--no-mirror", action="store_true", help="ignore any local copy")
    p.add_argument("--offline", action="store_true", help="never download")
    p.add_argument("--download-on-mismatch", action="store_true",
                   help="download a dataset whose local copy has the wrong SHA-256")
    p.add_argument("--only", help="comma-separated dataset names (default: all)")
    p.add_argument("--url-base", help=argparse.SUPPRESS)  # tests: https://H/P → BASE/H/P
    p.add_argument("--timeout", type=float, default=60.0, help="seconds per download")
    p.add_argument("--list", action="store_true", help="list the datasets and exit")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args()

    try:
        with open(args.manifest, encoding="utf-8") as f:
            manifest = json.load(f)
    except (OSError, ValueError) as e:
        print("make data: cannot read the manifest %s: %s" % (args.manifest, e), file=sys.stderr)
        return 2
    entries = manifest["datasets"]
    if args.list:
        for e in entries:
            print("%-18s %-46s %10d bytes  %s" % (e["name"], e["file"], e["bytes"],
                                                  e["sources"][0]["urls"][0]))
        return 0
    if args.only:
        names = args.only.split(",")
        unknown = sorted(set(names) - {e["name"] for e in entries})
        if unknown:
            print("make data: --only: unknown dataset(s) %s (see --list)" % ", ".join(unknown),
                  file=sys.stderr)
            return 2
        entries = [e for e in entries if e["name"] in names]
    dest = os.path.abspath(args.dest or os.path.dirname(os.path.abspath(args.manifest)))
    mirror = None if args.no_mirror else (args.mirror or default_mirror())
    os.makedirs(dest, exist_ok=True)
    # A SIGTERM ends like Ctrl-C: the temporary files are removed on the way out.
    signal.signal(signal.SIGTERM, on_terminate)

    start, failed, counts = time.time(), [], {}
    try:
        for e in entries:
            try:
                how = fetch_one(e, dest, mirror, args)
            except FetchError as err:
                failed.append(e["name"])
                print("make data: %s (%s): %s" % (e["name"], e["file"], err), file=sys.stderr)
                continue
            counts[how] = counts.get(how, 0) + 1
            if not args.quiet and how != "present":
                print("  %-18s %s" % (e["name"], how), flush=True)
    except KeyboardInterrupt:
        print("\nmake data: interrupted (nothing partial is left in %s)" % dest, file=sys.stderr)
        return 130
    summary = ", ".join("%d %s" % (n, how) for how, n in sorted(counts.items())) or "nothing"
    if not args.quiet:
        print("make data: %s in %s (%.1f s)%s" % (summary, dest, time.time() - start,
              "" if not mirror else " [local copy: %s]" % mirror))
    if failed:
        print("make data: FAILED for %d of %d: %s" % (len(failed), len(entries),
              ", ".join(failed)), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
