#!/usr/bin/env bash
# The numbers a `migumi view` page shows against `migumi check --json` run on the same
# joint (issue #19): per method, overlap, gap, V and D within 0.25 mm^3 (the page
# integrates with 3 Gauss-Legendre points per interval, check with 5: docs/viewer.md;
# the largest difference on the bundled joints is sumi-niho-kama-tsugi's 0.14 mm^3)
# and the same millable verdict, on joints with oblique cuts (where the sections and
# booleans are the most work) and on one with axis-parallel cuts. Guards the speed-ups
# of the viewer's pipeline: a change in the sections, booleans or integration that moves
# a figure shows here.
# Run by CTest as: bash test_view_metrics.sh MIGUMI_EXE SOURCE_DIR BINARY_DIR
set -u
MIGUMI=$1
SRC=$2
BIN=$3
. "$SRC/tests/support/shtest.sh"
command -v python3 >/dev/null 2>&1 || { echo "skipped: python3 is not installed"; exit 77; }
TMP=$(mktemp -d "$BIN/view_metrics.XXXXXX")
trap 'rm -rf "$TMP"' EXIT

for j in shiho-ari-tsugi-type-3 sumi-niho-kama-tsugi koshikake-ari-tsugi; do
    f="$SRC/joints/$j.mxg"
    "$MIGUMI" view "$f" --methods design,mo -o "$TMP/$j.html" >/dev/null 2>&1
    check "view $j" 0 $?
    # the page's Omega comes from an 8-cell voxel grid with one sample: the same here
    "$MIGUMI" check "$f" --exact --voxels 8 --voxel-samples 1 --fail-on none --json >"$TMP/$j.design.json" 2>/dev/null
    check "check $j design" 0 $?
    "$MIGUMI" check "$f" --method mo --voxels 8 --voxel-samples 1 --fail-on none --json >"$TMP/$j.mo.json" 2>/dev/null
    check "check $j mo" 0 $?
    out=$(python3 - "$TMP/$j.html" "$TMP/$j.design.json" "$TMP/$j.mo.json" <<'PY'
import json, re, sys
page = open(sys.argv[1], encoding="utf-8").read()
m = re.search(r'<script type="application/json" id="mg-data">(.*?)</script>', page, re.S)
if not m:
    print("no data block"); sys.exit(1)
data = json.loads(m.group(1))
bad = []
for meth, path in (("design", sys.argv[2]), ("mo", sys.argv[3])):
    ref = json.load(open(path))
    got = next(x for x in data["methods"] if x["name"] == meth)["metrics"]
    for key, rk in (("overlap", "overlap_mm3"), ("gap", "gap_mm3"), ("V", "violation_mm3"), ("D", "deviation_mm3")):
        if abs(got[key] - ref[rk]) > 0.25:
            bad.append("%s %s: page %g, check %g" % (meth, key, got[key], ref[rk]))
    if got["millable"] != ref["millable"]:
        bad.append("%s millable: page %s, check %s" % (meth, got["millable"], ref["millable"]))
print("; ".join(bad) if bad else "ok")
PY
)
    contains "page metrics of $j agree with check" "$out" "ok"
    lacks "page metrics of $j agree with check" "$out" ":"
done
finish
