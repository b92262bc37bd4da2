#!/bin/sh
# The load test of `dvrx serve` (docs/serve.md, "Load test"): loopback only, bounded in count
# and time, the server started and always killed by the test itself.
#   scripts/load-test.sh BUILD_DIR long|short [more options of tests/serve/load_test.py]
# long: 16 clients, 2000 requests, at most 300 s (make load-test); short: 8 clients,
# 300 requests, at most 60 s (make test-serve). The report is also written as JSON to
# BUILD_DIR/load-test.json. Exit status 0 only when every check passed.
set -eu
if [ $# -lt 2 ]; then
    echo "usage: $0 BUILD_DIR long|short [load_test.py options, e.g. --skip CASE]" >&2
    exit 2
fi
build=$1
case $2 in
    long | short) form=$2 ;;
    *)
        echo "$0: the form is long or short, not '$2'" >&2
        exit 2
        ;;
esac
shift 2
here=$(cd "$(dirname "$0")/.." && pwd)
if [ ! -x "$build/dvrx" ]; then
    echo "$0: $build/dvrx is missing: build first (make build)" >&2
    exit 2
fi
exec /usr/bin/python3 "$here/tests/serve/load_test.py" --build "$build" --"$form" \
    --json "$build/load-test.json" "$@"
