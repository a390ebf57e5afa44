#!/usr/bin/env bash
# bench-tubes.sh - the closed loop's cost against tube length and bolus count, in instructions
# (callgrind): `peristalsis simulate` of a tube of R rings (the paper's ring spacing: length 0.4 R,
# 24 particles a ring), B boluses of the paper's size spread evenly, `sensing = "peaks"` and the
# human window around every firing neuron (the local human rule). Prints per (R, B) the
# instructions of one 400-step episode without start-up (Ir(400 steps) - Ir(1 step), scaled to 400),
# per control step, and per particle of the tube and per bolus per step.
#   usage: bash scripts/bench-tubes.sh [TUBES="20,1 20,3 100,1 100,3 1024,1 1024,3"]
# Needs valgrind (Debian package `valgrind`).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "bench-tubes: valgrind not found (apt-get install valgrind)" >&2; exit 1; }
TUBES=${TUBES:-"20,1 20,3 100,1 100,3 1024,1 1024,3"}
cargo build -q --release -p hil --bin peristalsis
bin=$PWD/target/release/peristalsis
dir=$(mktemp -d /tmp/peristalsis-bench-tubes.XXXXXX)
trap 'rm -rf "$dir"' EXIT

scene() { # rings boluses -> scene file
  python3 - "$1" "$2" >"$dir/scene.toml" <<'PY'
import sys
rings, boluses = int(sys.argv[1]), int(sys.argv[2])
length = 0.4 * rings
print(f"rings = {rings}\nlength = {length!r}\nsensing = \"peaks\"")
for i in range(boluses):
    # Each bolus at rest in the middle of its share of the tube (3 on 20 rings: 2.67 apart).
    print(f"\n[[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = {(i + 0.5) * length / boluses!r}")
PY
}

instructions() { # steps -> Ir of one simulate run of $dir/scene.toml
  valgrind --tool=callgrind --callgrind-out-file="$dir/out" \
    "$bin" simulate --scene "$dir/scene.toml" --set "steps=$1" --json >"$dir/json" 2>"$dir/log" || {
    cat "$dir/log" >&2
    exit 1
  }
  sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$dir/out"
}

echo "| rings | boluses | particles | instructions per episode (400 steps) | per control step | per particle-step | per bolus-step | final_dz (mean) | most neurons firing at once |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for tube in $TUBES; do
  rings=${tube%,*} boluses=${tube#*,}
  scene "$rings" "$boluses"
  one=$(instructions 1)
  full=$(instructions 400)
  read -r dz firing < <(python3 -c "import json; d=json.load(open('$dir/json')); print(d['final_dz'], d['max_firing'])")
  python3 - "$rings" "$boluses" "$one" "$full" "$dz" "$firing" <<'PY'
import sys
rings, boluses, one, full = (int(x) for x in sys.argv[1:5])
dz, firing = float(sys.argv[5]), sys.argv[6]
episode = (full - one) * 400 / 399
particles = rings * 24
print(f"| {rings} | {boluses} | {particles} | {episode/1e6:.3f} M | {episode/400:,.0f} | {episode/400/particles:.1f} | {episode/400/boluses:,.0f} | {dz:.3f} | {firing} |")
PY
done
