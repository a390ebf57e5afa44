#!/usr/bin/env bash
# firmware-local-cost.sh - what the local controller (a node in every ring) costs on target, against the
# tube's length: fw-greedy-local and fw-learn-local in QEMU on the Cortex-M0 and M3, on the paper's
# 20-ring tube, the 100-ring three-bolus long tube (plant/scenes/long-tube.toml) and the same three
# boluses on 1024 rings, every run bit-identical to SIL (pil exits non-zero otherwise). Instructions
# per control step (mean / max) and per ring (mean / rings), flash and RAM (static + stack high water).
# The 20- and 100-ring runs use the default builds (tubes up to 128 rings); the 1024-ring runs builds
# made with PERISTALSIS_RINGS=1024 (target/embedded-1024). fw-learn-local on 1024 rings holds about
# 27 KB: not on the M0's 16 KB (micro:bit), so not run there. A report, not part of CI.
#   usage: bash scripts/firmware-local-cost.sh        (after scripts/firmware-setup.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
export FIRMWARE_TOOLCHAIN=${FIRMWARE_TOOLCHAIN:-debian}
TARGETS="thumbv6m-none-eabi thumbv7m-none-eabi"
# shellcheck disable=SC2086
bash scripts/firmware-build.sh $TARGETS >/dev/null
# shellcheck disable=SC2086
PERISTALSIS_RINGS=1024 CARGO_TARGET_DIR="$ROOT/target/embedded-1024" bash scripts/firmware-build.sh $TARGETS >/dev/null
cargo build --release --quiet -p hil
PER="$ROOT/target/release/peristalsis"
OUT="$ROOT/target/embedded/local-cost"
mkdir -p "$OUT"
TABLE=hil/firmware/table/local/q_table.json
LONG=plant/scenes/long-tube.toml
fail=0
for t in $TARGETS; do
  for rings in 20 100 1024; do
    case $rings in
      20) scene=(); dir=target/embedded ;;
      100) scene=(--scene "$LONG"); dir=target/embedded ;;
      1024) scene=(--scene "$LONG" --set rings=1024 --set length=409.6); dir=target/embedded-1024 ;;
    esac
    for mode in greedy learn; do
      [ "$mode" = learn ] && [ "$rings" = 1024 ] && [ "$t" = thumbv6m-none-eabi ] && continue
      if [ "$mode" = greedy ]; then
        args=(--mode greedy --table "$TABLE" --episodes 1)
      else
        args=(--mode learn --config local --episodes 2 --seed 3)
      fi
      if "$PER" pil --target "$t" --firmware "$dir/$t/release/fw-$mode-local" "${args[@]}" "${scene[@]}" --json \
           > "$OUT/$t-$mode-$rings.json"; then
        echo "firmware-local-cost: ok   $t $mode $rings rings" >&2
      else
        echo "firmware-local-cost: FAIL $t $mode $rings rings" >&2; fail=$((fail + 1))
      fi
    done
  done
done
python3 - "$OUT" $TARGETS <<'PY'
import json, os, sys
out, targets = sys.argv[1], sys.argv[2:]
print("| target | rings | greedy step (mean / max) | per ring | learning step (mean / max) | per ring | fw-greedy-local flash / RAM | fw-learn-local flash / RAM |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for t in targets:
    for rings in (20, 100, 1024):
        row = [t, str(rings)]
        sizes = []
        for mode in ("greedy", "learn"):
            path = f"{out}/{t}-{mode}-{rings}.json"
            if not os.path.exists(path):
                row += ["-", "-"]; sizes.append("-"); continue
            c = json.load(open(path))["cost"]
            m, x = c[f"{mode}_instructions_mean"], c[f"{mode}_instructions_max"]
            row += [f"{m:.0f} / {x}", f"{m / rings:.1f}"]
            sizes.append(f"{c['flash_bytes']} / {c['ram_bytes']} B")
        print("| " + " | ".join(row + sizes) + " |")
PY
echo "firmware-local-cost: $fail failed" >&2
[ "$fail" -eq 0 ]
