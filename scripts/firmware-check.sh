#!/usr/bin/env bash
# firmware-check.sh - the CI check of the controller firmware: set up (idempotent), build fw-greedy
# and fw-learn for the three Cortex-M targets, and run in QEMU on each a few greedy episodes and
# one short learning run, each checked bit for bit against SIL (`peristalsis pil` exits non-zero
# otherwise). Prints the cost table (instructions per step, flash, RAM) as markdown rows. Also builds
# and size-checks the real-board firmware (scripts/firmware-board.sh: STM32F411, RTT; not flashed).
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
bash scripts/firmware-board.sh
cargo build --release --quiet -p hil
PER="$ROOT/target/release/peristalsis"
OUT="$ROOT/target/embedded/check"
mkdir -p "$OUT"
fail=0
for t in $TARGETS; do
  for run in "greedy --episodes 3" "learn --episodes 2 --seed 3"; do
    mode=${run%% *}
    # shellcheck disable=SC2086
    if "$PER" pil --target "$t" --mode $run --json > "$OUT/$t-$mode.json"; then
      echo "firmware-check: ok   $t $mode"
    else
      echo "firmware-check: FAIL $t $mode"; fail=$((fail + 1))
    fi
  done
done
python3 - "$OUT" $TARGETS <<'PY'
import json, sys
out, targets = sys.argv[1], sys.argv[2:]
print("| target | greedy step (mean / max) | learning step (mean / max) | fw-greedy flash / RAM | fw-learn flash / RAM | round trip |")
print("| --- | --- | --- | --- | --- | --- |")
for t in targets:
    try:
        g = json.load(open(f"{out}/{t}-greedy.json")); l = json.load(open(f"{out}/{t}-learn.json"))
    except Exception as e:
        print(f"| {t} | {e} | | | | |"); continue
    gc, lc = g["cost"], l["cost"]
    print(f"| {t} | {gc['greedy_instructions_mean']:.1f} / {gc['greedy_instructions_max']} "
          f"| {lc['learn_instructions_mean']:.1f} / {lc['learn_instructions_max']} "
          f"| {gc['flash_bytes']} / {gc['ram_bytes']} B | {lc['flash_bytes']} / {lc['ram_bytes']} B "
          f"| {g['round_trip_us_per_step']:.0f} us/step |")
PY
echo "firmware-check: $((${#TARGETS} > 0 ? $(echo $TARGETS | wc -w) * 2 - fail : 0)) passed, $fail failed"
[ "$fail" -eq 0 ]
