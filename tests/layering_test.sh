#!/usr/bin/env bash
# Self-test of scripts/check-layering.sh (ctest meta:layering-catches-bad-includes): the check
# passes on a plain copy of the source tree, and fails, naming the file and line, on each bad
# include or link line planted into that copy one at a time. Usage: layering_test.sh [ROOT]
set -euo pipefail

root=${1:-"$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"}
root=$(cd "$root" && pwd -P)
check="$root/scripts/check-layering.sh"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/dvrx-layering.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
tree="$tmp/tree"
mkdir -p "$tree"

# Copy the source tree: C++ files and CMake files only, the tracked ones in a git checkout
# (files deleted from the working tree are skipped), every one on a plain copy. The copy is not
# a git checkout, so this also runs the check's find(1) path.
top=$(git -C "$root" rev-parse --show-toplevel 2>/dev/null || true)
if [ -n "$top" ] && [ "$(cd "$top" && pwd -P)" = "$root" ]; then
    git -C "$root" ls-files
else
    (cd "$root" && find . \( -name '.?*' -o -path './build*' \) -prune -o -type f -print |
        sed 's|^\./||')
fi | grep -E '\.(h|hpp|cpp|cc|cxx|cmake)$|(^|/)CMakeLists\.txt$' |
    while IFS= read -r f; do
        if [ -f "$root/$f" ]; then (cd "$root" && cp --parents -- "$f" "$tree/"); fi
    done

passed=0
failed=0
ok() { passed=$((passed + 1)); echo "ok:   $1"; }
bad() { failed=$((failed + 1)); echo "FAIL: $1"; }

# 1. The copy as it is passes.
if out=$("$check" "$tree" 2>&1); then
    ok "clean copy passes ($out)"
else
    bad "clean copy fails:"
    printf '%s\n' "$out" | sed 's/^/      /'
fi

# The first file of a part with the given extension, relative to the copy.
first_file() {
    (cd "$tree" && find "$1" -maxdepth 1 -type f -name "*.$2" | LC_ALL=C sort | head -n 1)
}

# expect_caught NAME FILE PATTERN: the check exits 1 and its output holds PATTERN (FILE:LINE:).
expect_caught() {
    local name=$1 pattern=$2 out rc=0
    out=$("$check" "$tree" 2>&1) || rc=$?
    # A here-string, not printf | grep -q: with pipefail, grep -q exiting at the first match can
    # kill printf with SIGPIPE and fail the pipeline (seen once in CI on a loaded machine).
    if [ "$rc" -eq 1 ] && grep -qF -- "$pattern" <<<"$out"; then
        ok "$name: caught ($(printf '%s\n' "$out" | grep -F -- "$pattern" | head -n 1))"
    else
        bad "$name: exit $rc, expected 1 and a line with '$pattern'; output:"
        printf '%s\n' "$out" | sed 's/^/      /'
    fi
}

# plant_include NAME FILE INCLUDE: append the include to FILE, check, restore FILE.
plant_include() {
    local name=$1 file=$2 include=$3 line
    if [ -z "$file" ] || [ ! -f "$tree/$file" ]; then
        bad "$name: no file to plant into"
        return
    fi
    cp "$tree/$file" "$tmp/saved"
    printf '#include "%s"\n' "$include" >>"$tree/$file"
    line=$(wc -l <"$tree/$file")
    expect_caught "$name" "$file:$line: "
    mv "$tmp/saved" "$tree/$file"
}

# plant_link NAME PART TARGET: add TARGET to the first link line of PART/CMakeLists.txt.
plant_link() {
    local name=$1 file="$2/CMakeLists.txt" target=$3
    if [ ! -f "$tree/$file" ] || ! grep -q 'target_link_libraries(' "$tree/$file"; then
        bad "$name: $file has no target_link_libraries to plant into"
        return
    fi
    cp "$tree/$file" "$tmp/saved"
    sed -E -i "0,/target_link_libraries\(/s/(target_link_libraries\([[:space:]]*[^[:space:])]+)/\1 PRIVATE $target/" \
        "$tree/$file"
    expect_caught "$name" "$file:"
    mv "$tmp/saved" "$tree/$file"
}

# 2-5. The four bad edges the architecture names.
plant_include "raycast includes projection/" "$(first_file raycast cpp)" "projection/projector.h"
plant_include "crossval includes raycast/" "$(first_file crossval cpp)" "raycast/ray_caster.h"
plant_include "core includes io/" "$(first_file core h)" "io/scene.h"
plant_link "raycast links dvrx::io" raycast "dvrx::io"

# 6-8. The rest of the table: core links only GLM, TBB and dvrx_options; a raycast test cannot
# reach renderers/ through a test helper; a folder not in the table may not hold C++.
plant_link "core links dvrx::io" core "dvrx::io"
if [ -d "$tree/tests" ]; then
    printf '#include "tests/test_registry.h"\n' >"$tree/tests/raycast_planted_test.cpp"
    expect_caught "raycast test includes tests/test_registry.h" "tests/raycast_planted_test.cpp:1: "
    rm "$tree/tests/raycast_planted_test.cpp"
else
    bad "raycast test includes tests/test_registry.h: no tests/ in the copy"
fi
mkdir -p "$tree/widgets"
printf '#include "core/grid.h"\n' >"$tree/widgets/widget.cpp"
expect_caught "unknown folder widgets/" "widgets/: unknown folder"
rm -r "$tree/widgets"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
