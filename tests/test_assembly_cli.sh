#!/usr/bin/env bash
# migumi check --assembly: a collision along the state path is found and located.
set -u
MIGUMI=$1
SRC=$2
fails=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $1"; fails=$((fails + 1)); }

out=$("$MIGUMI" check --assembly "$SRC/tests/assembly/lift.mxg" 2>&1); rc=$?
[ $rc -eq 0 ] && ok || bad "lift: exit $rc ($out)"
case "$out" in *"assembly ok"*) ok ;; *) bad "lift: no 'assembly ok' in: $out" ;; esac

out=$("$MIGUMI" check --assembly "$SRC/tests/assembly/collide.mxg" 2>&1); rc=$?
[ $rc -eq 1 ] && ok || bad "collide: exit $rc, expected 1 ($out)"
case "$out" in *"first collision: block and peg"*) ok ;; *) bad "collide: collision not reported: $out" ;; esac
# a collision stops the check: no "still within" line (it used to pair a part with itself)
case "$out" in *"still within"*) bad "collide: separation reported after a collision: $out" ;; *) ok ;; esac

out=$("$MIGUMI" check --assembly --json "$SRC/tests/assembly/collide.mxg" 2>&1)
case "$out" in *'"assemblable": false'*) ok ;; *) bad "collide --json: $out" ;; esac
# The peg starts to hit the wall as soon as it moves: the first colliding step is early.
frac=$(printf '%s\n' "$out" | sed -n 's/.*"fraction": \([0-9.e-]*\).*/\1/p')
awk -v f="$frac" 'BEGIN { exit !(f > 0 && f < 0.2) }' && ok || bad "collide: fraction '$frac' not in (0, 0.2)"

for f in "$SRC"/joints/koshikake-ari-tsugi.mxg "$SRC"/joints/finger-joint.mxg; do
    out=$("$MIGUMI" check --assembly "$f" 2>&1); rc=$?
    [ $rc -eq 0 ] && ok || bad "$f: $out"
done
echo "$pass passed, $fails failed"
[ "$fails" -eq 0 ]
