#!/usr/bin/env bash
# The Python module's tests (make test-python; docs/python.md): pytest over tests/python and the
# examples in examples/python/ (headless, Agg), against the module and the dvrx command of the
# build folder BUILD (default: build). Pictures go to BUILD/python-out/; each is checked to be
# non-blank. Fails when the module was not built (pybind11-dev / python3-dev missing).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$(cd "${1:-build}" && pwd)"
PYTHON="${PYTHON:-/usr/bin/python3}"
cd "$ROOT"

if ! compgen -G "$BUILD/python/dvrx/_dvrx*.so" >/dev/null; then
    echo "test-python: FAILED: the module is not built at $BUILD/python/dvrx" >&2
    echo "  (install pybind11-dev python3-dev python3-numpy: make deps-python, then rebuild)" >&2
    exit 1
fi
if [[ ! -x "$BUILD/dvrx" ]]; then
    echo "test-python: FAILED: the dvrx command is not built at $BUILD/dvrx" >&2
    exit 1
fi

export PYTHONPATH="$BUILD/python${PYTHONPATH:+:$PYTHONPATH}"
export DVRX_BUILD_DIR="$BUILD"
# The scenes' data files through the data search path (docs/inputs.md), as the ctest suites do.
if [[ -z "${DVRX_DATA:-}" && -d "$ROOT/../shared/data" ]]; then
    export DVRX_DATA="$ROOT/../shared/data"
fi
export MPLBACKEND=Agg
export PYTHONDONTWRITEBYTECODE=1
OUT="$BUILD/python-out"
rm -rf "$OUT"
mkdir -p "$OUT"

"$PYTHON" -c 'import dvrx; print("test-python: dvrx", dvrx.version, "from", dvrx.__file__)'
"$PYTHON" -m pytest -q -p no:cacheprovider tests/python

# The examples, and their pictures checked non-blank (more than one colour).
for example in examples/python/*.py; do
    name="$(basename "$example" .py)"
    echo "test-python: example $example"
    "$PYTHON" "$example" "$OUT/$name"
done
"$PYTHON" - "$OUT" <<'EOF'
import pathlib, sys
import matplotlib.image as mpimg
pictures = sorted(pathlib.Path(sys.argv[1]).rglob("*.png"))
if not pictures:
    sys.exit("test-python: FAILED: the examples wrote no picture")
for p in pictures:
    img = mpimg.imread(p)
    if img.std() == 0:
        sys.exit(f"test-python: FAILED: {p} is blank")
    print(f"test-python: {p} ok ({img.shape[1]}x{img.shape[0]}, not blank)")
EOF
echo "test-python: passed"
