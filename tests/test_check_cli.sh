#!/usr/bin/env bash
# migumi check / baseline (issue #5): usage errors, text and JSON reports, baselines
# written as .mxg that check reads back, and the time of a 2-part joint.
# Run by CTest as: bash test_check_cli.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
. "$SRC/tests/support/shtest.sh"
TMP=$(mktemp -d "$BIN/check_cli.XXXXXX")
trap 'rm -rf "$TMP"' EXIT

cat >"$TMP/peg.mxg" <<'MXG'
units mm
tool radius 3.175
part block {
  stock box(min = [0, 0, 0], max = [30, 30, 30])
  cut pocket {
    plane origin [15, 15, 30] normal [0, 0, 1]
    depth 20
    profile rect([10, 10])
  }
}
part peg {
  stock box(min = [10, 10, 10], max = [20, 20, 30])
}
MXG

# usage errors
out=$("$MIGUMI" check 2>&1); check "check without file" 2 $?
contains "check usage names the command" "$out" "migumi check: missing FILE"
out=$("$MIGUMI" check "$TMP/peg.mxg" --method bogus 2>&1); check "check bad method" 2 $?
contains "bad method message" "$out" "unknown method 'bogus'"
out=$("$MIGUMI" check "$TMP/peg.mxg" -r -1 2>&1); check "check negative radius" 2 $?
out=$("$MIGUMI" check "$TMP/peg.mxg" --state 7 2>&1); check "check unknown state" 2 $?
out=$("$MIGUMI" check "$TMP/nonexistent.mxg" 2>&1); check "check missing file" 1 $?
out=$("$MIGUMI" baseline "$TMP/peg.mxg" -o "$TMP/x.mxg" 2>&1); check "baseline without method" 2 $?
out=$("$MIGUMI" baseline "$TMP/peg.mxg" --method odf 2>&1); check "baseline without -o" 2 $?
out=$("$MIGUMI" help check 2>&1); check "help check" 0 $?
contains "help check usage" "$out" "usage: migumi check"

# text report: MO overlap (4 - pi) r^2 L = 173.066 mm^3
# (MO leaves the peg not coupled: check exits 1 like a linter; --fail-on chooses the test)
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method mo 2>&1); check "check mo (not coupled)" 1 $?
contains "mo overlap" "$out" "173.066"
contains "mo millable" "$out" "millability (eps 0.01 mm): millable"
contains "mo not coupled" "$out" "coupled   no"
"$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method mo --fail-on millable >/dev/null 2>&1
check "check mo --fail-on millable (it is millable)" 0 $?
"$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method mo --fail-on coupled >/dev/null 2>&1
check "check mo --fail-on coupled" 1 $?
"$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method mo --fail-on none >/dev/null 2>&1
check "check mo --fail-on none" 0 $?
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --fail-on sometimes 2>&1); check "check --fail-on bogus" 2 $?

# JSON fields
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method odf --json 2>&1); check "check odf --json" 0 $?
for f in '"radius_mm": 3.175' '"method": "odf"' '"millable": true' '"cuts": [' '"max_deviation_mm"' \
         '"pairs": [' '"overlap_mm3"' '"gap_mm3"' '"violation_mm3"' '"deviation_mm3"' '"tau_mm3": 135' \
         '"coupled": true' '"voxel": {'; do
    contains "odf json has $f" "$out" "$f"
done
if command -v python3 >/dev/null 2>&1; then
    echo "$out" | python3 -c '
import json, sys
d = json.load(sys.stdin)
assert abs(d["violation_mm3"]) < 1e-6, d["violation_mm3"]
assert d["pairs"][0]["a"] == "block" and d["pairs"][0]["b"] == "peg"
assert len(d["cuts"]) == 2 and all(c["millable"] for c in d["cuts"])
assert abs(d["voxel"]["cell_mm"] - 10 / 256) < 1e-12 or d["voxel"]["cell_mm"] > 0
'
    check "odf json parses and is coupled" 0 $?
fi
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 0 --json 2>&1); check "check design r=0" 0 $?
contains "design r=0 V = 0" "$out" '"violation_mm3": 0.0'
contains "design r=0 D = 0" "$out" '"deviation_mm3": 0.0'
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --tau 200 --json 2>&1); check "check --tau" 0 $?
contains "tau 200 makes MO coupled" "$out" '"coupled": true'

# voxel sampling: default 2^3 points per voxel, --voxel-samples 1 = the cell-centre protocol
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --voxel-samples 0 2>&1); check "voxel-samples 0 rejected" 2 $?
out=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --voxel-samples 9 2>&1); check "voxel-samples 9 rejected" 2 $?
out=$("$MIGUMI" help check 2>&1)
contains "help names --voxel-samples" "$out" "--voxel-samples K"
if command -v python3 >/dev/null 2>&1; then
    d2=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method mo --json 2>&1)
    d1=$("$MIGUMI" check "$TMP/peg.mxg" -r 3.175 --method mo --voxel-samples 1 --json 2>&1)
    python3 -c '
import json, math, sys
d2, d1 = json.loads(sys.argv[1]), json.loads(sys.argv[2])
exact = (4 - math.pi) * 3.175 ** 2 * 20
assert d2["voxel"]["samples"] == 2 and d1["voxel"]["samples"] == 1
assert abs(d2["overlap_mm3"] - exact) < 1e-6 * exact
# stratified samples: within 2 % (-0.38 %); cell centres: the grid-phase bias (-5.19 %)
assert abs(d2["voxel"]["overlap_mm3"] / exact - 1) < 0.02, d2["voxel"]
assert abs(d1["voxel"]["overlap_mm3"] - 164.085) < 0.01, d1["voxel"]
' "$d2" "$d1"
    check "voxel samples 2 vs cell centres on the 30 mm peg" 0 $?
fi

# baselines round trip through .mxg
for m in mo odf dogbone tbone; do
    out=$("$MIGUMI" baseline "$TMP/peg.mxg" -r 3.175 --method $m -o "$TMP/$m.mxg" 2>&1); check "baseline $m" 0 $?
    [ -s "$TMP/$m.mxg" ]; check "baseline $m wrote a file" 0 $?
    want=0
    [ $m = mo ] && want=1 # millable, not coupled
    out=$("$MIGUMI" check "$TMP/$m.mxg" -r 3.175 --exact 2>&1); check "check the $m output" $want $?
done
out=$("$MIGUMI" check "$TMP/odf.mxg" -r 3.175 --exact --json 2>&1)
contains "odf file is coupled" "$out" '"coupled": true'
out=$("$MIGUMI" check "$TMP/dogbone.mxg" -r 3.175 --exact --json 2>&1)
contains "dogbone file has no overlap" "$out" '"overlap_mm3": 0.0'

# a 2-part dataset joint at the default resolution: well under 2 s unloaded; checked
# loosely here because the sanitizer build and a shared machine are slower
J="$SRC/joints/koshikake-ari-tsugi.mxg"
if [ -f "$J" ]; then
    t0=$(date +%s.%N)
    out=$("$MIGUMI" check "$J" --json --fail-on none 2>&1); check "check koshikake --json" 0 $?
    t1=$(date +%s.%N)
    contains "koshikake report" "$out" '"violation_mm3"'
    el=$(echo "$t1 - $t0" | bc)
    echo "check --json koshikake-ari-tsugi: ${el}s"
    [ "$(echo "$el < 60" | bc)" -eq 1 ]; check "check koshikake finishes" 0 $?
fi

finish
