#!/usr/bin/env bash
# check-no-std.sh - prove the `controller` crate builds bare-metal (no_std, no allocator) for the
# Cortex-M targets the firmware aims at, with and without default features and with `defmt`.
#
# Uses Debian's toolchain (install it with scripts/setup-embedded.sh): /usr/bin/cargo with
# RUSTC=/usr/bin/rustc, RUSTC_BOOTSTRAP=1 and -Zbuild-std=core, because Debian ships no prebuilt
# `core` for thumb targets. Everything is passed on the command line (no .cargo/config.toml at the
# workspace root, which would turn host builds into thumb builds), and the output goes to its own
# target directory so host builds (rustup's cargo) and these never invalidate each other.
#   usage: bash scripts/check-no-std.sh            TARGETS="thumbv6m-none-eabi" to pick targets
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"

CARGO=/usr/bin/cargo
if [ ! -x "$CARGO" ] || [ ! -x /usr/bin/rustc ]; then
  echo "check-no-std: Debian's cargo/rustc missing: run 'bash scripts/setup-embedded.sh' first" >&2
  exit 1
fi
export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target/embedded}
TARGETS=${TARGETS:-thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf}
# Feature sets: the learner (default), greedy lookup only, and each with defmt derives.
FEATURE_SETS=("" "--no-default-features" "--features defmt" "--no-default-features --features defmt")

pass=0; fail=0
for target in $TARGETS; do
  for features in "${FEATURE_SETS[@]}"; do
    label="$target ${features:-(default features)}"
    # shellcheck disable=SC2086  # $features is a list of flags
    if "$CARGO" build --quiet -p controller --lib --release --target "$target" -Zbuild-std=core $features; then
      echo "check-no-std: ok   $label"
      pass=$((pass + 1))
    else
      echo "check-no-std: FAIL $label"
      fail=$((fail + 1))
    fi
  done
done
echo "check-no-std: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
