#!/usr/bin/env bash
# firmware-check.sh - the CI check of the controller firmware: set up (idempotent), build fw-greedy,
# fw-learn and their local twins for the three Cortex-M targets, and run in QEMU on each a few greedy episodes, one
# short learning run and one self-scheduled one (Schedule + Begin frames), each checked bit for bit
# against SIL (`peristalsis pil` exits non-zero otherwise); checks that no controller function
# calls a panic in either firmware (scripts/firmware-panics.sh). Prints the cost table (instructions per
# step and per self-scheduled episode, flash, RAM) as markdown rows; the same for the local builds
# (fw-greedy-local, fw-learn-local: a node in every ring), greedy on 20 and 100 rings. Also builds and size-checks
# the real-board firmware (scripts/firmware-board.sh: STM32F411, RTT; not flashed).
# CI builds with Debian's toolchain (FIRMWARE_TOOLCHAIN=debian: offline, and the toolchain the cost
# table in docs/firmware.md is measured with); FIRMWARE_TOOLCHAIN=rustup or auto to check the other.
#   usage: bash scripts/firmware-check.sh        TARGETS="thumbv7m-none-eabi" to pick targets
set -euo pipefail
export FIRMWARE_TOOLCHAIN=${FIRMWARE_TOOLCHAIN:-debian}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
TARGETS=${TARGETS:-thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf}
bash scripts/firmware-setup.sh >/dev/null
# shellcheck disable=SC2086
bash scripts/firmware-build.sh --run $TARGETS
# The controller links no panic path into either firmware (fails on a call into core::panicking).
# shellcheck disable=SC2086
bash scripts/firmware-panics.sh $TARGETS
bash scripts/firmware-board.sh
cargo build --release --quiet -p hil
PER="$ROOT/target/release/peristalsis"
OUT="$ROOT/target/embedded/check"
mkdir -p "$OUT"
fail=0
for t in $TARGETS; do
  # name:arguments; sched = a self-scheduled run (the firmware computes epsilon with micromath's
  # exp, and alpha 0.1 -> 0.001, itself from one Schedule frame).
  # The local builds (a node in every ring): the reference node table on the paper's tube and on the
  # 100-ring, three-bolus long tube, and local learning.
  for run in "greedy:greedy --episodes 3" "learn:learn --episodes 2 --seed 3" \
             "sched:learn --config segment-sarsa --episodes 3 --seed 7 --schedule on_target_exp --tau 1.5" \
             "greedy-local:greedy --table hil/firmware/table/local/q_table.json --episodes 2" \
             "long-local:greedy --table hil/firmware/table/local/q_table.json --scene plant/scenes/long-tube.toml --episodes 1" \
             "learn-local:learn --config local --episodes 2 --seed 3"; do
    name=${run%%:*}
    # shellcheck disable=SC2086
    if "$PER" pil --target "$t" --mode ${run#*:} --json > "$OUT/$t-$name.json"; then
      echo "firmware-check: ok   $t $name"
    else
      echo "firmware-check: FAIL $t $name"; fail=$((fail + 1))
    fi
  done
done
python3 - "$OUT" $TARGETS <<'PY'
import json, sys
out, targets = sys.argv[1], sys.argv[2:]
print("| target | greedy step (mean / max) | learning step (mean / max) | schedule per episode (mean / max) | fw-greedy flash / RAM | fw-learn flash / RAM | round trip |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for t in targets:
    try:
        g = json.load(open(f"{out}/{t}-greedy.json")); l = json.load(open(f"{out}/{t}-learn.json"))
        s = json.load(open(f"{out}/{t}-sched.json"))
    except Exception as e:
        print(f"| {t} | {e} | | | | | |"); continue
    gc, lc, sc = g["cost"], l["cost"], s["cost"]
    print(f"| {t} | {gc['greedy_instructions_mean']:.1f} / {gc['greedy_instructions_max']} "
          f"| {lc['learn_instructions_mean']:.1f} / {lc['learn_instructions_max']} "
          f"| {sc['schedule_instructions_mean']:.0f} / {sc['schedule_instructions_max']} "
          f"| {gc['flash_bytes']} / {gc['ram_bytes']} B | {lc['flash_bytes']} / {lc['ram_bytes']} B "
          f"| {g['round_trip_us_per_step']:.0f} us/step |")
print()
print("| target | local greedy step, 20 rings (mean / max) | 100 rings, 3 boluses (mean / max; per ring) | local learning step, 20 rings (mean / max) | fw-greedy-local flash / RAM | fw-learn-local flash / RAM |")
print("| --- | --- | --- | --- | --- | --- |")
for t in targets:
    try:
        g = json.load(open(f"{out}/{t}-greedy-local.json")); n = json.load(open(f"{out}/{t}-long-local.json"))
        l = json.load(open(f"{out}/{t}-learn-local.json"))
    except Exception as e:
        print(f"| {t} | {e} | | | | |"); continue
    gc, nc, lc = g["cost"], n["cost"], l["cost"]
    print(f"| {t} | {gc['greedy_instructions_mean']:.0f} / {gc['greedy_instructions_max']} "
          f"| {nc['greedy_instructions_mean']:.0f} / {nc['greedy_instructions_max']}; {nc['greedy_instructions_mean'] / 100:.1f} "
          f"| {lc['learn_instructions_mean']:.0f} / {lc['learn_instructions_max']} "
          f"| {gc['flash_bytes']} / {gc['ram_bytes']} B | {lc['flash_bytes']} / {lc['ram_bytes']} B |")
PY
echo "firmware-check: $((${#TARGETS} > 0 ? $(echo $TARGETS | wc -w) * 6 - fail : 0)) passed, $fail failed"
[ "$fail" -eq 0 ]
