#!/usr/bin/env bash
# End to end: `migumi cam` writes the programs of every joint in joints/ at r = 3.175 and
# `migumi simulate` reads them back (header setups, several files per part, several
# parts): every part must come out as the model within 0.05 mm, with its volume within
# 0.1 % and no rapid through material. The suite's variant runs at 0.5 mm (every joint,
# every program: about 18 CPU-seconds in a Release build), with a negative control showing
# that this spacing still sees a 0.5 mm leftover; the full one (0.1 mm, optimised joints,
# all figures) is bench/e2e_optimised.sh, recorded in docs/benchmarks.md ("simulate").
# Before `migumi cam` exists (the cam branch unmerged) this prints SKIP and passes.
# usage: bash test_simulate_cam.sh MIGUMI SOURCE_DIR BINARY_DIR [RESOLUTION]
set -u
MIGUMI=$1
SRC=$2
BIN=$3
RES=${4:-0.5}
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
    if [ "$n" = ari-kata-tsugi ]; then
        # negative control: against the model opened at r = 2.5 instead of the bit's 3.175,
        # the inner corners keep about 0.53 mm of material, and the verdict must say so
        neg=$("$MIGUMI" simulate "$f" "$d"/*.nc --resolution "$RES" -r 2.5 --json 2>/dev/null)
        check "$n: simulate against a smaller radius fails" 1 $?
        worst=$(echo "$neg" | awk -F': ' '/"max_leftover_mm"/ { v = $2 + 0; if (v > m) m = v } END { print m + 0 }')
        awk -v w="$worst" 'BEGIN { exit !(w > 0.4 && w < 0.6) }'
        check "$n: leftover near 0.53 mm at r = 2.5 (got $worst)" 0 $?
    fi
    [ "$rc" -eq 0 ] || echo "$out" | grep -E '"part"|max_gouge_mm|max_leftover_mm|"count": [1-9]' | head -12
    # volumes within 0.1 %
    bad=$(echo "$out" | awk -F': ' '/"volume_error"/ { v = $2 + 0; if (v > 0.001 || v < -0.001) print v }')
    [ -z "$bad" ] && pass=$((pass + 1)) || { echo "FAIL: $n: volume error $bad"; fails=$((fails + 1)); }
done
finish
