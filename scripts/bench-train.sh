#!/usr/bin/env bash
# bench-train.sh - instructions per default training episode, and the plant's share of them (callgrind).
#
# Runs hil/benches/train.rs with `--once VARIANT` under valgrind --tool=callgrind: the same 64
# training episodes of the default `train` (default configuration, random starts, the learner pair in
# the loop), spread over the whole epsilon schedule; `setup` (drawing and recording them) is
# subtracted. Variants: episode (what train does), plant_only (the plant replaying the learner's
# words, static start included), plant_only_no_start (without the static start).
#   usage: bash scripts/bench-train.sh
# Needs valgrind (Debian package `valgrind`).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "bench-train: valgrind not found (apt-get install valgrind)" >&2; exit 1; }
bin=$(cargo bench -q -p hil --bench train --no-run --message-format=json 2>/dev/null |
  grep '"kind":\["bench"\]' | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -n 1)
[ -x "$bin" ] || { echo "bench-train: could not build hil/benches/train.rs" >&2; exit 1; }
dir=$(mktemp -d /tmp/peristalsis-bench-train.XXXXXX)
trap 'rm -rf "$dir"' EXIT

instructions() {
  valgrind --tool=callgrind --callgrind-out-file="$dir/out" "$bin" --once "$1" >"$dir/episodes" 2>"$dir/log" || {
    cat "$dir/log" >&2
    exit 1
  }
  sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$dir/out"
}

setup=$(instructions setup)
episodes=$(cat "$dir/episodes")
train=$(instructions episode)
plant=$(instructions plant_only)
plant_no_start=$(instructions plant_only_no_start)
awk -v s="$setup" -v t="$train" -v p="$plant" -v q="$plant_no_start" -v n="$episodes" 'BEGIN {
  printf "instructions per training episode (learner in the loop): %.3f M\n", (t - s) / n / 1e6
  printf "instructions per plant-only episode (static start included): %.3f M (%.1f%% of training)\n", (p - s) / n / 1e6, 100 * (p - s) / (t - s)
  printf "instructions per plant-only episode (no static start): %.3f M (%.1f%% of training)\n", (q - s) / n / 1e6, 100 * (q - s) / (t - s)
}'
