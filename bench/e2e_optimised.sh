#!/usr/bin/env bash
# End to end on the optimised dataset (issue #13's acceptance, the full variant): every
# joint of joints/ optimised at r = 3.175, planned by `migumi cam` (the long 1/4" bit
# where a cut is deeper than the standard one's flutes) and read back by
# `migumi simulate` at RES mm (default 0.1): prints per joint the worst deviation and
# volume error over its parts, and a summary. Figures: docs/benchmarks.md ("simulate").
# usage: bench/e2e_optimised.sh [MIGUMI] [RES] [JOBS]
set -u
B=${1:-build/migumi}
RES=${2:-0.1}
JOBS=${3:-2}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
one() {
    f=$1; n=$(basename "$f" .mxg); d="$W/$n"; mkdir -p "$d"
    t0=$(date +%s.%N)
    "$B" optimize "$f" -r 3.175 -o "$d/opt.mxg" --quiet >/dev/null 2>"$d/opt.err" || { echo "$n optimize-failed"; return; }
    if ! "$B" cam "$d/opt.mxg" --no-pictures -o "$d/cam" >/dev/null 2>"$d/cam.err"; then
        if ! "$B" cam "$d/opt.mxg" --tool upcut-1/4-long --no-pictures -o "$d/cam" >/dev/null 2>"$d/cam.err"; then
            echo "$n refused: $(grep -m1 error "$d/cam.err" | cut -c1-160)"; return
        fi
    fi
    t1=$(date +%s.%N)
    out=$("$B" simulate "$d/opt.mxg" "$d"/cam/*.nc --resolution "$RES" --json 2>/dev/null); rc=$?
    t2=$(date +%s.%N)
    read -r dev vol rap <<<"$(echo "$out" | python3 -c '
import json, sys
d = json.load(sys.stdin)
parts = d if isinstance(d, list) else d.get("parts", [d])
dev = max(max(p["max_gouge_mm"], p["max_leftover_mm"]) for p in parts)
vol = max(abs(p["volume_error"]) for p in parts) * 100
rap = sum(p["rapids_in_material"]["count"] for p in parts)
print("%.4f %.6f %d" % (dev, vol, rap))' 2>/dev/null || echo "? ? ?")"
    printf "%s rc=%d max_dev_mm=%s max_vol_err_pct=%s rapids_in_material=%s cam_s=%.1f sim_s=%.1f\n" \
        "$n" "$rc" "$dev" "$vol" "$rap" "$(echo "$t1 - $t0" | bc)" "$(echo "$t2 - $t1" | bc)"
}
export -f one; export B RES W
ls joints/*.mxg | xargs -P "$JOBS" -I{} bash -c 'one {}' | sort > "$W/res.txt"
cat "$W/res.txt"
ok=$(grep -c " rc=0 " "$W/res.txt"); n=$(wc -l < "$W/res.txt")
echo "summary: $ok of $n joints reproduced within tolerance at $RES mm"
