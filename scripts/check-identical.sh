#!/usr/bin/env bash
# check-identical.sh BEFORE_DVRX AFTER_DVRX [OUTDIR]
#
# Proves that a refactor left every output pixel-identical: renders every scene in scenes/*.json
# from two views (the scene's own camera, and --view 35,-25,10) with BOTH binaries, for each of
# the nine algorithms (`dvrx render`), the scene's default pair (`dvrx compare --reference`) and
# the reciprocal pairs (`dvrx crossval`, one EXR per pair), and compares each BEFORE/AFTER pair
# of EXRs with scripts/exr_identical.cpp: same size, same channels (legacy names such as
# `ncells` / `ncells.a` are mapped to `metrics.ncells` / `a.ncells`, SPEC §7), every channel
# bit-identical. Header attributes (timings, command line) are not compared. The exit statuses
# of the two binaries must match too (compare and crossval exit 1 for "over tolerance").
#
# Prints one line per case and at the end "N identical, M different" and "N passed, M failed".
# Exit status: 0 when every case is identical, 1 when any differs, 2 on bad usage.
#
# Environment:
#   DVRX_ID_SIZE     image size WxH (default 48x40, non-square on purpose)
#   DVRX_ID_SKIP     extended regex; a scene whose name (file name without .json) matches is
#                    skipped; else a case whose "SCENE:ALGO" matches ("SCENE:compare",
#                    "SCENE:crossval" for those) is skipped. E.g. 'bonsai|aneurism' or
#                    '^bonsai:proj-'. Default: nothing skipped (the full run takes about 10
#                    minutes on a 2-core machine).
#   DVRX_ID_THREADS  --threads for every run (default 2)
#   DVRX_ID_RENDER_ARGS  extra arguments of the render cases, split at spaces (e.g.
#                    '--metrics none' for the image-only paths; default none)
#   DVRX_ID_TIMEOUT  seconds one dvrx run may take (default 600)
#   DVRX_ID_KEEP     1: keep the EXRs of identical cases too (default: only differing ones)
#   DVRX_ID_PARALLEL 1 (default): run BEFORE and AFTER of a case at the same time (a run is
#                    mostly serial, so this nearly halves the time on 2 cores); 0: one after
#                    the other. The [Bs/As] seconds printed per case are not benchmarks.
#
# Scenes whose volume the BEFORE binary cannot load (e.g. missing data) print SKIP with the
# reason and are not counted. All outputs go to OUTDIR (default: a fresh mktemp folder, removed
# at the end when everything is identical), never into the repository.
set -euo pipefail

usage() {
    sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' >&2
    exit 2
}
[[ $# -ge 2 && $# -le 3 ]] || usage

abspath() { # an executable given as a path or found on PATH, as an absolute path
    local p=$1
    [[ $p == */* ]] || p=$(command -v -- "$p" || true)
    [[ -n $p && -x $p && -f $p ]] || {
        echo "check-identical: $1: not an executable file" >&2
        exit 2
    }
    echo "$(cd "$(dirname -- "$p")" && pwd -P)/$(basename -- "$p")"
}
BEFORE=$(abspath "$1")
AFTER=$(abspath "$2")

SCRIPT_DIR=$(cd "$(dirname -- "${BASH_SOURCE[0]}")" && pwd -P)
REPO=$(cd "$SCRIPT_DIR/.." && pwd -P)

REMOVE_OUTDIR=0
if [[ $# -eq 3 ]]; then
    mkdir -p -- "$3"
    OUTDIR=$(cd -- "$3" && pwd -P)
else
    OUTDIR=$(mktemp -d "${TMPDIR:-/tmp}/check-identical.XXXXXX")
    REMOVE_OUTDIR=1
fi
case "$OUTDIR/" in
"$REPO"/*)
    echo "check-identical: OUTDIR $OUTDIR is inside the repository; choose a folder outside" >&2
    exit 2
    ;;
esac

SIZE=${DVRX_ID_SIZE:-48x40}
SKIP=${DVRX_ID_SKIP:-}
THREADS=${DVRX_ID_THREADS:-2}
read -r -a RENDER_ARGS <<<"${DVRX_ID_RENDER_ARGS:-}"
TIMEOUT=${DVRX_ID_TIMEOUT:-600}
KEEP=${DVRX_ID_KEEP:-0}
PARALLEL=${DVRX_ID_PARALLEL:-1}
[[ $SIZE =~ ^[0-9]+x[0-9]+$ ]] || {
    echo "check-identical: DVRX_ID_SIZE=$SIZE is not WxH" >&2
    exit 2
}
if [[ -n $SKIP ]]; then
    # A malformed regex makes [[ =~ ]] return 2; catch it here, not in the middle of a run.
    rc=0
    [[ x =~ $SKIP ]] || rc=$?
    [[ $rc -ne 2 ]] || {
        echo "check-identical: DVRX_ID_SKIP='$SKIP' is not a valid extended regex" >&2
        exit 2
    }
fi

cd "$REPO"
START=$SECONDS

# --- the comparator ---------------------------------------------------------------------------
CMP="$OUTDIR/exr_identical"
# shellcheck disable=SC2046  # pkg-config prints several words on purpose
g++ -O2 -std=c++20 -I"$REPO" "$SCRIPT_DIR/exr_identical.cpp" "$REPO/io/exr_names.cpp" \
    -o "$CMP" $(pkg-config --cflags --libs OpenEXR)
"$CMP" --self-test >/dev/null || {
    echo "check-identical: exr_identical --self-test failed" >&2
    "$CMP" --self-test >&2 || true
    exit 2
}

# --- the algorithms: from `BEFORE list`, else the nine of SPEC §4 -----------------------------
ALGOS=()
while read -r name _; do
    [[ -n $name ]] && ALGOS+=("$name")
done < <("$BEFORE" list 2>/dev/null | awk '/^Algorithms/ {on = 1; next} on && NF == 0 {exit}
                                             on && $1 ~ /^[a-z][a-z-]*$/ {print $1}')
if [[ ${#ALGOS[@]} -eq 0 ]]; then
    ALGOS=(ray-exact ray-face-data ray-face-color ray-regular ray-regular-color
        proj-gouraud proj-face-data proj-face-color proj-texture)
fi

# shellcheck disable=SC2054  # the comma is part of the --view value
VIEWS=(own 35,-25,10) # "own": the scene's camera (no --view)

echo "check-identical: BEFORE $BEFORE"
echo "check-identical: AFTER  $AFTER"
echo "check-identical: size $SIZE, threads $THREADS, ${#ALGOS[@]} algorithms," \
    "views: ${VIEWS[*]}, before/after side by side: $PARALLEL"
echo "check-identical: skip regex: ${SKIP:-(none)}; outputs in $OUTDIR"

PASSED=0
FAILED=0
SKIPPED_SCENES=()  # not loadable by BEFORE, with the reason
SKIPPED_BY_REGEX=() # matched DVRX_ID_SKIP
SKIPPED_CASES=0
FAILED_CASES=()

# run_one BIN DIR ARGS...: runs one binary with its stdout/stderr in DIR; sets RC
run_one() {
    local bin=$1 dir=$2
    shift 2
    mkdir -p -- "$dir"
    RC=0
    timeout "$TIMEOUT" "$bin" "$@" --threads "$THREADS" --quiet >"$dir/stdout" 2>"$dir/stderr" ||
        RC=$?
}

first_line() { # the first non-empty line of a file, for messages
    local l
    l=$(grep -m1 -v '^[[:space:]]*$' "$1" 2>/dev/null || true)
    echo "${l:-no message}"
}

# report LABEL OK MESSAGE
report() {
    if [[ $2 -eq 1 ]]; then
        PASSED=$((PASSED + 1))
    else
        FAILED=$((FAILED + 1))
        FAILED_CASES+=("$1")
    fi
    echo "$1: $3"
}

# run_side WHO BIN ARGS...: one binary's run of a case, called from run_case (uses its dir,
# subcommand, scene and viewargs); leaves DIR/WHO/rc and DIR/WHO/seconds.
run_side() {
    local who=$1 bin=$2 t0=$EPOCHREALTIME a
    shift 2
    local -a args=()
    for a in "$@"; do args+=("${a//@OUT@/$dir/$who/out.exr}"); done
    run_one "$bin" "$dir/$who" "$subcommand" "$scene" "${args[@]}" \
        ${viewargs[@]+"${viewargs[@]}"}
    echo "$RC" >"$dir/$who/rc"
    awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN {printf "%.1f", b - a}' >"$dir/$who/seconds"
}

# run_case SCENE VIEW KIND ALGO ALLOWED_RCS SUBCOMMAND ARGS...
#   runs `dvrx SUBCOMMAND SCENE ARGS... [--view V]` with both binaries (@OUT@ in ARGS: the
#   output EXR path), then compares every EXR the two wrote.
run_case() {
    local scene=$1 view=$2 kind=$3 algo=$4 allowed=$5 subcommand=$6
    shift 6
    local name label dir
    name=$(basename "$scene" .json)
    label="$name $view $kind $algo"
    dir="$OUTDIR/cases/$name/${view//,/_}/$kind-$algo"
    rm -rf -- "$dir"
    local -a viewargs=()
    [[ $view == own ]] || viewargs=(--view "$view")

    if [[ $PARALLEL == 1 ]]; then # the two binaries side by side (each run is mostly serial)
        local pid
        run_side before "$BEFORE" "$@" &
        pid=$!
        run_side after "$AFTER" "$@"
        wait "$pid" || true
    else
        run_side before "$BEFORE" "$@"
        run_side after "$AFTER" "$@"
    fi
    local rc_before rc_after
    rc_before=$(cat "$dir/before/rc" 2>/dev/null || echo "?")
    rc_after=$(cat "$dir/after/rc" 2>/dev/null || echo "?")
    local timing
    timing="[$(cat "$dir/before/seconds" 2>/dev/null)s/$(cat "$dir/after/seconds" 2>/dev/null)s]"

    local ok_rc=1 rcmsg=""
    if [[ $rc_before != "$rc_after" ]]; then
        ok_rc=0
        rcmsg="DIFFERENT: exit status $rc_before in BEFORE, $rc_after in AFTER"
        [[ $rc_after == [01] ]] || rcmsg+=" (AFTER: $(first_line "$dir/after/stderr"))"
        [[ $rc_before == [01] ]] || rcmsg+=" (BEFORE: $(first_line "$dir/before/stderr"))"
    elif [[ " $allowed " != *" $rc_before "* ]]; then
        ok_rc=0
        rcmsg="FAILED: both exited $rc_before (expected $allowed): $(first_line "$dir/before/stderr")"
    fi

    # The EXRs each side wrote (crossval writes out.<pair>.exr, one per pair).
    local -a files=()
    local f
    while IFS= read -r f; do files+=("$f"); done < <(
        cd "$dir" && find before after -maxdepth 1 -name '*.exr' -printf '%f\n' 2>/dev/null |
            sort -u
    )
    if [[ ${#files[@]} -eq 0 ]]; then
        report "$label" 0 "${rcmsg:-FAILED: neither binary wrote an EXR} $timing"
        return
    fi
    local all_ok=$ok_rc sub sublabel out ok
    for f in "${files[@]}"; do
        sub=${f#out}
        sub=${sub%.exr}
        sub=${sub#.}
        sublabel=$label
        [[ -z $sub ]] || sublabel="$name $view $kind $sub"
        if [[ ! -f $dir/before/$f ]]; then
            out="MISSING: file $f only in AFTER"
            ok=0
        elif [[ ! -f $dir/after/$f ]]; then
            out="MISSING: file $f only in BEFORE"
            ok=0
        else
            ok=1
            out=$("$CMP" "$dir/before/$f" "$dir/after/$f") || ok=0
        fi
        if [[ $ok_rc -eq 0 ]]; then
            ok=0
            out="$rcmsg; $out"
        fi
        [[ $ok -eq 1 ]] || all_ok=0
        report "$sublabel" "$ok" "$out $timing"
    done
    if [[ $all_ok -eq 1 && $KEEP != 1 ]]; then rm -rf -- "$dir"; fi
}

shopt -s nullglob
SCENES=(scenes/*.json)
[[ ${#SCENES[@]} -gt 0 ]] || {
    echo "check-identical: no scenes/*.json in $REPO" >&2
    exit 2
}

for scene in "${SCENES[@]}"; do
    name=$(basename "$scene" .json)
    if [[ -n $SKIP && $name =~ $SKIP ]]; then
        echo "$name: SKIP (matches DVRX_ID_SKIP='$SKIP')"
        SKIPPED_BY_REGEX+=("$name")
        continue
    fi
    # Can the BEFORE binary load the scene at all (data present, scene valid)?
    pre="$OUTDIR/cases/$name/preflight"
    rm -rf -- "$pre"
    run_one "$BEFORE" "$pre" render "$scene" --algo "${ALGOS[0]}" -o "$pre/out.exr" --size 2x2 \
        --metrics none --no-png
    if [[ $RC -ne 0 ]]; then
        reason=$(first_line "$pre/stderr")
        echo "$name: SKIP (BEFORE cannot render it, exit $RC: $reason)"
        SKIPPED_SCENES+=("$name (BEFORE exit $RC: $reason)")
        continue
    fi
    rm -rf -- "$pre"

    for view in "${VIEWS[@]}"; do
        for algo in "${ALGOS[@]}"; do
            if [[ -n $SKIP && $name:$algo =~ $SKIP ]]; then
                echo "$name $view render $algo: SKIP (matches DVRX_ID_SKIP)"
                SKIPPED_CASES=$((SKIPPED_CASES + 1))
                continue
            fi
            run_case "$scene" "$view" render "$algo" "0" \
                render --algo "$algo" -o @OUT@ --size "$SIZE" --no-png \
                ${RENDER_ARGS[@]+"${RENDER_ARGS[@]}"}
        done
        if [[ -n $SKIP && $name:compare =~ $SKIP ]]; then
            echo "$name $view compare default: SKIP (matches DVRX_ID_SKIP)"
            SKIPPED_CASES=$((SKIPPED_CASES + 1))
        else
            run_case "$scene" "$view" compare default "0 1" \
                compare -o @OUT@ --size "$SIZE" --reference
        fi
        if [[ -n $SKIP && $name:crossval =~ $SKIP ]]; then
            echo "$name $view crossval all: SKIP (matches DVRX_ID_SKIP)"
            SKIPPED_CASES=$((SKIPPED_CASES + 1))
        else
            run_case "$scene" "$view" crossval all "0 1" \
                crossval -o @OUT@ --size "$SIZE"
        fi
    done
    rmdir -- "$OUTDIR/cases/$name"/* "$OUTDIR/cases/$name" 2>/dev/null || true
done

ELAPSED=$((SECONDS - START))
echo
if [[ ${#SKIPPED_SCENES[@]} -gt 0 ]]; then
    echo "skipped scenes BEFORE cannot render (${#SKIPPED_SCENES[@]}, not counted):"
    printf '  %s\n' "${SKIPPED_SCENES[@]}"
fi
if [[ ${#SKIPPED_BY_REGEX[@]} -gt 0 ]]; then
    echo "skipped scenes matching DVRX_ID_SKIP='$SKIP' (${#SKIPPED_BY_REGEX[@]}, not counted):" \
        "${SKIPPED_BY_REGEX[*]}"
fi
[[ $SKIPPED_CASES -eq 0 ]] || echo "skipped cases (DVRX_ID_SKIP, not counted): $SKIPPED_CASES"
if [[ $FAILED -gt 0 ]]; then
    echo "differing cases:"
    printf '  %s\n' "${FAILED_CASES[@]}"
    echo "their outputs and logs: $OUTDIR/cases"
fi
echo "time: ${ELAPSED}s"
echo "$PASSED identical, $FAILED different"
echo "$PASSED passed, $FAILED failed"

if [[ $FAILED -gt 0 ]]; then
    exit 1
fi
if [[ $PASSED -eq 0 ]]; then
    echo "check-identical: no case was compared (every scene skipped?): nothing is proven" >&2
    exit 1
fi
if [[ $REMOVE_OUTDIR -eq 1 && $KEEP != 1 ]]; then
    rm -rf -- "$OUTDIR"
fi
exit 0
