#!/usr/bin/env bash
# bench/sim_bench over every joint of joints/: `migumi cam` writes each joint's programs
# (the long 1/4" bit where the standard one's flutes are too short), then sim_bench
# simulates them at RES mm (default 0.1) with THREADS threads (default 2) and prints per
# joint its parts' dexel-moves, the process's CPU seconds (/usr/bin/time, user + system:
# reading, stock and model dexels, sweep, volumes and comparison) and CPU seconds per
# million dexel-moves. Run it under nice on a shared machine; figures: docs/benchmarks.md.
# usage: [JOINTS="name ..."] bench/sim_joints.sh [BUILD_DIR] [RES] [THREADS] [SIM_BENCH]
# (JOINTS: only these joints of joints/; SIM_BENCH: another sim_bench binary, e.g. an
# older build's, for a before/after comparison on the same programs)
set -u
BUILD=${1:-build}
RES=${2:-0.1}
THREADS=${3:-2}
BENCH=${4:-$BUILD/sim_bench}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
printf "%-34s %6s %12s %8s %10s\n" joint parts dexel-moves cpu_s cpu_s/M
total=0
worst=0
for f in joints/*.mxg; do
    n=$(basename "$f" .mxg)
    [ -z "${JOINTS:-}" ] || [[ " $JOINTS " == *" $n "* ]] || continue
    d="$W/$n"
    mkdir -p "$d"
    if ! "$BUILD/migumi" cam "$f" --no-pictures -o "$d" >/dev/null 2>&1 &&
        ! "$BUILD/migumi" cam "$f" --tool upcut-1/4-long --no-pictures -o "$d" >/dev/null 2>&1; then
        printf "%-34s refused by migumi cam\n" "$n"
        continue
    fi
    /usr/bin/time -f '%U %S' -o "$d/time" "$BENCH" --threads "$THREADS" --resolution "$RES" "$f" "$d"/*.nc \
        >"$d/out" 2>&1 || { printf "%-34s sim_bench failed: %s\n" "$n" "$(tail -1 "$d/out")"; continue; }
    cpu=$(awk '{ printf "%.2f", $1 + $2 }' "$d/time")
    parts=$(grep -c '^part .* programs, ' "$d/out")
    pairs=$(sed -n 's/^part .* moves, \([0-9]*\) dexel-moves:.*/\1/p' "$d/out" | awk '{ s += $1 } END { print s + 0 }')
    printf "%-34s %6d %12d %8.2f %10.3f\n" "$n" "$parts" "$pairs" "$cpu" "$(echo "$cpu / ($pairs / 1000000)" | bc -l)"
    total=$(echo "$total + $cpu" | bc -l)
    worst=$(echo "if ($cpu > $worst) $cpu else $worst" | bc -l)
done
printf "total %.1f cpu s, worst joint %.2f cpu s (resolution %s mm, %s threads)\n" "$total" "$worst" "$RES" "$THREADS"
