#!/usr/bin/env bash
# The library's contract with other programs (issue #11): libmigumi.so exports only the
# documented mg_ API (every exported symbol declared in include/migumi/), no module
# includes another module's private header, and an installed tree (headers, libraries,
# migumi.pc) builds and runs a small C program.
# usage: test_library_contract.sh CLI SOURCE_DIR BINARY_DIR
set -u
CLI=$1; SRC=$2; BIN=$3
. "$SRC/tests/support/shtest.sh"
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT

# ---- exports
SO=$(ls "$BIN"/libmigumi.so.*.*.* 2>/dev/null | head -1)
[ -n "$SO" ]; check "shared library built" 0 $?
nm -D --defined-only "$SO" | awk '$2 ~ /^[TDBRVW]$/ {print $3}' | sort -u > "$TMP/exports"
n=$(wc -l < "$TMP/exports")
[ "$n" -gt 50 ]; check "exports the API ($n symbols)" 0 $?
bad=$(grep -v '^mg_' "$TMP/exports" | head -5)
[ -z "$bad" ]; check "only mg_ symbols exported (not: $bad)" 0 $?
cat "$SRC"/include/migumi/*.h | sed 's,/\*.*\*/,,' > "$TMP/headers"
undeclared=""
while read -r s; do
    grep -qE "(^|[^A-Za-z0-9_])$s[[:space:]]*\(" "$TMP/headers" || undeclared="$undeclared $s"
done < "$TMP/exports"
[ -z "$undeclared" ]; check "every export declared in include/migumi/ (undeclared:$undeclared)" 0 $?

# ---- private headers stay in their module
for m in "$SRC"/src/*/; do
    m=$(basename "$m")
    for h in "$SRC"/src/"$m"/*.h; do
        [ -e "$h" ] || continue
        hn=$(basename "$h")
        users=$(grep -rlE "#include \"($m/)?$hn\"" "$SRC/src" "$SRC/cli" | grep -v "^$SRC/src/$m/" || true)
        [ -z "$users" ]; check "src/$m/$hn included only under src/$m/ (also: $users)" 0 $?
    done
done

# ---- install + pkg-config + a program built against the installed tree
if cmake --install "$BIN" --prefix "$TMP/inst" > "$TMP/install.log" 2>&1; then
    check "cmake --install" 0 0
    PC=$(dirname "$(find "$TMP/inst" -name migumi.pc | head -1)")
    cat > "$TMP/hello.c" <<'C'
#include <migumi/geom2.h>
#include <stdio.h>
int main(void)
{
    mg_shape s = {0}, o = {0};
    mg_error err;
    if (mg_shape_rect(0, 0, 40, 20, &s, &err) || mg_shape_open(&s, 3.175, &o, &err))
        return 2;
    printf("%.6f\n", mg_shape_area(&o));
    mg_shape_free(&s);
    mg_shape_free(&o);
    return 0;
}
C
    flags=$(PKG_CONFIG_PATH="$PC" pkg-config --cflags --libs migumi 2>&1)
    check "pkg-config finds migumi ($flags)" 0 $?
    # shellcheck disable=SC2086
    cc -std=c17 "$TMP/hello.c" -o "$TMP/hello" $flags > "$TMP/cc.log" 2>&1
    rc=$?; check "a program compiles and links against the installed tree: $(head -3 "$TMP/cc.log")" 0 $rc
    out=$(LD_LIBRARY_PATH=$(dirname "$(find "$TMP/inst" -name 'libmigumi.so' | head -1)") "$TMP/hello" 2>&1)
    # opening a 40 x 20 rectangle by r rounds its four corners: 800 - (4 - pi) r^2
    exp=$(awk 'BEGIN { r = 3.175; printf "%.6f", 800 - (4 - atan2(0, -1)) * r * r }')
    [ "$out" = "$exp" ]; check "installed library computes the opened rectangle ($out vs $exp)" 0 $?
else
    check "cmake --install: $(tail -3 "$TMP/install.log")" 0 1
fi
finish
