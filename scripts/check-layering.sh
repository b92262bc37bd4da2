#!/usr/bin/env bash
# Layering check (docs/architecture.md): every `#include "part/..."` and the link lines of the
# bottom libraries follow the part graph below. Usage: check-layering.sh [ROOT]
# ROOT defaults to this repository. In a git checkout it reads the files git would commit
# (tracked plus untracked-but-not-ignored, so a new folder is checked before it is added); on a
# plain copy it walks the tree (hidden folders and build*/ out/ demo-out/ paper-out/ skipped).
# Only quoted includes whose first component is a part (or tests/) are checked; <...> headers
# and quoted third-party headers are not. Exit 0: no violation; 1: violations (listed on stderr
# as FILE:LINE: ...); 2: usage error.
set -euo pipefail

# ---------------------------------------------------------------------------------------------
# The part graph. One line per part: the part, then every part whose headers it may include
# (its own part is listed explicitly). A C++ file in a top-level folder that is not here is an
# error: a new part is added to this table, and to docs/architecture.md.
# ---------------------------------------------------------------------------------------------
PARTS='
core        core
io          core io
raycast     core raycast
projection  core projection
renderers   core raycast projection renderers
crossval    core io crossval
report      core io crossval report
bench       core io raycast projection renderers crossval report bench mpi
sweep       core io renderers crossval report sweep
apps        core io raycast projection renderers crossval report bench sweep serve mpi apps
serve       core io renderers crossval report serve
mpi         core io crossval sweep mpi
python      core io renderers crossval report python
fuzz        core io fuzz
scripts     io scripts
'
# tests/<part>_<feature>_test.cpp may include what <part> may, plus TESTS_PLUS; tests of the
# parts in TESTS_WITH_RENDERERS may also include renderers/ (the real algorithms are their input).
TESTS_PLUS='io tests'
TESTS_WITH_RENDERERS='renderers crossval report bench sweep apps serve mpi'
# Test helpers in tests/, by file stem, and the parts each may include. A file may include
# tests/<helper>.h when it may include every part that helper may (so a raycast test cannot
# reach renderers/ through tests/test_registry.h).
TEST_HELPERS='
test_support    core
test_scene      core io
test_registry   core renderers
catch_support   core
'
# Link lines (the target_link_libraries text of <part>/CMakeLists.txt) of these parts: a
# dvrx::<part> or dvrx_<part> target must be a part the table above allows; a part with a
# LINK_ONLY_<part> list links nothing else.
LINK_CHECKED='core raycast projection'
LINK_ONLY_core='glm::glm TBB::tbb dvrx_options'
# ---------------------------------------------------------------------------------------------

root=${1:-"$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"}
if [ ! -d "$root" ]; then
    echo "check-layering.sh: $root is not a directory" >&2
    exit 2
fi
root=$(cd "$root" && pwd -P)
cd "$root"

# The C++ files, relative to ROOT, one per line.
list_files() {
    local top
    top=$(git -C "$root" rev-parse --show-toplevel 2>/dev/null || true)
    if [ -n "$top" ] && [ "$(cd "$top" && pwd -P)" = "$root" ]; then
        git ls-files --cached --others --exclude-standard -- \
            '*.h' '*.hpp' '*.cpp' '*.cc' '*.cxx' | sort -u |
            while IFS= read -r f; do [ -f "$f" ] && printf '%s\n' "$f"; done
    else
        find . \( -name '.?*' -o -path './build*' -o -path './out' -o -path './demo-out' \
                  -o -path './paper-out' \) -prune -o \
               -type f \( -name '*.h' -o -name '*.hpp' -o -name '*.cpp' -o -name '*.cc' \
                          -o -name '*.cxx' \) -print | sed 's|^\./||' | LC_ALL=C sort
    fi
}

files=$(list_files)
nfiles=$(printf '%s' "$files" | grep -c . || true)

export PARTS TESTS_PLUS TESTS_WITH_RENDERERS TEST_HELPERS LINK_CHECKED
export LINK_ONLY_core

# One awk pass: the includes of every file, then the link lines. Prints violations on stdout,
# and as its last line "CHECKED <includes> <violations>".
result=$(printf '%s\n' "$files" | awk '
function words(s, arr,    n, i, out) {   # arr[word] = 1 for each word of s; returns the count
    n = split(s, out, /[ \t\n]+/)
    for (i = 1; i <= n; i++) if (out[i] != "") arr[out[i]] = 1
    return n
}
function joined(arr, order,    n, i, s, w, list) {  # the words of arr in the order of "order"
    n = split(order, list, /[ \t\n]+/); s = ""
    for (i = 1; i <= n; i++) { w = list[i]; if (w != "" && (w in arr)) s = s (s == "" ? "" : " ") w }
    return s
}
function violation(msg) { print msg; nviol++ }
function stem(path,    s) { s = path; sub(/.*\//, "", s); sub(/\.[^.]*$/, "", s); return s }
function subset(helper, a,    k) {          # may a file with allowed set a[] include helper?
    for (k in hparts) if (index(k, helper SUBSEP) == 1 && !((substr(k, length(helper) + 2)) in a)) return 0
    return 1
}
BEGIN {
    # The part table: allowed[part SUBSEP other] = 1; partOrder keeps the table order.
    n = split(ENVIRON["PARTS"], lines, "\n")
    partOrder = ""
    for (i = 1; i <= n; i++) {
        m = split(lines[i], w, /[ \t]+/); first = 0
        for (j = 1; j <= m; j++) {
            if (w[j] == "") continue
            if (!first) { first = 1; p = w[j]; isPart[p] = 1; partOrder = partOrder " " p; continue }
            allowed[p SUBSEP w[j]] = 1
        }
    }
    allOrder = partOrder " tests"
    words(ENVIRON["TESTS_PLUS"], testsPlus)
    words(ENVIRON["TESTS_WITH_RENDERERS"], testsRenderers)
    n = split(ENVIRON["TEST_HELPERS"], lines, "\n")
    helperOrder = ""
    for (i = 1; i <= n; i++) {
        m = split(lines[i], w, /[ \t]+/); first = 0
        for (j = 1; j <= m; j++) {
            if (w[j] == "") continue
            if (!first) { first = 1; h = w[j]; isHelper[h] = 1; helperOrder = helperOrder " " h; continue }
            hparts[h SUBSEP w[j]] = 1
        }
    }
    nviol = 0; nchecked = 0
}
{
    file = $0
    if (file == "") next
    # Which part is this file, and what may it include? ok[] holds the parts (and "tests").
    split("", ok); who = ""
    if (index(file, "/") == 0) {
        violation(file ":1: C++ file at the repository root belongs to no part (move it into a part folder)")
        next
    }
    top = substr(file, 1, index(file, "/") - 1)
    if (top == "tests") {
        s = stem(file)
        if (s in isHelper) {
            who = "tests:" s
            for (k in hparts) if (index(k, s SUBSEP) == 1) ok[substr(k, length(s) + 2)] = 1
            ok["tests"] = 1
        } else if (match(s, /^[a-z0-9]+_.*_test$/) && (substr(s, 1, index(s, "_") - 1) in isPart)) {
            tp = substr(s, 1, index(s, "_") - 1)
            who = "tests:" tp
            for (k in allowed) if (index(k, tp SUBSEP) == 1) ok[substr(k, length(tp) + 2)] = 1
            for (k in testsPlus) ok[k] = 1
            if (tp in testsRenderers) ok["renderers"] = 1
        } else {
            violation(file ":1: tests/ file is neither <part>_<feature>_test.cpp of a part in the table nor a helper in TEST_HELPERS")
            next
        }
    } else if (top in isPart) {
        who = top
        for (k in allowed) if (index(k, top SUBSEP) == 1) ok[substr(k, length(top) + 2)] = 1
    } else {
        if (!(top in unknown)) { unknown[top] = file; unknownOrder = unknownOrder " " top }
        next
    }
    okList = joined(ok, allOrder)
    if ("tests" in ok) {                     # name the helpers within reach, not all of tests/
        reach = ""
        nh = split(helperOrder, hl, " ")
        for (i = 1; i <= nh; i++) if (hl[i] != "" && subset(hl[i], ok)) reach = reach (reach == "" ? "" : ",") hl[i]
        sub(/tests$/, "tests/{" reach "}", okList)
    }
    # Every quoted include whose first component is a part or tests/.
    lineNo = 0
    while ((getline text < file) > 0) {
        lineNo++
        if (text !~ /^[ \t]*#[ \t]*include[ \t]*"/) continue
        inc = text; sub(/^[ \t]*#[ \t]*include[ \t]*"/, "", inc); sub(/".*$/, "", inc)
        if (index(inc, "/") == 0) continue
        x = substr(inc, 1, index(inc, "/") - 1)
        if (!(x in isPart) && x != "tests") continue
        nchecked++
        if (!(x in ok)) {
            violation(file ":" lineNo ": part " who " may not include " inc " (allowed: " okList ")")
        } else if (x == "tests") {
            h = stem(inc)
            if (!(h in isHelper))
                violation(file ":" lineNo ": part " who " includes " inc ", which is not a helper in TEST_HELPERS")
            else if (!subset(h, ok))
                violation(file ":" lineNo ": part " who " may not include " inc " (it reaches past the parts allowed: " okList ")")
        }
    }
    close(file)
}
END {
    nu = split(unknownOrder, ul, " ")
    for (i = 1; i <= nu; i++) if (ul[i] != "")
        violation(ul[i] "/: unknown folder holds C++ files (e.g. " unknown[ul[i]] "): add it to the part table of scripts/check-layering.sh")

    # Link lines: the tokens of every target_link_libraries(...) call in <part>/CMakeLists.txt.
    nl = split(ENVIRON["LINK_CHECKED"], lp, /[ \t]+/)
    for (i = 1; i <= nl; i++) {
        p = lp[i]; if (p == "") continue
        cm = p "/CMakeLists.txt"
        split("", only); hasOnly = words(ENVIRON["LINK_ONLY_" p], only) > 0
        onlyList = ENVIRON["LINK_ONLY_" p]
        split("", okp)
        for (k in allowed) if (index(k, p SUBSEP) == 1) okp[substr(k, length(p) + 2)] = 1
        okpList = joined(okp, partOrder)
        inCall = 0; lineNo = 0; found = 0
        if ((getline text < cm) <= 0) {
            violation(cm ":1: missing or empty: the link line of " p " cannot be checked")
            continue
        }
        do {
            lineNo++
            sub(/#.*/, "", text)                 # CMake comment
            rest = text
            while (rest != "") {
                if (!inCall) {
                    low = tolower(rest)
                    if (!match(low, /target_link_libraries[ \t]*\(/)) break
                    rest = substr(rest, RSTART + RLENGTH); inCall = 1; needTarget = 1; found = 1
                    continue
                }
                close_at = index(rest, ")")
                body = close_at ? substr(rest, 1, close_at - 1) : rest
                rest = close_at ? substr(rest, close_at + 1) : ""
                if (close_at) inCall = 0
                m = split(body, tok, /[ \t]+/)
                for (j = 1; j <= m; j++) {
                    t = tok[j]
                    if (t == "") continue
                    if (needTarget) { needTarget = 0; continue }
                    if (t ~ /^(PUBLIC|PRIVATE|INTERFACE|LINK_PUBLIC|LINK_PRIVATE|LINK_INTERFACE_LIBRARIES)$/) continue
                    if (hasOnly && !(t in only)) {
                        violation(cm ":" lineNo ": part " p " may link only " onlyList ", not " t)
                        continue
                    }
                    if (t ~ /^dvrx(::|_)/) {
                        q = t; sub(/^dvrx(::|_)/, "", q)
                        if ((q in isPart) && !(q in okp))
                            violation(cm ":" lineNo ": part " p " may not link " t " (allowed parts: " okpList ")")
                    }
                }
            }
        } while ((getline text < cm) > 0)
        close(cm)
        if (!found) violation(cm ":1: no target_link_libraries: the link line of " p " cannot be checked")
    }
    print "CHECKED " nchecked " " nviol
}')

summary=${result##*$'\n'}
violations=${result%"$summary"}
read -r _ nchecked nviol <<<"$summary"
if [ "$nviol" -ne 0 ]; then
    printf '%s' "$violations" >&2
    echo "layering: $nfiles files, $nchecked includes checked, $nviol violations" >&2
    exit 1
fi
echo "layering: $nfiles files, $nchecked includes checked, 0 violations"
