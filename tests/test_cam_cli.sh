#!/usr/bin/env bash
# CLI checks for `migumi cam`: files written, the analytic pocket's G-code (floor, levels,
# the finish square, arcs), posts, tool files, refusals and usage errors.
# usage: bash test_cam_cli.sh MIGUMI SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
WORK="$BIN/test_cam_cli.tmp"
rm -rf "$WORK"
mkdir -p "$WORK"
. "$SRC/tests/support/shtest.sh"
P="$SRC/tests/data/cam/pocket.mxg"

out=$("$MIGUMI" cam "$P" -o "$WORK/a" 2>&1); check "cam on the pocket" 0 $?
contains "lists the program" "$out" "block-1-+z.nc"
for f in block-1-+z.nc block-1-+z.svg block-1-+z.png block-1-+z-square.dxf block-1-+z-square.svg \
         block-1-+z-round.dxf setups.md setups.html; do
    [ -s "$WORK/a/$f" ]; check "$f written" 0 $?
done
nc=$(cat "$WORK/a/block-1-+z.nc")
contains "setup line" "$nc" "(migumi-setup part=block setup=1 origin=0.000000,0.000000,30.000000 u=1.000000,0.000000,0.000000 v=0.000000,1.000000,0.000000 n=0.000000,0.000000,1.000000 radius=3.175000)"
contains "units and modes" "$nc" "G21 G90 G17 G94"
contains "spindle" "$nc" "M3 S18000"
contains "end" "$nc" "M30"
contains "floor of the square at -15" "$nc" "Z-15.0000"
contains "floor of the circle at -10" "$nc" "Z-10.0000"
lacks "nothing below the square's floor" "$nc" "Z-15.0001"
lacks "no cutter compensation" "$nc" "G41"
lacks "no canned cycles" "$nc" "G81"
# The finish square: corners at 20 -+ (6 - 3.175).
# Modal positions visited at the floor Z-15 (an independent reading with awk).
at_floor=$(awk '/^G[0-3]/ { for (i = 2; i <= NF; i++) { c = substr($i, 1, 1); v = substr($i, 2);
             if (c == "X") x = v; if (c == "Y") y = v; if (c == "Z") z = v }
             if (z == "-15.0000") print x, y }' "$WORK/a/block-1-+z.nc" | sort -u)
contains "finish corner" "$at_floor" "17.1750 17.1750"
contains "finish corner" "$at_floor" "22.8250 22.8250"
contains "finish corner" "$at_floor" "17.1750 22.8250"
contains "finish corner" "$at_floor" "22.8250 17.1750"
outside=$(echo "$at_floor" | awk '{ if ($1 < 17.1749 || $1 > 22.8251 || $2 < 17.1749 || $2 > 22.8251) print }')
[ -z "$outside" ]; check "no bit centre at the floor outside the eroded square" 0 $?
contains "arcs of the circle (climb: G3)" "$nc" "G3 X"
lowest=$(grep -o 'Z-[0-9.]*' "$WORK/a/block-1-+z.nc" | sort -t- -k2 -g | tail -1)
[ "$lowest" = "Z-15.0000" ]; check "lowest Z is the floor ($lowest)" 0 $?
md=$(cat "$WORK/a/setups.md")
contains "sheet names the cut" "$md" "| pocket | square | 15.000 |"
contains "sheet totals" "$md" "**joint**"
contains "sheet picture" "$md" "(block-1-+z.png)"
contains "html picture" "$(cat "$WORK/a/setups.html")" "<img src=\"block-1-+z.png\""
contains "svg in mm" "$(cat "$WORK/a/block-1-+z-square.svg")" "mm\" height=\""
contains "dxf R12" "$(cat "$WORK/a/block-1-+z-square.dxf")" "AC1009"

# Deterministic bytes.
"$MIGUMI" cam "$P" -o "$WORK/b" >/dev/null 2>&1
cmp -s "$WORK/a/block-1-+z.nc" "$WORK/b/block-1-+z.nc"; check "same bytes twice" 0 $?

out=$("$MIGUMI" cam "$P" --conventional --post linuxcnc -o "$WORK/c" 2>&1); check "linuxcnc conventional" 0 $?
nc=$(cat "$WORK/c/block-1-+z.nc")
contains "linuxcnc ends with M2" "$nc" "M2"
contains "conventional circle: G2" "$nc" "G2 X"
out=$("$MIGUMI" cam "$P" --post opensbp -o "$WORK/d" 2>&1); check "opensbp" 0 $?
contains "opensbp speeds in mm/s" "$(cat "$WORK/d/block-1-+z.sbp")" "MS,25.000,25.000"

out=$("$MIGUMI" cam "$P" --tool "$SRC/tests/data/cam/bit-1-8.json" -o "$WORK/e" 2>&1)
check "a 1/8 bit cannot go 15 mm deep: refused" 3 $?
contains "refusal names the cut" "$out" "part block cut square: 15.000 mm deep"
contains "refusal names the flute" "$out" "flute length of 12.700 mm"
out=$("$MIGUMI" cam "$P" --tool "$SRC/tests/data/cam/bit-1-8.json" --tool flute_length=20,stickout=25 -o "$WORK/e" 2>&1)
check "the 1/8 bit with a longer flute" 0 $?
nc=$(cat "$WORK/e/block-1-+z.nc")
contains "tool file's feed" "$nc" "F700.0"
contains "its radius in the setup line" "$nc" "radius=1.587500)"
contains "tool named" "$nc" "tool my 1/8 bit"

out=$("$MIGUMI" cam "$P" --stepdown 2.5 --part block -o "$WORK/f" 2>&1); check "stepdown and part" 0 $?
contains "a 2.5 mm level" "$(cat "$WORK/f/block-1-+z.nc")" "Z-12.5000"

out=$("$MIGUMI" cam "$P" --tool feed=-1 -o "$WORK/g" 2>&1); check "bad tool value" 3 $?
contains "names the field" "$out" "feed"
out=$("$MIGUMI" cam "$P" --tool nosuch -o "$WORK/g" 2>&1); check "unknown preset" 3 $?
out=$("$MIGUMI" cam "$P" --post fanuc -o "$WORK/g" 2>&1); check "unknown post" 2 $?
out=$("$MIGUMI" cam "$P" -r 3 --tool upcut-1/8 -o "$WORK/g" 2>&1); check "-r and --tool" 2 $?
out=$("$MIGUMI" cam "$P" --part nope -o "$WORK/g" 2>&1); check "unknown part" 3 $?
out=$("$MIGUMI" cam "$P" 2>&1); check "missing -o" 2 $?
out=$("$MIGUMI" cam "$P" --stepover 2 -o "$WORK/g" 2>&1); check "stepover > 1" 2 $?
out=$("$MIGUMI" help cam 2>&1); check "help" 0 $?
contains "help text" "$out" "usage: migumi cam FILE"

J="$SRC/joints/ari-tsugi.mxg"
if [ -f "$J" ]; then
    out=$("$MIGUMI" cam "$J" -o "$WORK/j" 2>&1); check "cam on a bundled joint" 0 $?
    [ -s "$WORK/j/male-1--z.nc" ] && [ -s "$WORK/j/female-1-+z.nc" ]; check "one program per part" 0 $?
    # Only the documented subset (docs/cam.md, "Posts"): every line is a comment, a
    # modal line of the preamble, M3/M5/M30, or G0-G3 with X Y Z I J F words.
    other=$(cat "$WORK"/j/*.nc "$WORK"/a/*.nc | grep -v '^(.*)$' |
            grep -vE '^(G[0-3]( [XYZIJ]-?[0-9]+\.[0-9]{4})*( F[0-9]+\.[0-9])?|G21 G90 G17 G94|G91\.1|G54|M3 S[0-9]+|M5|M30)$')
    [ -z "$other" ]; check "G-code within the documented subset" 0 $?
    [ -n "$other" ] && echo "$other" | head -5
    [ "$(grep -c '(migumi-setup ' "$WORK/j/male-1--z.nc")" -eq 1 ]; check "one setup line" 0 $?
fi
finish
