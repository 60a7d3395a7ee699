#!/usr/bin/env bash
# The malformed-input corpus: every tests/bad/*.mxg (plus files generated here: binary
# garbage, invalid UTF-8, a 10 MB line, ...) must make `migumi info` fail cleanly:
# exit code 3, exactly one line on stderr of the form FILE:LINE:COL: error: MSG (or
# "--set...: error: MSG" for override errors) containing the file's `# expect:` text,
# nothing on stdout, no sanitizer report.
# Directives in a file's leading comment lines:
#   # expect: TEXT    (required, first line) a substring of the error message
#   # set: NAME=VALUE pass --set NAME=VALUE
#   # at: LINE:COL    (optional, second line) the error must be at this position
# usage: bash bad_inputs.sh MIGUMI SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
WORK="$BIN/bad_inputs.tmp"
rm -rf "$WORK"
mkdir -p "$WORK"

# ---- generated inputs (kept out of git) ----
gen() { # name expect-text, content on stdin
    { printf '# expect: %s\n' "$2"; cat; } >"$WORK/$1.mxg"
}
printf 'part a {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])\n\000\001\002\377\376 garbage\n}\n' | gen binary_nul "NUL byte"
printf '\177ELF\002\001\001\000\000\000\000\000' | gen binary_elf "control character 0x7f"
printf 'let x = 1\n\377\376\375\n' | gen utf8_invalid_byte "invalid UTF-8 byte 0xff"
printf 'let x = 1 \300\257\n' | gen utf8_overlong "invalid UTF-8 byte 0xc0"
printf 'joint "abc \355\240\200" {\n}\n' | gen utf8_surrogate_in_string "invalid UTF-8 byte 0xed in a string"
printf 'let x = 1 # comment \342\202\n' | gen utf8_truncated_in_comment "invalid UTF-8 byte 0xe2 in a comment"
printf 'let x = 1\n\001\n' | gen control_char "control character 0x01"
printf 'joint "caf\303' | gen utf8_truncated_eof "invalid UTF-8 byte 0xc3 in a string"
printf 'let x = 1 +' | gen truncated_expr "expected an expression, found end of file"
printf 'part a {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])\n  cut c {\n    plane origin [0, 0' | gen truncated_vector "expected ',' or ']' in a list, found end of file"
# 10 MB on one line: a long sum that ends in an unknown name.
# A 10 MB number.
{ printf 'let x = 1'; head -c 10000000 /dev/zero | tr '\0' '0'; printf '\n'; } | gen long_number "number out of range"
{ printf 'let x = 0'; head -c 10000000 /dev/zero | tr '\0' '+' | sed 's/+/+1/g' | head -c 10000000; printf ' + zz\n'; } | gen long_line "unknown name 'zz'"
# 10 MB comment line, then an error on the next line.
{ printf '#'; head -c 10000000 /dev/zero | tr '\0' 'x'; printf '\nlet y = 1 / 0\n'; } | gen long_comment "division by zero"
# A 10 MB identifier.
{ printf 'let x = '; head -c 10000000 /dev/zero | tr '\0' 'a'; printf '\n'; } | gen long_ident "unknown name 'aaaa"
# Deep nesting of brackets and calls.
{ printf 'let x = '; for i in $(seq 1000); do printf '['; done; printf '1'; } | gen deep_brackets "nesting too deep"
{ printf 'let x = '; for i in $(seq 500); do printf 'abs('; done; printf '1'; } | gen deep_calls "nesting too deep"
{ printf 'let x = 2'; for i in $(seq 400); do printf '^2'; done; printf '\n'; } | gen deep_power "nesting too deep"
# Lets that double a shape 40 times: must stop at the work limit, not run out of memory.
{ printf 'let a0 = rect([1, 1])\n'; for i in $(seq 1 40); do printf 'let a%d = union(a%d, a%d)\n' "$i" $((i - 1)) $((i - 1)); done; } | gen shape_doubling "too large"
# A 1100-deep CSG tree built one let at a time.
{ printf 'let a0 = rect([1, 1])\n'; for i in $(seq 1 1100); do printf 'let a%d = complement(a%d)\n' "$i" $((i - 1)); done; } | gen shape_chain "nested too deeply"

fail=0
count=0
check() { # file
    local f=$1
    local first expect setarg at
    first=$(head -n 1 "$f")
    expect=${first#\# expect: }
    if [ "$expect" = "$first" ] || [ -z "$expect" ]; then
        echo "FAIL $f: first line must be '# expect: TEXT'"
        fail=1
        return
    fi
    setarg=$(head -n 5 "$f" | grep -a -m1 '^# set: ' | sed 's/^# set: //')
    at=$(head -n 2 "$f" | tail -n 1 | grep -a '^# at: ' | sed 's/^# at: //')
    local out="$WORK/out.txt" err="$WORK/err.txt" rc
    if [ -n "$setarg" ]; then
        "$MIGUMI" info "$f" --set "$setarg" >"$out" 2>"$err"
    else
        "$MIGUMI" info "$f" >"$out" 2>"$err"
    fi
    rc=$?
    count=$((count + 1))
    local nlines msg
    nlines=$(wc -l <"$err")
    msg=$(head -c 2000 "$err")
    if [ "$rc" -ne 3 ]; then
        echo "FAIL $f: exit code $rc (want 3): $msg"
        fail=1
        return
    fi
    if [ -s "$out" ]; then
        echo "FAIL $f: wrote to stdout: $(head -c 200 "$out")"
        fail=1
    fi
    if [ "$nlines" -ne 1 ]; then
        echo "FAIL $f: stderr has $nlines lines (want 1): $(head -c 600 "$err")"
        fail=1
        return
    fi
    if grep -aq -e 'Sanitizer' -e 'runtime error' "$err"; then
        echo "FAIL $f: sanitizer report"
        fail=1
    fi
    if [ -n "$setarg" ]; then
        if ! grep -aqE -e '^--set( [A-Za-z_][A-Za-z0-9_]*:[0-9]+:[0-9]+)?: error: ' "$err"; then
            echo "FAIL $f: not '--set...: error: MSG': $msg"
            fail=1
        fi
    else
        # FILE:LINE:COL: error: — compare the prefix literally (paths may hold regex chars).
        local prefix="${msg%%: error: *}"
        local rest="${prefix#"$f":}"
        if [ "$rest" = "$prefix" ] || ! [[ "$rest" =~ ^[1-9][0-9]*:[1-9][0-9]*$ ]]; then
            echo "FAIL $f: not 'FILE:LINE:COL: error: MSG': $msg"
            fail=1
        elif [ -n "$at" ] && [ "$rest" != "$at" ]; then
            echo "FAIL $f: error at $rest, want $at: $msg"
            fail=1
        fi
    fi
    if ! grep -aqF -e "$expect" "$err"; then
        echo "FAIL $f: message lacks '$expect': $msg"
        fail=1
    fi
}

for f in "$SRC"/tests/bad/*.mxg "$WORK"/*.mxg; do
    check "$f"
done
if [ "$count" -lt 45 ]; then
    echo "FAIL: only $count bad inputs"
    fail=1
fi
echo "bad_inputs: $count files checked"
[ "$fail" -eq 0 ] && rm -rf "$WORK"
exit $fail
