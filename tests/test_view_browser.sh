#!/usr/bin/env bash
# The viewer page in a real browser: headless Chromium (software WebGL2 via SwiftShader)
# loads pages written by `migumi view` from file URLs with ?test=1; the page's self-test
# (web/viewer.js, runTest) draws and reads back pixels and writes its result into the DOM,
# which --dump-dom prints. Checks: WebGL2 works; no console error, uncaught exception or
# policy violation (page hooks and Chromium's log); the canvas is not blank and shows every
# part's colour; the assembly slider changes the picture; the method switch changes the
# overlap / gap overlay; the page loads no resource at all; without WebGL the page says so.
# Exits 77 (skipped) when Chromium is not installed.
# usage: bash test_view_browser.sh MIGUMI SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
. "$SRC/tests/support/shtest.sh"

CHROME=""
for c in chromium chromium-browser google-chrome; do
    if command -v "$c" >/dev/null 2>&1; then CHROME=$(command -v "$c"); break; fi
done
if [ -z "$CHROME" ]; then
    echo "SKIP: chromium not found, so the viewer's browser test did not run (scripts/install-deps installs it)"
    exit 77
fi

WORK="$(cd "$BIN" && pwd)/test_view_browser.tmp" # absolute: it goes into file:// URLs
rm -rf "$WORK"
mkdir -p "$WORK"

# browse PAGE QUERY [EXTRA FLAGS...]: the DOM after load on stdout, Chromium's log in $WORK/log
browse() {
    local page=$1 query=$2
    shift 2
    local profile
    profile=$(mktemp -d "$WORK/profile.XXXXXX")
    timeout 120 "$CHROME" --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking \
        --disable-component-update --disable-sync --disable-quic --enable-unsafe-swiftshader \
        --user-data-dir="$profile" --enable-logging=stderr --v=0 --window-size=1000,700 "$@" \
        --dump-dom "file://$page?$query" 2>"$WORK/log"
    rm -rf "$profile"
}

# field JSON NAME: the raw value of a top-level scalar or flat array field
field() { printf '%s' "$1" | grep -o "\"$2\":\(\[[^]]*\]\|[^,}]*\)" | head -1 | sed "s/^\"$2\"://"; }

# check_page NAME PAGE NMETHODS: run the self-test and check its result
check_page() {
    local name=$1 page=$2 nm=$3
    local dom
    dom=$(browse "$page" "test=1")
    res=$(printf '%s' "$dom" | grep -o '<pre id="mg-test-result">[^<]*' | sed 's/^<pre id="mg-test-result">//; s/&quot;/"/g')
    if [ -z "$res" ]; then
        echo "FAIL: $name: no self-test result in the DOM"; fails=$((fails + 1))
        head -c 2000 "$WORK/log"
        return
    fi
    echo "$name: $res" | cut -c1-400
    contains "$name: WebGL2" "$res" '"webgl":true'
    contains "$name: no page error" "$res" '"errors":[]'
    contains "$name: no resource loaded" "$res" '"resources":[]'
    contains "$name: keyboard shortcuts" "$res" '"keys":{"method":true,"axis":true,"explode":true,"overlap":true}'
    # Chromium's own log: uncaught exceptions and refused loads
    local log
    log=$(grep -E 'CONSOLE.*(Uncaught|Refused to|Failed to load|ERR_)' "$WORK/log" || true)
    lacks "$name: console log" "$log" 'CONSOLE'
    local covered width height parts
    covered=$(field "$res" covered)
    width=$(field "$res" width)
    height=$(field "$res" height)
    [ "${covered:-0}" -gt $((width * height / 100)) ] && pass=$((pass + 1)) ||
        { echo "FAIL: $name: canvas nearly blank ($covered px covered)"; fails=$((fails + 1)); }
    parts=$(field "$res" partPixels | tr -d '[]')
    local i=0
    for n in ${parts//,/ }; do
        [ "$n" -gt 20 ] && pass=$((pass + 1)) ||
            { echo "FAIL: $name: part $i's colour covers only $n px"; fails=$((fails + 1)); }
        i=$((i + 1))
    done
    [ "$i" -ge 2 ] && pass=$((pass + 1)) || { echo "FAIL: $name: $i part colours counted"; fails=$((fails + 1)); }
    local moved
    moved=$(field "$res" stateChanged)
    [ "${moved:-0}" -gt $((covered / 50)) ] && pass=$((pass + 1)) ||
        { echo "FAIL: $name: the assembly slider changed only $moved px"; fails=$((fails + 1)); }
    local sect
    sect=$(field "$res" sectionChanged)
    [ "${sect:-0}" -gt 0 ] && pass=$((pass + 1)) || { echo "FAIL: $name: the section plane changed nothing"; fails=$((fails + 1)); }
    # the design has no overlap or gap to draw
    contains "$name: design overlay empty" "$res" '"overlay":[{"overlap":0,"gap":0}'
    if [ "$nm" -ge 2 ]; then
        local ov
        ov=$(field "$res" overlayChanged)
        [ "${ov:-0}" -gt 0 ] && pass=$((pass + 1)) ||
            { echo "FAIL: $name: switching design -> mo did not change the overlay"; fails=$((fails + 1)); }
    fi
}

# 1. two parts with assembly states: design (no overlay), MO (overlap), ODF
J1="$SRC/joints/koshikake-ari-tsugi.mxg"
out=$("$MIGUMI" view "$J1" --methods design,mo,odf -o "$WORK/koshikake.html" 2>&1)
check "view koshikake ($out)" 0 $?
check_page koshikake "$WORK/koshikake.html" 3

# 2. three parts
J2="$SRC/joints/kanawa-tsugi.mxg"
out=$("$MIGUMI" view "$J2" --methods design,mo -o "$WORK/kanawa.html" 2>&1)
check "view kanawa ($out)" 0 $?
check_page kanawa "$WORK/kanawa.html" 2

# 3. dogbones open gaps (blue)
J3="$SRC/joints/kiguchi-ari.mxg"
out=$("$MIGUMI" view "$J3" --methods design,dogbone -o "$WORK/kiguchi.html" 2>&1)
check "view kiguchi ($out)" 0 $?
check_page kiguchi "$WORK/kiguchi.html" 2
gap=$(printf '%s' "$res" | grep -o '"overlay":\[{[^}]*},{[^}]*}' | sed 's/.*"gap"://; s/}//')
[ "${gap:-0}" -gt 0 ] && pass=$((pass + 1)) || { echo "FAIL: kiguchi: dogbone draws no gap"; fails=$((fails + 1)); }

# the file has no address of anything outside it
urls=$(grep -aoE '(https?|ftp|wss?)://[^"'"'"' )]*' "$WORK/koshikake.html" "$WORK/kanawa.html" || true)
lacks "no URL in the pages" "$urls" '://'

# 4. WebGL turned off: a plain message, no error
dom=$(browse "$WORK/koshikake.html" "test=1" --disable-webgl --disable-3d-apis)
res=$(printf '%s' "$dom" | grep -o '<pre id="mg-test-result">[^<]*' | sed 's/^<pre id="mg-test-result">//; s/&quot;/"/g')
contains "no WebGL: reported" "$res" '"webgl":false'
contains "no WebGL: no error" "$res" '"errors":[]'
contains "no WebGL: message shown" "$dom" 'needs WebGL2'

finish
