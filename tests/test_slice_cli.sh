#!/usr/bin/env bash
# migumi slice --method (issue #5): the section of a baseline's parts against the design,
# overlap hatched red / gap blue, and the method's non-millable places marked.
# Run by CTest as: bash test_slice_cli.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
. "$SRC/tests/support/shtest.sh"
TMP=$(mktemp -d "$BIN/slice_cli.XXXXXX")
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
P="$TMP/peg.mxg"
# the overlap path's d attribute: empty when nothing overlaps
overlap_d() { grep -o '<path class="overlap"[^>]*' "$1" | sed 's/.* d="\([^"]*\)".*/\1/'; }
gap_d() { grep -o '<path class="gap"[^>]*' "$1" | sed 's/.* d="\([^"]*\)".*/\1/'; }

out=$("$MIGUMI" slice "$P" --method bogus --cut block/pocket -o "$TMP/x.svg" 2>&1); check "bad method" 2 $?
out=$("$MIGUMI" slice "$P" --method mo --eps 0 --cut block/pocket -o "$TMP/x.svg" 2>&1); check "bad eps" 2 $?
out=$("$MIGUMI" help slice 2>&1); check "help slice" 0 $?
contains "help names --method" "$out" "--method M"

for m in design mo odf dogbone tbone; do
    out=$("$MIGUMI" slice "$P" -r 3.175 --method $m --cut block/pocket --samples 200 -o "$TMP/$m.svg" 2>&1)
    check "slice --method $m" 0 $?
    grep -q '</svg>' "$TMP/$m.svg"; check "$m SVG complete" 0 $?
    eval "out_$m=\$out"
done
# MO (and the naive design at r): the four corner slivers overlap; ODF: the peg got the
# flipped residual, nothing overlaps and nothing is missing; dogbone / T-bone: the reliefs
# leave gaps, no overlap
contains "mo reports its method" "$out_mo" "method mo"
[ -n "$(overlap_d "$TMP/mo.svg")" ]; check "mo slice has overlap hatching" 0 $?
[ -n "$(overlap_d "$TMP/design.svg")" ]; check "design slice has overlap hatching" 0 $?
[ -z "$(overlap_d "$TMP/odf.svg")" ]; check "odf slice has no overlap hatching" 0 $?
[ -z "$(gap_d "$TMP/odf.svg")" ]; check "odf slice has no gap hatching" 0 $?
contains "odf overlap area 0" "$out_odf" "overlap 0.000 mm^2"
grep -q 'class="method extra"' "$TMP/odf.svg"; check "odf draws the peg's flipped cut" 0 $?
for m in dogbone tbone; do
    [ -z "$(overlap_d "$TMP/$m.svg")" ]; check "$m slice has no overlap hatching" 0 $?
    [ -n "$(gap_d "$TMP/$m.svg")" ]; check "$m slice has gap hatching" 0 $?
done
contains "mo overlap area ~ 4 slivers (4 - pi) r^2 = 8.66" "$out_mo" "overlap 8."
grep -q 'dogbone profile as milled (r = 3.175 mm)' "$TMP/dogbone.svg"; check "dogbone legend" 0 $?
# every peg method here is millable: no markers
for m in mo odf dogbone tbone; do
    lacks "$m peg has no non-millable marker" "$(cat "$TMP/$m.svg")" 'class="nonmillable"'
done
cmp -s "$TMP/mo.svg" "$TMP/odf.svg"; check "mo and odf slices differ" 1 $?

# a dovetail joint: dogbone's relief disks cannot make the acute corners millable; the
# markers sit on the socket's and the cheeks' corners in the socket plane
J="$SRC/joints/koshikake-ari-tsugi.mxg"
if [ -f "$J" ]; then
    out=$("$MIGUMI" slice "$J" -r 3.175 --method dogbone --cut female/socket --samples 200 -o "$TMP/kd.svg" 2>&1)
    check "dovetail dogbone slice" 0 $?
    contains "dogbone non-millable cuts counted" "$out" "non-millable 2 of 4 cuts, 2 marked"
    n=$(grep -c 'class="nonmillable"' "$TMP/kd.svg"); [ "$n" -eq 2 ]; check "two markers drawn ($n)" 0 $?
    grep -q '>female/socket: 1.04 mm<' "$TMP/kd.svg"; check "socket marker labelled" 0 $?
    grep -q 'not millable: worst deviation of a cut' "$TMP/kd.svg"; check "marker legend" 0 $?
    out=$("$MIGUMI" slice "$J" -r 3.175 --method mo --cut female/socket --samples 200 -o "$TMP/km.svg" 2>&1)
    contains "mo is millable" "$out" "non-millable 0 of 4 cuts, 0 marked"
fi

finish
