#!/usr/bin/env bash
# bench-size.sh - cost of the plant against scene size, in instructions (callgrind) per particle-substep.
#
# For rings 20, 80, 320 (ring spacing kept: length = 0.4 x rings) and 24, 48, 96 particles per ring,
# runs plant/benches/size.rs open loop (a travelling contraction wave, no bus) under
# valgrind --tool=callgrind for 400 and for 0 control steps and prints
# (Ir(400) - Ir(0)) / (particles x substeps x 400): the plant's instructions per particle and
# physics substep, without process start-up and the static start, and the same per particle of the rings
# the membrane pass moved (the rest sit exactly still and are skipped). Then the wall-time table of the
# same bench (best of 5 episodes; noisy on a shared machine, the instruction counts are not).
#   usage: bash scripts/bench-size.sh [SIZES="20,24 320,96"] [WALL=0 to skip the wall-time table]
# Needs valgrind (Debian package `valgrind`).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "bench-size: valgrind not found (apt-get install valgrind)" >&2; exit 1; }
SIZES=${SIZES:-"20,24 20,48 20,96 80,24 80,48 80,96 320,24 320,48 320,96"}
STEPS=400

bin=$(cargo bench -q -p plant --bench size --no-run --message-format=json 2>/dev/null |
  grep '"kind":\["bench"\]' | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -n 1)
[ -x "$bin" ] || { echo "bench-size: could not build plant/benches/size.rs" >&2; exit 1; }

dir=$(mktemp -d /tmp/peristalsis-bench-size.XXXXXX)
trap 'rm -rf "$dir"' EXIT

# Total instructions (Ir) of one open-loop episode of $1 (rings,per_ring) over $2 steps.
instructions() {
  valgrind --tool=callgrind --callgrind-out-file="$dir/out" \
    "$bin" --only "$1" --steps "$2" --reps 1 --no-count >"$dir/table" 2>"$dir/log" || {
    cat "$dir/log" >&2
    exit 1
  }
  sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$dir/out"
}

echo "| rings | particles/ring | particles | substeps | instructions per episode | instructions per particle-substep | rings awake per step | instructions per awake particle-substep |"
echo "|---|---|---|---|---|---|---|---|"
for size in $SIZES; do
  full=$(instructions "$size" "$STEPS")
  substeps=$(awk -F'|' 'NR == 3 { gsub(/ /, "", $5); print $5 }' "$dir/table")
  none=$(instructions "$size" 0)
  # Rings the membrane pass moved (the others rest exactly), from a native counted run.
  "$bin" --only "$size" --steps "$STEPS" --reps 1 >"$dir/counted"
  awake=$(awk -F'|' 'NR == 3 { gsub(/ /, "", $7); print $7 }' "$dir/counted")
  awk -v size="$size" -v full="$full" -v none="$none" -v steps="$STEPS" -v nsub="$substeps" -v awake="$awake" 'BEGIN {
    split(size, s, ",")
    particles = s[1] * s[2]
    per = (full - none)
    printf "| %d | %d | %d | %d | %.0f | %.2f | %.1f | %.2f |\n", s[1], s[2], particles, nsub, per,
      per / (particles * nsub * steps), awake, per / (awake * s[2] * nsub * steps)
  }'
done

if [ "${WALL:-1}" != 0 ]; then
  echo
  echo "Wall time (best of 5 episodes; contact rings counted in a separate run):"
  echo
  "$bin"
fi
