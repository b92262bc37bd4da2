#!/usr/bin/env bash
# Tests of dvrx serve against a built dvrx: the real-browser test of the page
# (tests/serve/browser_test.py, headless Chromium) and, when present, the load test
# (tests/serve/load_test.py --short). Exit 0 only when every part that ran passed.
#
#   scripts/test-serve.sh BUILD_DIR
set -u
if [ $# -ne 1 ]; then
    echo "usage: $0 BUILD_DIR   (the folder holding dvrx, e.g. build)" >&2
    exit 2
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$1"
case "$build" in /*) ;; *) build="$(pwd)/$build" ;; esac
if [ ! -x "$build/dvrx" ]; then
    echo "test-serve: $build/dvrx is missing: build it first (cmake --build $1 --target dvrx)" >&2
    exit 2
fi
cd "$root"

failed=()
run_part() {
    local name="$1"; shift
    echo "== test-serve: $name: $*"
    local start=$SECONDS
    if "$@"; then
        echo "== test-serve: $name passed ($((SECONDS - start)) s)"
    else
        echo "== test-serve: $name FAILED (exit $?, $((SECONDS - start)) s)"
        failed+=("$name")
    fi
}

# The browser test stops itself (watchdog at 115 s); timeout is the backstop.
run_part "browser test" timeout -k 5 150 /usr/bin/python3 tests/serve/browser_test.py --build "$build"
if [ -f tests/serve/load_test.py ]; then
    run_part "load test" timeout -k 5 600 /usr/bin/python3 tests/serve/load_test.py --build "$build" --short
else
    echo "== test-serve: load test skipped (tests/serve/load_test.py does not exist)"
fi

if [ ${#failed[@]} -ne 0 ]; then
    echo "== test-serve: FAILED: ${failed[*]}"
    exit 1
fi
echo "== test-serve: all passed"
