#!/usr/bin/env bash
# End to end: `migumi cam` writes the programs of every joint in joints/ at r = 3.175 and
# `migumi simulate` reads them back (header setups, several files per part, several
# parts): every part must come out as the model within 0.05 mm, with its volume within
# 0.1 % and no rapid through material. The short variant runs at 0.25 mm; the full
# one (0.1 mm, all figures) is the benchmark in docs/benchmarks.md ("simulate").
# Before `migumi cam` exists (the cam branch unmerged) this prints SKIP and passes.
# usage: bash test_simulate_cam.sh MIGUMI SOURCE_DIR BINARY_DIR [RESOLUTION]
set -u
MIGUMI=$1
SRC=$2
BIN=$3
RES=${4:-0.25}
. "$SRC/tests/support/shtest.sh"
if ! "$MIGUMI" help cam >/dev/null 2>&1; then
    echo "SKIP: migumi cam is not built yet"
    exit 0
fi
WORK="$BIN/simulate_cam.tmp"
rm -rf "$WORK"
mkdir -p "$WORK"
for f in "$SRC"/joints/*.mxg; do
    n=$(basename "$f" .mxg)
    d="$WORK/$n"
    mkdir -p "$d"
    if ! "$MIGUMI" cam "$f" --no-pictures -o "$d" >/dev/null 2>"$d/cam.err"; then
        # cuts deeper than the 1/4" bit's flutes: the long bit, as docs/cam.md says
        # every joint of the dataset is reachable with a stock bit (issue #16: kanawa-tsugi's
        # blind slots are cut from the bottom face, no longer 106 mm down the member)
        if ! "$MIGUMI" cam "$f" --tool upcut-1/4-long --no-pictures -o "$d" >/dev/null 2>"$d/cam.err"; then
            check "$n: cam plans it: $(head -1 "$d/cam.err")" 0 1
            continue
        fi
    fi
    out=$("$MIGUMI" simulate "$f" "$d"/*.nc --resolution "$RES" --json 2>"$d/sim.err")
    rc=$?
    check "$n: simulate" 0 "$rc"
    [ "$rc" -eq 0 ] || echo "$out" | grep -E '"part"|max_gouge_mm|max_leftover_mm|"count": [1-9]' | head -12
    # volumes within 0.1 %
    bad=$(echo "$out" | awk -F': ' '/"volume_error"/ { v = $2 + 0; if (v > 0.001 || v < -0.001) print v }')
    [ -z "$bad" ] && pass=$((pass + 1)) || { echo "FAIL: $n: volume error $bad"; fails=$((fails + 1)); }
done
finish
