#!/usr/bin/env bash
# ctest guard: every Catch2 test case of every test binary must be registered with ctest.
# catch_discover_tests parses `--list-test-names-only` through CMake lists, where a bracket or
# a semicolon in a test name silently drops that test and every one after it (found the hard
# way: 37 of 179 tests were not run). Usage: check-test-registration.sh BUILD_DIR
set -euo pipefail
build=${1:?build dir}
listed=0
for bin in "$build"/dvrx_*_tests; do
    # Catch2 v2 exits with the number of tests listed, so its status is not checked.
    n=$({ "$bin" --list-test-names-only || true; } | grep -c .)
    listed=$((listed + n))
done
# The Catch2 tests are those ctest names <part>:... (other tests, such as this guard, are not).
registered=$(cd "$build" && ctest -N | grep -cE '^ *Test +#[0-9]+: (core|io|raycast|projection|renderers|crossval|report|bench|sweep|apps|serve|mpi):')
if [ "$listed" -ne "$registered" ]; then
    echo "test binaries list $listed test cases but ctest registers $registered:" >&2
    echo "a test name holds [ ] ; or a quote that catch_discover_tests cannot carry" >&2
    exit 1
fi
echo "all $listed test cases are registered with ctest"
