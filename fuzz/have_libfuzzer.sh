#!/usr/bin/env bash
# Exit 0 when clang++ can build and run a libFuzzer program with ASan and UBSan, 1 otherwise.
set -u
command -v clang++ >/dev/null 2>&1 || exit 1
dir=$(mktemp -d) || exit 1
trap 'rm -rf "$dir"' EXIT
cat >"$dir/t.cpp" <<'CPP'
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }
CPP
clang++ -fsanitize=fuzzer,address,undefined "$dir/t.cpp" -o "$dir/t" >/dev/null 2>&1 || exit 1
"$dir/t" -runs=1 >/dev/null 2>&1
