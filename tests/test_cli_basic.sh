#!/usr/bin/env bash
# The migumi command's own conventions: help, version, usage errors, exit codes.
# Run by CTest as: bash test_cli_basic.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
. "$SRC/tests/support/shtest.sh"

out=$("$MIGUMI" --help 2>&1); check "--help" 0 $?
contains "--help lists commands" "$out" "info FILE"
contains "--help lists exit codes" "$out" "exit codes"
out=$("$MIGUMI" --version 2>&1); check "--version" 0 $?
contains "--version" "$out" "migumi 0."
"$MIGUMI" >/dev/null 2>&1; check "no command" 2 $?
out=$("$MIGUMI" frobnicate 2>&1); check "unknown command" 2 $?
contains "unknown command message" "$out" "unknown command 'frobnicate'"
for c in info import export-json geom mesh render slice check baseline optimize validate bench gallery demo; do
    out=$("$MIGUMI" help "$c" 2>&1); check "help $c" 0 $?
    contains "help $c shows usage" "$out" "usage: migumi $c"
done
out=$("$MIGUMI" info 2>&1); check "info without file" 2 $?
contains "info usage error names the command" "$out" "migumi info: missing FILE"
out=$("$MIGUMI" info --bogus x.mxg 2>&1); check "info unknown option" 2 $?
out=$("$MIGUMI" info /nonexistent/x.mxg 2>&1); check "info missing file" 1 $?
contains "missing file message" "$out" "/nonexistent/x.mxg: error: cannot open"
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ]; check "missing file: one line" 0 $?
out=$("$MIGUMI" info x.mxg --set novalue 2>&1); check "--set without =" 2 $?
out=$("$MIGUMI" import a.json 2>&1); check "import without -o" 2 $?

# Valid examples print something sensible.
for f in "$SRC"/tests/examples/*.mxg; do
    [ -e "$f" ] || continue
    out=$("$MIGUMI" info "$f" 2>&1); check "info $f" 0 $?
    contains "info $f lists parts" "$out" "part "
    out=$("$MIGUMI" info "$f" --json 2>&1); check "info --json $f" 0 $?
    contains "info --json $f" "$out" '"parts"'
    # Same input, same bytes.
    out2=$("$MIGUMI" info "$f" --json 2>&1)
    [ "$out" = "$out2" ]; check "info --json deterministic $f" 0 $?
done

finish
