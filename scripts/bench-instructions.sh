#!/usr/bin/env bash
# bench-instructions.sh - instructions the plant spends per default episode, counted by callgrind.
#
# Runs `peristalsis simulate --repeat 21` and `--repeat 1` under valgrind --tool=callgrind and
# prints (Ir(21) - Ir(1)) / 20: the cost of one episode (default scene, human window unless POLICY
# says otherwise), without process start-up, scene set-up or the static start. Instruction counts,
# not time: the figure does not depend on what else the machine is doing.
#   usage: [PERISTALSIS=path/to/peristalsis] [POLICY=human] bash scripts/bench-instructions.sh
#          [scene options of peristalsis, e.g. --set substeps=4]
# Without PERISTALSIS it builds and uses this checkout's target/release/peristalsis.
# Needs valgrind (Debian package `valgrind`).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "bench-instructions: valgrind not found (apt-get install valgrind)" >&2; exit 1; }
POLICY=${POLICY:-human}
if [ -z "${PERISTALSIS:-}" ]; then
  cargo build -q --release -p hil --bin peristalsis
  PERISTALSIS=target/release/peristalsis
fi
[ -x "$PERISTALSIS" ] || { echo "bench-instructions: $PERISTALSIS is not an executable" >&2; exit 1; }

dir=$(mktemp -d /tmp/peristalsis-bench-instructions.XXXXXX)
trap 'rm -rf "$dir"' EXIT

# Total instructions (Ir) of one run of `simulate --repeat $1`.
instructions() {
  valgrind --tool=callgrind --callgrind-out-file="$dir/out.$1" \
    "$PERISTALSIS" simulate --policy "$POLICY" --repeat "$1" --json "${@:2}" >"$dir/json.$1" 2>"$dir/log.$1" || {
    cat "$dir/log.$1" >&2
    exit 1
  }
  local ir
  ir=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$dir/out.$1")
  [ -n "$ir" ] || { echo "bench-instructions: no summary line in callgrind's output" >&2; exit 1; }
  echo "$ir"
}

one=$(instructions 1 "$@")
many=$(instructions 21 "$@")
awk -v one="$one" -v many="$many" -v bin="$PERISTALSIS" -v policy="$POLICY" 'BEGIN {
  per = (many - one) / 20
  printf "%s, policy %s: %d instructions (repeat 1), %d (repeat 21)\n", bin, policy, one, many
  printf "instructions per episode: %.0f (%.3f M)\n", per, per / 1e6
}'
