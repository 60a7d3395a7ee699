#!/usr/bin/env bash
# migumi simulate: the verdicts on hand-written programs (tests/data/gcode/good) against
# tests/data/gcode/block.mxg, the malformed corpus (tests/data/gcode/bad: exit 3, exactly
# one FILE:LINE:COL: error line naming the problem, nothing on stdout), options and help.
# usage: bash test_simulate_cli.sh MIGUMI SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
. "$SRC/tests/support/shtest.sh"
D="$SRC/tests/data/gcode"
WORK="$BIN/simulate_cli.tmp"
rm -rf "$WORK"
mkdir -p "$WORK"
J="$D/block.mxg"

# ---- the malformed corpus: one clear line each ----
while IFS='|' read -r name want; do
    [ -z "$name" ] && continue
    f="$D/bad/$name.nc"
    [ -f "$f" ] || { echo "FAIL: missing corpus file $f"; fails=$((fails + 1)); continue; }
    out=$("$MIGUMI" simulate "$J" "$f" 2>"$WORK/err")
    rc=$?
    err=$(cat "$WORK/err")
    check "bad $name exit" 3 "$rc"
    [ -z "$out" ] && pass=$((pass + 1)) || { echo "FAIL: bad $name wrote to stdout"; fails=$((fails + 1)); }
    n=$(wc -l <"$WORK/err")
    [ "$n" -eq 1 ] && pass=$((pass + 1)) || { echo "FAIL: bad $name: $n stderr lines"; echo "$err" | head -5; fails=$((fails + 1)); }
    case "$err" in "$f":[0-9]*:[0-9]*": error: "*) pass=$((pass + 1)) ;; *) echo "FAIL: bad $name: not FILE:LINE:COL: error: ($err)"; fails=$((fails + 1)) ;; esac
    contains "bad $name message" "$err" "$want"
done <<'TABLE'
arc_k_in_xy|K is not a centre offset
arc_no_centre|arc without a centre
arc_r_and_ij|either R or I/J/K
arc_r_full_circle|full circles need I/J/K
arc_r_too_small|shorter than half the chord
arc_radius_mismatch|off its radius
arc_zero_radius|radius 0
axis_a|word 'A'
bad_char|unexpected '#'
bad_code|G1.5 is not supported
bad_number|unexpected '.'
bad_setup_key|unknown setup key 'foo'
bad_tool|tool number
binary|NUL byte
coords_after_g80|G80
dup_word|given twice
exponent|word 'E'
feed_unknown_position|unknown position
g41_comp|G41
g4_no_p|G4 needs P
g55_offset|G55
g90_1_missing_j|both centre words
g91_unknown_position|unknown position
g93_inverse|G93
huge_coord|beyond
huge_number|out of range
ij_without_arc|without an arc
long_line|longer than 4096
long_number|number too long
missing_number|expected a number
neg_feed|must be positive
neg_spindle|must not be negative
nested_comment|nested '('
no_feed|no feed rate
no_motion_mode|no motion mode
nul_byte|NUL byte
p_without_g4|only read with G4
percent_inside|'%'
same_group|conflicts with another G code
setup_bad_vector|expected X,Y,Z
setup_left_handed|right-handed
setup_not_orthogonal|orthogonal unit vectors
stray_paren|')' without '('
two_setups|a second (migumi-setup
two_spindle|two spindle codes
unclosed_comment|not closed
unknown_g|G81
unknown_m|M98
unknown_word|word 'Q'
zero_feed|must be positive
TABLE
nbad=$(ls "$D"/bad/*.nc | wc -l)
[ "$nbad" -ge 30 ] && pass=$((pass + 1)) || { echo "FAIL: only $nbad malformed files"; fails=$((fails + 1)); }

# --lenient turns an unsupported word into a warning.
out=$("$MIGUMI" simulate "$J" "$D/bad/unknown_word.nc" --lenient 2>&1)
rc=$?
[ "$rc" -ne 3 ] && pass=$((pass + 1)) || { echo "FAIL: --lenient still exit 3"; fails=$((fails + 1)); }
contains "lenient warns" "$out" "warning: word 'Q' is not supported; ignored (--lenient)"

# ---- verdicts ----
out=$("$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" 2>"$WORK/err")
check "square pocket matches" 0 $?
contains "square pocket verdict" "$out" "OK: the part comes out as the model"
contains "square pocket volume" "$out" "model 43436."
contains "G54 warning" "$(cat "$WORK/err")" "square_pocket.nc:7:1: warning: G54"

# The circle pocket lies inside the model's square: leftovers in the corners, exit 1.
out=$("$MIGUMI" simulate "$J" "$D/good/circle_ij.nc" --json)
check "circle pocket does not match" 1 $?
contains "json ok false" "$out" '"ok": false'
contains "json part" "$out" '"part": "block"'
contains "json no gouge" "$out" '"max_gouge_mm": 0.0'

# Two programs in sequence on one part: the pocket then the slot (which stays inside it).
out=$("$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" "$D/good/circle_ij.nc")
check "two programs in sequence" 0 $?
contains "two programs" "$out" "2 programs"

# --setup overrides the header: shifted 1 mm in X, the pocket gouges by 1 mm.
out=$("$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" --setup "origin=1,0,20 u=1,0,0 v=0,1,0" --json)
check "shifted setup fails" 1 $?
contains "shifted gouge" "$out" '"max_gouge_mm": 1.0'

# --stock: an oversize blank leaves material the model does not have.
out=$("$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" --stock box=0,0,0,50,50,21 --json)
check "oversize stock fails" 1 $?
contains "oversize leftover" "$out" '"max_leftover_mm": 1.0'

# Outputs.
"$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" --resolution 0.5 --mesh "$WORK/m.stl" --diff "$WORK/d.png" >/dev/null 2>&1
check "mesh and diff" 0 $?
[ -s "$WORK/m.stl" ] && [ -s "$WORK/d.png" ] && pass=$((pass + 1)) || { echo "FAIL: outputs missing"; fails=$((fails + 1)); }
sz=$(stat -c %s "$WORK/m.stl")
[ $(((sz - 84) % 50)) -eq 0 ] && pass=$((pass + 1)) || { echo "FAIL: STL size $sz"; fails=$((fails + 1)); }

# ---- migumi cam --verify: the written programs read back by simulate ----
if "$MIGUMI" help cam >/dev/null 2>&1; then
    out=$("$MIGUMI" cam "$SRC/joints/ari-kata-tsugi.mxg" --no-pictures --verify -o "$WORK/cam" 2>"$WORK/cam.err")
    check "cam --verify" 0 $?
    contains "cam --verify simulates" "$(cat "$WORK/cam.err")" "verifying 6 programs with migumi simulate"
    n=$(echo "$out" | grep -c "OK: the part comes out as the model")
    check "cam --verify: every part OK (4 parts)" 4 "$n"
    "$MIGUMI" cam "$SRC/joints/ari-kata-tsugi.mxg" --no-pictures --verify --post opensbp -o "$WORK/cam2" \
        >/dev/null 2>"$WORK/cam2.err"
    check "cam --verify refuses OpenSBP" 2 $?
fi

# ---- usage ----
"$MIGUMI" simulate "$J" >/dev/null 2>&1
check "no gcode" 2 $?
"$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" --resolution 0 >/dev/null 2>&1
check "zero resolution" 2 $?
"$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" --bogus >/dev/null 2>&1
check "unknown option" 2 $?
"$MIGUMI" simulate "$J" "$D/good/square_pocket.nc" --part nope >/dev/null 2>&1
check "unknown part" 3 $?
"$MIGUMI" simulate "$J" "$WORK/missing.nc" >/dev/null 2>&1
check "missing file" 1 $?
out=$("$MIGUMI" help simulate)
check "help" 0 $?
contains "help setup" "$out" "migumi-setup part=NAME"
contains "help exit codes" "$out" "exit codes"
finish
