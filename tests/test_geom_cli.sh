#!/usr/bin/env bash
# CLI behaviour of `migumi geom`: results read from the JSON output (grep/sed/awk only),
# SVG output, and bad input / usage errors (exit codes, one stderr line).
# usage: bash tests/test_geom_cli.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR
set -u
EXE=${1:?usage: test_geom_cli.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR}
BIN=${3:-.}
T=$(mktemp -d "${BIN%/}/geomcli.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
fails=0
pass=0

ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

# json_num FILE KEY: the first number after "KEY":
json_num() { sed -n "s/.*\"$2\": *\([-+0-9.eE]*\).*/\1/p" "$1" | head -n 1; }
# near A B RELTOL: |A - B| <= RELTOL * max(|B|, 1)
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; if (m < 1) m = 1; exit !(a != "" && d <= t * m) }'; }

check_area() { # NAME FILE EXPECTED RELTOL
    local got
    got=$(json_num "$2" area)
    if near "$got" "$3" "$4"; then ok; else bad "$1: area $got, expected $3"; fi
}

# Run; expect exit code $1 and exactly one line on stderr for errors.
expect_exit() { # NAME CODE CMD...
    local name=$1 code=$2
    shift 2
    "$@" >"$T/out.txt" 2>"$T/err.txt"
    local rc=$?
    if [ "$rc" -ne "$code" ]; then
        bad "$name: exit $rc, expected $code; stderr: $(head -c 400 "$T/err.txt")"
        return
    fi
    if [ "$code" -ne 0 ]; then
        local nl
        nl=$(wc -l <"$T/err.txt")
        if [ "$nl" -ne 1 ]; then
            bad "$name: $nl stderr lines, expected 1: $(head -c 400 "$T/err.txt")"
            return
        fi
        if [ "$code" -eq 3 ] && ! grep -q 'error: ' "$T/err.txt"; then
            bad "$name: stderr lacks 'error: ': $(cat "$T/err.txt")"
            return
        fi
    fi
    ok
}

cat >"$T/rect.json" <<'EOF'
{"units": "mm", "loops": [[[0, 0, 0], [40, 0, 0], [40, 20, 0], [0, 20, 0]]]}
EOF
# Same rectangle clockwise, bulge omitted.
cat >"$T/rect_cw.json" <<'EOF'
{"units":"mm","loops":[[[0,0],[0,20],[40,20],[40,0]]]}
EOF
cat >"$T/sq_a.json" <<'EOF'
{"units":"mm","loops":[[[0,0,0],[10,0,0],[10,10,0],[0,10,0]]]}
EOF
cat >"$T/sq_b.json" <<'EOF'
{"units":"mm","loops":[[[5,5,0],[15,5,0],[15,15,0],[5,15,0]]]}
EOF
# Disc of radius 5 as two half-circle arcs, with a square hole 2 x 2 (even-odd).
cat >"$T/disc.json" <<'EOF'
{"units":"mm","loops":[[[5,0,1],[-5,0,1]],[[-1,-1],[1,-1],[1,1],[-1,1]]]}
EOF

R=3.175
PI=3.14159265358979323846

# --- opening of a rectangle: wh - (4 - pi) r^2 ---
expect_exit "open rect" 0 "$EXE" geom open --radius $R "$T/rect.json"
cp "$T/out.txt" "$T/open.json"
exp=$(awk -v r=$R -v pi=$PI 'BEGIN { printf "%.17g", 800 - (4 - pi) * r * r }')
check_area "open rect" "$T/open.json" "$exp" 1e-9
grep -q '"units": *"mm"' "$T/open.json" && ok || bad "open: no units"
grep -q '"perimeter"' "$T/open.json" && ok || bad "open: no perimeter"
grep -q '"loops"' "$T/open.json" && ok || bad "open: no loops"
# perimeter: 2(w + h) - 8r + 2 pi r
expp=$(awk -v r=$R -v pi=$PI 'BEGIN { printf "%.17g", 120 - 8 * r + 2 * pi * r }')
got=$(json_num "$T/open.json" perimeter)
near "$got" "$expp" 1e-9 && ok || bad "open rect perimeter $got, expected $expp"
# Clockwise input gives the same result; the short --radius form and = form work.
expect_exit "open rect cw" 0 "$EXE" geom open -r $R "$T/rect_cw.json"
check_area "open rect cw" "$T/out.txt" "$exp" 1e-9
expect_exit "open --radius=" 0 "$EXE" geom open --radius=$R "$T/rect.json"
check_area "open --radius=" "$T/out.txt" "$exp" 1e-9

# Output can be read back: info --json on it, then open again (idempotent).
expect_exit "open twice" 0 "$EXE" geom open --radius $R "$T/open.json" -o "$T/open2.json"
[ -s "$T/out.txt" ] && bad "-o: stdout not empty" || ok
check_area "open twice" "$T/open2.json" "$exp" 1e-9

# --- offset, erode, dilate, close, mill-path ---
expect_exit "offset +2" 0 "$EXE" geom offset --distance 2 "$T/rect.json"
exp=$(awk -v pi=$PI 'BEGIN { printf "%.17g", 800 + 2 * 120 + pi * 4 }')
check_area "offset +2" "$T/out.txt" "$exp" 1e-9
expect_exit "offset -2" 0 "$EXE" geom offset -d -2 "$T/rect.json"
check_area "offset -2" "$T/out.txt" 576 1e-9
expect_exit "erode 2" 0 "$EXE" geom erode --radius 2 "$T/rect.json"
check_area "erode 2" "$T/out.txt" 576 1e-9
expect_exit "dilate 2" 0 "$EXE" geom dilate --radius 2 "$T/rect.json"
check_area "dilate 2" "$T/out.txt" "$exp" 1e-9
expect_exit "close 2" 0 "$EXE" geom close --radius 2 "$T/rect.json"
check_area "close 2" "$T/out.txt" 800 1e-9
expect_exit "mill-path" 0 "$EXE" geom mill-path --radius $R "$T/rect.json"
exp=$(awk -v r=$R 'BEGIN { printf "%.17g", (40 - 2 * r) * (20 - 2 * r) }')
check_area "mill-path" "$T/out.txt" "$exp" 1e-9

# --- booleans ---
expect_exit "union" 0 "$EXE" geom boolean --op union "$T/sq_a.json" "$T/sq_b.json"
check_area "union" "$T/out.txt" 175 1e-12
expect_exit "intersection" 0 "$EXE" geom boolean --op intersection "$T/sq_a.json" "$T/sq_b.json"
check_area "intersection" "$T/out.txt" 25 1e-12
expect_exit "difference" 0 "$EXE" geom boolean --op difference "$T/sq_a.json" "$T/sq_b.json"
check_area "difference" "$T/out.txt" 75 1e-12
expect_exit "xor" 0 "$EXE" geom boolean --op xor "$T/sq_a.json" "$T/sq_b.json"
check_area "xor" "$T/out.txt" 150 1e-12

# --- info ---
expect_exit "info" 0 "$EXE" geom info "$T/disc.json"
exp=$(awk -v pi=$PI 'BEGIN { printf "%.10g", 25 * pi - 4 }')
grep -q "area *$exp" "$T/out.txt" && ok || bad "info area: $(cat "$T/out.txt")"
grep -q "loops *2 (1 outer, 1 holes" "$T/out.txt" && ok || bad "info loops: $(cat "$T/out.txt")"
grep -q "bbox *\[-5, -5\] - \[5, 5\]" "$T/out.txt" && ok || bad "info bbox: $(cat "$T/out.txt")"
grep -q "perimeter" "$T/out.txt" && ok || bad "info perimeter missing"
expect_exit "info --json" 0 "$EXE" geom info --json "$T/disc.json"
exp=$(awk -v pi=$PI 'BEGIN { printf "%.17g", 25 * pi - 4 }')
check_area "info --json" "$T/out.txt" "$exp" 1e-12

# --- SVG ---
expect_exit "svg" 0 "$EXE" geom open --radius $R "$T/rect.json" --svg "$T/open.svg"
head -c 4 "$T/open.svg" | grep -q '^<svg' && ok || bad "svg does not start with <svg"
grep -q ' A ' "$T/open.svg" && ok || bad "svg has no arc command"
grep -q 'viewBox=' "$T/open.svg" && ok || bad "svg has no viewBox"
grep -q '</svg>' "$T/open.svg" && ok || bad "svg not closed"
expect_exit "svg boolean" 0 "$EXE" geom boolean --op union "$T/sq_a.json" "$T/sq_b.json" --svg "$T/u.svg" -o "$T/u.json"
head -c 4 "$T/u.svg" | grep -q '^<svg' && ok || bad "boolean svg"

# --- help ---
expect_exit "help" 0 "$EXE" geom --help
grep -q 'example' "$T/out.txt" && ok || bad "help has no example"
expect_exit "op help" 0 "$EXE" geom open --help

# --- bad input: exit 3, one stderr line ---
printf '{"units":"mm","loops":[[[0,0,0],[1,0,0],[1,1,0]' >"$T/trunc.json"
expect_exit "malformed json" 3 "$EXE" geom info "$T/trunc.json"
grep -q "trunc.json" "$T/err.txt" && ok || bad "malformed: file not named: $(cat "$T/err.txt")"
printf '{"units":"mm","loops":[[[0,0,0],[1,0,0],[NaN,1,0]]]}' >"$T/nan.json"
expect_exit "NaN" 3 "$EXE" geom open --radius 1 "$T/nan.json"
printf '{"units":"mm","loops":[[[0,0,0],[1e400,0,0],[1,1,0]]]}' >"$T/huge.json"
expect_exit "1e400" 3 "$EXE" geom info "$T/huge.json"
printf '{"units":"mm","loops":[[[0,0,0]]]}' >"$T/one.json"
expect_exit "1 vertex" 3 "$EXE" geom info "$T/one.json"
printf '{"units":"mm","loops":[[[0,0,0],[1,0,0]]]}' >"$T/two.json"
expect_exit "2 straight vertices" 3 "$EXE" geom info "$T/two.json"
printf '{"units":"mm","loops":[[[0,0,0],[1,0,0],[1,0,0],[1,1,0]]]}' >"$T/zero.json"
expect_exit "zero-length segment" 3 "$EXE" geom open --radius 0.1 "$T/zero.json"
printf '{"units":"mm","loops":[[[0,0,0],[1,0,0],[1,1,0],[0,0,0]]]}' >"$T/repeat.json"
expect_exit "repeated first vertex" 3 "$EXE" geom info "$T/repeat.json"
printf '{"units":"mm","loops":[[[0,0,"x"],[1,0,0],[1,1,0]]]}' >"$T/str.json"
expect_exit "string coordinate" 3 "$EXE" geom info "$T/str.json"
printf '[1,2,3]' >"$T/arr.json"
expect_exit "not an object" 3 "$EXE" geom info "$T/arr.json"
printf '{"units":"mm"}' >"$T/noloops.json"
expect_exit "no loops" 3 "$EXE" geom info "$T/noloops.json"
printf '{"units":"in","loops":[[[0,0],[1,0],[1,1]]]}' >"$T/inch.json"
expect_exit "units differ" 3 "$EXE" geom boolean --op union "$T/sq_a.json" "$T/inch.json"
expect_exit "radius 1e300" 3 "$EXE" geom open --radius 1e300 "$T/rect.json"
expect_exit "radius negative" 3 "$EXE" geom open --radius -1 "$T/rect.json"
expect_exit "radius nan" 3 "$EXE" geom open --radius nan "$T/rect.json"
expect_exit "missing file" 1 "$EXE" geom info "$T/does-not-exist.json"

# --- usage errors: exit 2 ---
expect_exit "no op" 2 "$EXE" geom
expect_exit "unknown op" 2 "$EXE" geom frobnicate "$T/rect.json"
expect_exit "missing radius" 2 "$EXE" geom open "$T/rect.json"
expect_exit "radius not a number" 2 "$EXE" geom open --radius abc "$T/rect.json"
expect_exit "missing file arg" 2 "$EXE" geom open --radius 1
expect_exit "boolean one file" 2 "$EXE" geom boolean --op union "$T/sq_a.json"
expect_exit "boolean bad op" 2 "$EXE" geom boolean --op merge "$T/sq_a.json" "$T/sq_b.json"
expect_exit "unknown option" 2 "$EXE" geom info --frob "$T/rect.json"
expect_exit "offset without distance" 2 "$EXE" geom offset "$T/rect.json"

echo "test_geom_cli: $pass passed, $fails failed"
[ "$fails" -eq 0 ]
