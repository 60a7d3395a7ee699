#!/usr/bin/env bash
# CLI checks for mesh, render, slice and demo on the bundled joint: files written, exit
# codes, STL sizes, admesh (when installed), 3MF package, usage errors.
# usage: bash test_mesh_cli.sh MIGUMI SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
WORK="$BIN/test_mesh_cli.tmp"
rm -rf "$WORK"
mkdir -p "$WORK"
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
J="$SRC/joints/koshikake-ari-tsugi.mxg"
if [ ! -f "$J" ]; then
    J="$WORK/peg.mxg"
    cat >"$J" <<'MXG'
part base {
  stock box(min = [0, 0, 0], max = [40, 40, 20])
  cut pocket {
    plane origin [20, 20, 20] normal [0, 0, 1]
    depth 10
    profile rect([16, 16])
  }
}
part peg {
  stock box(min = [12, 12, 10], max = [28, 28, 40])
}
assembly { state 1 { move peg by [0, 0, 30] } }
MXG
fi

# mesh: STL per part, sizes 84 + 50 n
out=$("$MIGUMI" mesh "$J" -r 3.175 --resolution 60 -o "$WORK/stl" 2>&1) || fail "mesh stl exit $? ($out)"
n=0
for f in "$WORK"/stl/*.stl; do
    [ -f "$f" ] || continue
    n=$((n + 1))
    sz=$(stat -c %s "$f")
    tris=$(od -An -tu4 -j80 -N4 "$f" | tr -d ' ')
    [ "$sz" -eq $((84 + 50 * tris)) ] || fail "$f: size $sz != 84 + 50 * $tris"
    head -c 5 "$f" | grep -q solid && fail "$f: binary STL header starts with 'solid'"
    if command -v admesh >/dev/null 2>&1; then
        rep=$(timeout 60 admesh --exact "$f" 2>&1) || fail "admesh failed on $f"
        for key in "Degenerate facets" "Edges fixed" "Facets removed" "Facets added" "Facets reversed" "Backwards edges" "Total disconnected facets"; do
            v=$(printf '%s\n' "$rep" | grep "$key" | head -1 | sed 's/.*: *\([0-9]*\).*/\1/')
            [ "$v" = "0" ] || fail "$f: admesh '$key' = '$v'"
        done
    fi
done
[ "$n" -ge 2 ] || fail "expected at least 2 STL files, got $n"
echo "$out" | grep -q "closed" || fail "mesh did not report closed meshes: $out"
# every part line gives the exact volume, and the mesh volume is within 0.05 % of it
while read -r line; do
    case "$line" in *.stl*) ;; *) continue ;; esac
    mv=$(printf '%s\n' "$line" | sed -n 's/.*triangles  \([0-9.]*\) mm^3 (exact \([0-9.]*\),.*/\1 \2/p')
    [ -n "$mv" ] || { fail "no exact volume in: $line"; continue; }
    awk -v a="${mv% *}" -v b="${mv#* }" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(b > 0 && d <= 5e-4 * b) }' ||
        fail "mesh volume off the exact volume by more than 0.05 %: $line"
done <<EOF2
$out
EOF2
# the layered parts (the bundled joint's cuts are all vertical) are meshed without a grid:
# --resolution does not change them
out2=$("$MIGUMI" mesh "$J" -r 3.175 --resolution 20 -o "$WORK/stl2" 2>&1) || fail "mesh --resolution 20"
[ "$(echo "$out" | awk '{print $2}')" = "$(echo "$out2" | awk '{print $2}')" ] ||
    fail "triangle counts depend on --resolution for exactly meshed parts: $out / $out2"

# OBJ and 3MF
"$MIGUMI" mesh "$J" -r 0 --format obj --resolution 40 -o "$WORK/obj" >/dev/null || fail "mesh obj"
ls "$WORK"/obj/*.obj >/dev/null 2>&1 || fail "no OBJ written"
grep -q '^f ' "$WORK"/obj/*.obj || fail "OBJ without faces"
"$MIGUMI" mesh "$J" --format 3mf --resolution 40 --state 0 -o "$WORK/3mf" >/dev/null || fail "mesh 3mf"
m3=$(ls "$WORK"/3mf/*.3mf 2>/dev/null | head -1)
[ -n "$m3" ] || fail "no 3MF written"
if [ -n "$m3" ] && command -v unzip >/dev/null 2>&1; then
    unzip -p "$m3" 3D/3dmodel.model | grep -q 'unit="millimeter"' || fail "3MF model without unit=millimeter"
fi

# render and slice
"$MIGUMI" render "$J" --size 320x240 --resolution 48 -o "$WORK/iso.png" >/dev/null || fail "render"
[ "$(head -c 4 "$WORK/iso.png" | od -An -c | tr -d ' ')" = "211PNG" ] || fail "render did not write a PNG"
"$MIGUMI" render "$J" --exploded --view front --size 320x240 --resolution 48 -o "$WORK/exp.png" >/dev/null || fail "render --exploded"
[ -s "$WORK/exp.png" ] || fail "no exploded render"
if grep -q "cut socket" "$J"; then CUT=female/socket; else CUT=base/pocket; fi
"$MIGUMI" slice "$J" --cut "$CUT" --focus --samples 120 -o "$WORK/s.svg" >/dev/null || fail "slice --cut"
grep -q '</svg>' "$WORK/s.svg" || fail "slice SVG incomplete"
grep -q 'class="millpath"' "$WORK/s.svg" || fail "slice SVG without mill path"
"$MIGUMI" slice "$J" --plane 0,0,0 1,0,0 --samples 120 -o "$WORK/p.svg" >/dev/null || fail "slice --plane"
grep -q 'class="part"' "$WORK/p.svg" || fail "plane slice without parts"

# usage errors: exit 2; missing file: exit 1; unknown state: exit 3
"$MIGUMI" mesh "$J" --format ply -o "$WORK/x" >/dev/null 2>&1; [ $? -eq 2 ] || fail "bad --format not a usage error"
"$MIGUMI" mesh "$J" >/dev/null 2>&1; [ $? -eq 2 ] || fail "missing -o not a usage error"
"$MIGUMI" render "$J" --state 1 --exploded -o "$WORK/x.png" >/dev/null 2>&1; [ $? -eq 2 ] || fail "--state with --exploded accepted"
"$MIGUMI" slice "$J" -o "$WORK/x.svg" >/dev/null 2>&1; [ $? -eq 2 ] || fail "slice without a plane accepted"
"$MIGUMI" mesh "$WORK/does-not-exist.mxg" -o "$WORK/x" >/dev/null 2>&1; [ $? -eq 1 ] || fail "missing input not exit 1"
"$MIGUMI" mesh "$J" --state 77 -o "$WORK/x" >/dev/null 2>&1; [ $? -eq 3 ] || fail "unknown state not exit 3"
"$MIGUMI" slice "$J" --cut nopart/nocut -o "$WORK/x.svg" >/dev/null 2>&1; [ $? -eq 3 ] || fail "unknown cut not exit 3"

# demo: everything it promises
"$MIGUMI" demo --quick -o "$WORK/demo" >"$WORK/demo.log" 2>&1 || fail "demo exit $? ($(tail -3 "$WORK/demo.log"))"
for f in render-design.png render-r3.175.png render-exploded.png; do
    [ -s "$WORK/demo/$f" ] || fail "demo did not write $f"
done
ls "$WORK"/demo/design/*.stl "$WORK"/demo/design/*.3mf "$WORK"/demo/r3.175/*.stl "$WORK"/demo/r3.175/*.3mf >/dev/null 2>&1 || fail "demo meshes missing"
ls "$WORK"/demo/slice-*.svg >/dev/null 2>&1 || fail "demo slices missing"
grep -q "NOT CLOSED" "$WORK/demo.log" && fail "demo wrote an open mesh"

if [ "$fails" -ne 0 ]; then
    echo "$fails failure(s)"
    exit 1
fi
echo "ok"
