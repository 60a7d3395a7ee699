#!/usr/bin/env bash
# `allow end_grain` at the command line (issue #14): `info` says which parts allow
# end-grain setups, `bench` reports the joints whose file allows them (text and JSON),
# and a misused statement is one error line with its position and exit 3.
set -u
MIGUMI=$1
SRC=$2
BIN=$3
fails=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $1"; fails=$((fails + 1)); }

out=$("$MIGUMI" info "$SRC/joints/finger-joint.mxg" 2>&1)
n=$(printf '%s\n' "$out" | grep -c '^part .*end grain allowed$')
[ "$n" -eq 3 ] && ok || bad "info: $n parts say 'end grain allowed', want 3: $out"
out=$("$MIGUMI" info "$SRC/joints/ari-tsugi.mxg" 2>&1)
case "$out" in *"end grain allowed"*) bad "info ari-tsugi: $out" ;; *) ok ;; esac
out=$("$MIGUMI" info --json "$SRC/joints/finger-joint.mxg" 2>&1)
case "$out" in *'"allow_end_grain": true'*) ok ;; *) bad "info --json: no allow_end_grain: true" ;; esac

dir="$BIN/test_allow_cli.tmp"
rm -rf "$dir" && mkdir -p "$dir"
cp "$SRC/joints/finger-joint.mxg" "$SRC/joints/ari-tsugi.mxg" "$dir/"
out=$("$MIGUMI" bench "$dir" -r 3.175 --methods design --quiet 2>&1); rc=$?
[ $rc -eq 0 ] && ok || bad "bench: exit $rc"
case "$out" in *"end-grain setups allowed by the joint file"*"finger-joint: every part"*) ok ;; *) bad "bench: no end-grain note: $out" ;; esac
case "$out" in *"ari-tsugi: every part"*) bad "bench: ari-tsugi noted" ;; *) ok ;; esac
out=$("$MIGUMI" bench "$dir" -r 3.175 --methods design --quiet --json 2>&1)
n=$(printf '%s\n' "$out" | grep -c '"end_grain_allowed": "every part"')
[ "$n" -eq 1 ] && ok || bad "bench --json: $n end_grain_allowed, want 1"

printf 'part a { stock box(min = [0, 0, 0], max = [10, 90, 15])\n  allow endgrain }\n' > "$dir/bad.mxg"
out=$("$MIGUMI" info "$dir/bad.mxg" 2>&1); rc=$?
[ $rc -eq 3 ] && ok || bad "bad: exit $rc"
case "$out" in *"bad.mxg:2:9: error: unknown permission 'endgrain' after 'allow' (did you mean 'end_grain'?)") ok ;; *) bad "bad: $out" ;; esac
rm -rf "$dir"

echo "test_allow_cli: $pass passed, $fails failed"
[ $fails -eq 0 ]
