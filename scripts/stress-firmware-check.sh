#!/usr/bin/env bash
# stress-firmware-check.sh - the PIL link must not depend on timing: run scripts/firmware-check.sh
# RUNS times (default 30) while two `cargo build --release` of the workspace (from clean target
# directories) and two busy loops load the 2 cores. Prints one line per run and the failure count;
# exits non-zero if any run failed. Not part of CI (it takes about an hour).
#   usage: bash scripts/stress-firmware-check.sh [RUNS]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
RUNS=${1:-30}
SCRATCH=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -- -"$p" 2>/dev/null || kill "$p" 2>/dev/null || true; done; rm -rf "$SCRATCH"; }
trap cleanup EXIT
load_build() { # one clean release build after another, in its own target directory
  while true; do rm -rf "$SCRATCH/t$1"; CARGO_TARGET_DIR="$SCRATCH/t$1" cargo build --release --workspace --quiet >/dev/null 2>&1 || true; done
}
cd "$ROOT"
bash scripts/firmware-check.sh >/dev/null # builds once before the load starts
for i in 1 2; do setsid bash -c "$(declare -f load_build); SCRATCH=$SCRATCH load_build $i" & pids+=($!); done
for _ in 1 2; do setsid bash -c 'while :; do :; done' & pids+=($!); done
fail=0
for run in $(seq 1 "$RUNS"); do
  if out=$(bash scripts/firmware-check.sh 2>&1); then
    echo "stress: run $run ok (load $(cut -d' ' -f1 /proc/loadavg))"
  else
    fail=$((fail + 1)); echo "stress: run $run FAILED"; echo "$out" | tail -5
  fi
done
echo "stress: $fail of $RUNS runs failed"
[ "$fail" -eq 0 ]
