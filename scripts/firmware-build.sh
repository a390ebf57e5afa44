#!/usr/bin/env bash
# firmware-build.sh - build the controller firmware (hil/firmware) for Cortex-M.
#
# Two builds per target: fw-greedy (inference only: the greedy windows of an exported table,
# compiled in) and fw-learn (the fixed-point learner with its RNG). Debian's toolchain is used
# (scripts/firmware-setup.sh installs it): /usr/bin/cargo, RUSTC=/usr/bin/rustc, RUSTC_BOOTSTRAP=1,
# build-std=core (hil/firmware/.cargo/config.toml). Output: target/embedded/<target>/release/fw-*.
#
#   usage: bash scripts/firmware-build.sh [--table FILE|DIR] [TARGET...]
#     --table    q_table.json / q_table.rs / results dir of `peristalsis train` for fw-greedy
#                (default: hil/firmware/table/q_table.rs, the project's reference table)
#     TARGET     thumbv7m-none-eabi (default), thumbv6m-none-eabi, thumbv7em-none-eabihf, or "all"
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
targets=()
while (($#)); do
  case "$1" in
    --table) export PERISTALSIS_Q_TABLE; PERISTALSIS_Q_TABLE=$(realpath "${2:?--table needs a file}"); shift 2 ;;
    all) targets+=(thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf); shift ;;
    -h|--help) sed -n 2,13p "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=(thumbv7m-none-eabi)
if [ ! -x /usr/bin/cargo ] || [ ! -x /usr/bin/rustc ] || ! command -v ld.lld-16 >/dev/null; then
  echo "firmware-build: Debian's cargo/rustc or ld.lld-16 missing: run 'bash scripts/firmware-setup.sh' first" >&2
  exit 1
fi
export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target/embedded}
cd "$ROOT/hil/firmware"
for t in "${targets[@]}"; do
  /usr/bin/cargo build --quiet --release --target "$t" --bin fw-greedy
  /usr/bin/cargo build --quiet --release --target "$t" --bin fw-learn --features learn
  for b in fw-greedy fw-learn; do
    elf=$CARGO_TARGET_DIR/$t/release/$b
    echo "firmware-build: $elf ($(llvm-size-16 "$elf" | awk 'NR==2{print "text " $1 ", data " $2 ", bss " $3}'))"
  done
done
