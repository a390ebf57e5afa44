#!/usr/bin/env bash
# bench-c.sh - the Rust plant against the C reference plant (bench/c-reference/) on the default
# episode (400 control steps, human window): agreement first, then paired wall time, then callgrind
# instructions per episode.
#
#   1. builds the C plant (bench/c-reference/build.sh: baseline -O2 x86-64, AVX2 -O3, AVX2 -O3 skipping
#      the rings at rest as the Rust plant does, -march=native)
#      and `peristalsis`; checks that the C's final dz equals `simulate --json`'s (<= 1e-12 relative)
#      for three windows, and runs tests/c_reference.rs (the per-step actuator words identical);
#   2. times PAIRS pairs of whole processes, `peristalsis simulate --repeat REPEAT` then
#      `cref-VARIANT --repeat REPEAT`, one after the other (A B A B ...), and prints the median of
#      the per-pair ratios Rust / C (pairing keeps the ratio meaningful when the machine's speed drifts);
#   3. counts instructions per episode with callgrind for both, as scripts/bench-instructions.sh does:
#      (Ir(repeat 21) - Ir(repeat 1)) / 20 (not for the native build: valgrind has no AVX-512).
#
#   usage: [PAIRS=5] [REPEAT=2000] [VARIANTS="avx2 baseline native"] [SKIP_TEST=1] bash scripts/bench-c.sh
# Needs a C compiler (cc, or CC) and valgrind (Debian packages gcc, valgrind).
set -euo pipefail
cd "$(dirname "$0")/.."
PAIRS=${PAIRS:-5}
REPEAT=${REPEAT:-2000}
VARIANTS=${VARIANTS:-avx2 avx2-rest baseline native}
command -v valgrind >/dev/null || { echo "bench-c: valgrind not found (apt-get install valgrind)" >&2; exit 1; }

out=target/c-reference
bash bench/c-reference/build.sh "$out"
cargo build -q --release -p hil --bin peristalsis
rust=target/release/peristalsis
dir=$(mktemp -d /tmp/peristalsis-bench-c.XXXXXX)
trap 'rm -rf "$dir"' EXIT

echo "== agreement (final dz, C against simulate --json)"
for window in 11000 11100 10100; do
  want=$("$rust" simulate --policy "window:$window" --json | sed -n 's/^ *"final_dz": *\([^,]*\),*$/\1/p')
  for variant in $VARIANTS; do
    got=$("$out/cref-$variant" --window "$window" | sed -n 's/^final_dz //p')
    awk -v w="$want" -v g="$got" -v name="cref-$variant" -v win="$window" 'BEGIN {
      rel = (g - w) / w; if (rel < 0) rel = -rel
      printf "  window %s  %-14s final_dz %s  Rust %s  rel %.1e\n", win, name, g, w, rel
      if (rel > 1e-12) { print "bench-c: the C plant disagrees with the Rust plant" > "/dev/stderr"; exit 1 }
    }'
  done
done
if [ -z "${SKIP_TEST:-}" ]; then
  cargo test -q --release -p peristalsis-tests --test c_reference >"$dir/test.log" 2>&1 \
    || { cat "$dir/test.log" >&2; echo "bench-c: tests/c_reference.rs failed" >&2; exit 1; }
  echo "  tests/c_reference.rs: per-step actuator words identical, final dz within 1e-12 (passed)"
fi

# Wall seconds of one whole process.
seconds() {
  local start end
  start=$(date +%s%N)
  "$@" >/dev/null
  end=$(date +%s%N)
  awk -v a="$start" -v b="$end" 'BEGIN { printf "%.6f\n", (b - a) / 1e9 }'
}

# The median of the numbers on stdin.
median() {
  sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}

echo "== paired wall time: $PAIRS pairs of $REPEAT episodes (load average before: $(cut -d' ' -f1-3 /proc/loadavg))"
for variant in $VARIANTS; do
  : >"$dir/pairs.$variant"
  seconds "$rust" simulate --repeat "$REPEAT" --force >/dev/null # warm-up
  seconds "$out/cref-$variant" --repeat "$REPEAT" >/dev/null
  for _ in $(seq "$PAIRS"); do
    a=$(seconds "$rust" simulate --repeat "$REPEAT" --force)
    b=$(seconds "$out/cref-$variant" --repeat "$REPEAT")
    echo "$a $b" >>"$dir/pairs.$variant"
  done
  ratio=$(awk '{ print $1 / $2 }' "$dir/pairs.$variant" | median)
  ms_rust=$(awk -v r="$REPEAT" '{ print 1e3 * $1 / r }' "$dir/pairs.$variant" | median)
  ms_c=$(awk -v r="$REPEAT" '{ print 1e3 * $2 / r }' "$dir/pairs.$variant" | median)
  printf "  Rust / cref-%-10s median ratio %.3f  (median per episode: Rust %.3f ms, C %.3f ms)\n" \
    "$variant" "$ratio" "$ms_rust" "$ms_c"
done
echo "  (load average after: $(cut -d' ' -f1-3 /proc/loadavg))"

echo "== callgrind instructions per episode ((repeat 21 - repeat 1) / 20)"
PERISTALSIS="$rust" bash scripts/bench-instructions.sh | sed -n 's/^instructions per episode: /  Rust (peristalsis simulate): /p'
ir() {
  valgrind --tool=callgrind --callgrind-out-file="$dir/cg.$2" "$1" --repeat "$2" >/dev/null 2>"$dir/cg.log" \
    || { cat "$dir/cg.log" >&2; exit 1; }
  sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$dir/cg.$2"
}
for variant in $VARIANTS; do
  [ "$variant" = native ] && continue
  one=$(ir "$out/cref-$variant" 1)
  many=$(ir "$out/cref-$variant" 21)
  awk -v one="$one" -v many="$many" -v name="cref-$variant" 'BEGIN {
    per = (many - one) / 20; printf "  C (%s): %.0f (%.3f M)\n", name, per, per / 1e6 }'
done
