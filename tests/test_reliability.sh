#!/usr/bin/env bash
# Reliability of the CLI (issue #18, docs/reliability.md): every repro in
# tests/data/reliability gives one clear error within bounded time and memory; huge radii,
# option values past their documented maxima and -o naming the input are refused up front;
# writes leave no temporary behind (also when killed or out of space); 3MF is byte-stable.
# Run by CTest as: bash test_reliability.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
. "$SRC/tests/support/shtest.sh"
TMP=$(mktemp -d "$BIN/reliability_cli.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
R="$SRC/tests/data/reliability"
J="$SRC/joints/ari-tsugi.mxg"

# bounded: COMMAND... under a 2 GiB address-space cap (sanitizers reserve more, so the
# cap applies to plain builds) and a 60 s timeout (loose: sanitizer build, shared machine)
bounded() {
    if grep -qa __asan_init "$MIGUMI"; then
        timeout 60 "$@"
    else
        (ulimit -v 2097152; timeout 60 "$@")
    fi
}

# D1: lengths past +-1e6 mm are refused where they are read, with file:line:col
for f in roundtrip-big-rect fuzz_mxg-crash-roundtrip; do
    out=$(bounded "$MIGUMI" optimize "$R/$f.mxg" -r 3.175 -o "$TMP/$f.out.mxg" 2>&1); check "$f refused" 3 $?
    contains "$f names the limit" "$out" "exceed the limit of +-1000000 mm"
    contains "$f is located" "$out" "$f.mxg:"
    [ ! -e "$TMP/$f.out.mxg" ]; check "$f wrote nothing" 0 $?
done

# D2: xor chains are refused before they grow
for f in xor-chain xor-chain-16; do
    out=$(bounded "$MIGUMI" check "$R/$f.mxg" -r 3.175 2>&1); check "$f refused" 3 $?
    contains "$f says why" "$out" "profile too complex"
done

# D3: huge or non-finite radii are usage errors on every command that takes -r
for r in 1e308 1e200 101 inf nan -1; do
    for c in "check $J" "baseline $J --method mo -o $TMP/b.mxg" "optimize $J -o $TMP/o.mxg" \
             "mesh $J -o $TMP/m" "render $J -o $TMP/r.png" "slice $J --cut female/socket -o $TMP/s.svg" \
             "bench $SRC/joints"; do
        out=$("$MIGUMI" $c -r $r 2>&1); check "${c%% *} -r $r" 2 $?
        contains "${c%% *} -r $r says radius" "$out" "radius"
    done
done
out=$("$MIGUMI" check "$J" -r 100 --voxels 16 --fail-on none 2>&1); check "check -r 100 (the maximum) runs" 0 $?

# D5: a part that meshes to nothing is an error, and nothing is written
out=$(bounded "$MIGUMI" mesh "$R/mesh-cut-away.mxg" -r 3.175 -o "$TMP/empty" 2>&1); check "empty part refused" 3 $?
contains "empty part named" "$out" "part 'gone' meshes to nothing"
[ ! -e "$TMP/empty" ]; check "empty part: no directory made" 0 $?
out=$(bounded "$MIGUMI" mesh "$R/mesh-empty-part.mxg" -r 3.175 --resolution 48 -o "$TMP/empty2" 2>&1)
check "mesh-empty-part refused" 3 $?
contains "mesh-empty-part says why" "$out" "error:"

# D6: option values past their documented maxima are refused at once
t0=$(date +%s.%N)
out=$("$MIGUMI" check "$J" --voxels 4096 --voxel-samples 8 2>&1); check "check --voxels 4096 --voxel-samples 8" 2 $?
out=$("$MIGUMI" check "$J" --voxels 1024 --voxel-samples 2 2>&1); check "check voxel budget" 2 $?
contains "voxel budget named" "$out" "budget of 1024"
out=$("$MIGUMI" render "$J" --size 8192x8192 --resolution 2000 -o "$TMP/big.png" 2>&1); check "render 8192x8192" 2 $?
out=$("$MIGUMI" render "$J" --size 4096x4096 -o "$TMP/big.png" 2>&1); check "render pixel budget" 2 $?
contains "pixel budget named" "$out" "budget of 8388608"
out=$("$MIGUMI" render "$J" --resolution 513 -o "$TMP/big.png" 2>&1); check "render --resolution 513" 2 $?
out=$("$MIGUMI" mesh "$J" --resolution 2000 -o "$TMP/big" 2>&1); check "mesh --resolution 2000" 2 $?
t1=$(date +%s.%N)
[ "$(echo "$t1 - $t0 < 10" | bc)" -eq 1 ]; check "refusals are immediate" 0 $?
[ ! -e "$TMP/big.png" ] && [ ! -e "$TMP/big" ]; check "refusals wrote nothing" 0 $?

# D7: -o naming the input (directly or through a link) is refused; the input is untouched
cp "$J" "$TMP/x.mxg"
"$MIGUMI" export-json "$TMP/x.mxg" -o "$TMP/p.json" >/dev/null 2>&1
cp "$TMP/p.json" "$TMP/p.keep"
ln -s x.mxg "$TMP/link.mxg"
for c in "render $TMP/x.mxg -o $TMP/x.mxg" "render $TMP/x.mxg -o $TMP/link.mxg" \
         "optimize $TMP/x.mxg -o $TMP/x.mxg" "baseline $TMP/x.mxg --method mo -o $TMP/./x.mxg" \
         "export-json $TMP/x.mxg -o $TMP/x.mxg" "import $TMP/p.json -o $TMP/p.json" \
         "slice $TMP/x.mxg --cut female/socket -o $TMP/x.mxg"; do
    out=$("$MIGUMI" $c 2>&1); check "$c" 2 $?
    contains "$c says why" "$out" "is the input file"
done
cmp -s "$J" "$TMP/x.mxg"; check "input program untouched" 0 $?
cmp -s "$TMP/p.keep" "$TMP/p.json"; check "input project untouched" 0 $?

# D4/D8: writes leave nothing beside the target: after success, after kill -9 at random
# moments, after a full disk (RLIMIT_FSIZE; SIGXFSZ ignored so the write sees EFBIG)
mkdir -p "$TMP/w"
"$MIGUMI" export-json "$J" -o "$TMP/w/a.json" >/dev/null 2>&1; check "export-json" 0 $?
for d in 0.05 0.2 0.4 0.8; do
    "$MIGUMI" mesh "$J" -r 3.175 --resolution 64 -o "$TMP/w/k" >/dev/null 2>&1 &
    pid=$!
    sleep $d
    kill -9 $pid 2>/dev/null
    wait $pid 2>/dev/null
done
left=$(find "$TMP/w" -name '*.tmp*' | head -3)
[ -z "$left" ]; check "no temporary left after kill -9 ($left)" 0 $?
# the limit must be under one part's STL: the exact meshers write ari-tsugi's parts in
# about 7.5 KiB each, so 2 KiB (ulimit counts KiB blocks)
out=$(trap '' XFSZ; ulimit -f 2; "$MIGUMI" mesh "$J" -r 3.175 -o "$TMP/w/full" 2>&1); check "full disk: mesh fails" 1 $?
contains "full disk: says what failed" "$out" "cannot write"
left=$(find "$TMP/w" -name '*.tmp*' | head -3)
[ -z "$left" ]; check "no temporary left after a full disk ($left)" 0 $?
out=$(trap '' XFSZ; ulimit -f 8; "$MIGUMI" export-json "$J" -o "$TMP/w/a.json" 2>&1); check "full disk: export fails" 1 $?
"$MIGUMI" export-json "$J" -o "$TMP/w/b.json" >/dev/null 2>&1
cmp -s "$TMP/w/a.json" "$TMP/w/b.json"; check "full disk: old file intact" 0 $?

# D9: JSON syntax errors carry line and column
printf '\xff\xfe{}' >"$TMP/bom.json"
: >"$TMP/empty.json"
for f in bom empty; do
    out=$("$MIGUMI" import "$TMP/$f.json" -o "$TMP/$f.mxg" 2>&1); check "import $f.json" 3 $?
    contains "import $f.json located" "$out" "$f.json:1:1: error:"
done

# D10: 3MF output is the same bytes at another time and in another time zone
"$MIGUMI" mesh "$J" -r 3.175 --format 3mf -o "$TMP/t1" >/dev/null 2>&1; check "3mf 1" 0 $?
sleep 2
TZ=Pacific/Kiritimati "$MIGUMI" mesh "$J" -r 3.175 --format 3mf -o "$TMP/t2" >/dev/null 2>&1; check "3mf 2" 0 $?
cmp -s "$TMP/t1/ari-tsugi.3mf" "$TMP/t2/ari-tsugi.3mf"; check "3mf bytes identical" 0 $?

finish
