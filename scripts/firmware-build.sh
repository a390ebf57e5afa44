#!/usr/bin/env bash
# firmware-build.sh - build the controller firmware (hil/firmware) for Cortex-M.
#
# Four builds per target: fw-greedy (inference only: the greedy windows of an exported central table,
# compiled in), fw-learn (the fixed-point learner with its RNG), and their local twins, a node in
# every ring: fw-greedy-local (the greedy muscles of an exported node table) and fw-learn-local (the
# node learner); the local builds run tubes of up to $PERISTALSIS_RINGS rings (default 128), and every
# build's bus words are that wide, rounded up to 32 rings (PERISTALSIS_BUS_RINGS; the host's are 1024). Output:
# target/embedded/<target>/release/fw-*. Toolchain (FIRMWARE_TOOLCHAIN=auto|rustup|debian):
#   rustup  rustup's cargo/rustc with the target's prebuilt `core` (`rustup target add TARGET`,
#           tried here when missing) and rustc's own rust-lld: the usual embedded Rust path.
#   debian  Debian's /usr/bin/cargo + /usr/bin/rustc, RUSTC_BOOTSTRAP=1, build-std=core, ld.lld-16
#           (hil/firmware/.cargo/debian.toml; scripts/firmware-setup.sh installs it): works offline.
#   auto    (default) rustup when it has, or can add, every target asked for; else debian.
#
#   usage: bash scripts/firmware-build.sh [--table FILE|DIR] [--features F] [--run] [TARGET...]
#     --run      then `cargo run` each build: QEMU, no host link, so the firmware's self-test
#                (exit status 0 = passed; docs/firmware.md)
#     --table    q_table.json / q_table.rs / results dir of `peristalsis train`: a central table for
#                fw-greedy, a local one for fw-greedy-local (repeatable; defaults: the project's
#                reference tables hil/firmware/table/q_table.rs and table/local/q_table.rs)
#     --features extra cargo features for both builds, e.g. board-stm32f4 (give it its own
#                CARGO_TARGET_DIR: the ELF paths are the same; scripts/firmware-board.sh does); not with --run
#     TARGET     thumbv7m-none-eabi (default), thumbv6m-none-eabi, thumbv7em-none-eabihf, or "all"
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
targets=()
run=0
extra=""
while (($#)); do
  case "$1" in
    --table)
      table=$(realpath "${2:?--table needs a file}"); shift 2
      rs=$table; [ -d "$rs" ] && rs=$rs/q_table.rs; rs=${rs%.json}; rs=${rs%.rs}.rs
      if grep -qs 'pub const fn nodes()' "$rs"; then
        export PERISTALSIS_NODE_TABLE=$table
      else
        export PERISTALSIS_Q_TABLE=$table
      fi ;;
    --run) run=1; shift ;;
    --features) extra="${2:?--features needs a list}"; shift 2 ;;
    all) targets+=(thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf); shift ;;
    -h|--help) sed -n 2,22p "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=(thumbv7m-none-eabi)
if ((run)) && [ -n "$extra" ]; then
  echo "firmware-build: --run runs QEMU, so not with --features $extra (a board image does not start there)" >&2; exit 1
fi

# The rustup toolchain, if it has every target in "$@" (adding the missing ones).
rustup_ready() {
  command -v rustup >/dev/null || return 1
  local installed t
  installed=$(rustup target list --installed 2>/dev/null) || return 1
  for t in "$@"; do
    grep -qx "$t" <<<"$installed" && continue
    echo "firmware-build: rustup target add $t" >&2
    timeout 120 rustup target add "$t" >&2 || return 1
  done
}
debian_ready() {
  [ -x /usr/bin/cargo ] && [ -x /usr/bin/rustc ] && command -v ld.lld-16 >/dev/null \
    && [ -f /usr/lib/rustlib/src/rust/library/core/src/lib.rs ]
}
toolchain=${FIRMWARE_TOOLCHAIN:-auto}
if [ "$toolchain" = auto ]; then
  if rustup_ready "${targets[@]}"; then toolchain=rustup; else toolchain=debian; fi
fi
case "$toolchain" in
  rustup)
    rustup_ready "${targets[@]}" || { echo "firmware-build: FIRMWARE_TOOLCHAIN=rustup, but rustup cannot add ${targets[*]}" >&2; exit 1; }
    CARGO=$(rustup which cargo); RUSTC=$(rustup which rustc); export RUSTC; unset RUSTC_BOOTSTRAP
    cargo_args=() ;;
  debian)
    debian_ready || { echo "firmware-build: Debian's cargo/rustc, rust-web-src or ld.lld-16 missing: run 'bash scripts/firmware-setup.sh' first" >&2; exit 1; }
    CARGO=/usr/bin/cargo; export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
    cargo_args=(--config .cargo/debian.toml) ;;
  *) echo "firmware-build: FIRMWARE_TOOLCHAIN=$toolchain: expected auto, rustup or debian" >&2; exit 1 ;;
esac
echo "firmware-build: toolchain $toolchain ($("$RUSTC" --version))"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target/embedded}
# The controller's bus words, frame buffers and messages are sized for PERISTALSIS_BUS_RINGS rings
# (controller/src/bus.rs; the host's default is 1024): every build here, central ones too, takes the
# local builds' capacity PERISTALSIS_RINGS (default 128, as build.rs) rounded up to whole 32-ring words.
rings=${PERISTALSIS_RINGS:-128}
[[ $rings =~ ^[0-9]+$ ]] || { echo "firmware-build: PERISTALSIS_RINGS=$rings: a ring count, 5 ..= 1024" >&2; exit 1; }
export PERISTALSIS_BUS_RINGS=$(( (10#$rings + 31) / 32 * 32 ))
echo "firmware-build: bus words of $PERISTALSIS_BUS_RINGS rings (PERISTALSIS_RINGS=$rings)"
# The firmware's profile is its own (hil/firmware/Cargo.toml: symbols for the markers), whatever
# a caller set for the host's (CI turns the host's debug info off).
unset CARGO_PROFILE_RELEASE_DEBUG
cd "$ROOT/hil/firmware"
for t in "${targets[@]}"; do
  greedy_features=(); [ -n "$extra" ] && greedy_features=(--features "$extra")
  "$CARGO" "${cargo_args[@]}" build --quiet --release --target "$t" --bin fw-greedy --bin fw-greedy-local "${greedy_features[@]}"
  "$CARGO" "${cargo_args[@]}" build --quiet --release --target "$t" --bin fw-learn --bin fw-learn-local --features "learn${extra:+,$extra}"
  for b in fw-greedy fw-learn fw-greedy-local fw-learn-local; do
    elf=$CARGO_TARGET_DIR/$t/release/$b
    echo "firmware-build: $elf ($(llvm-size-16 "$elf" | awk 'NR==2{print "text " $1 ", data " $2 ", bss " $3}'))"
  done
  if ((run)); then
    for b in fw-greedy fw-learn fw-greedy-local fw-learn-local; do
      features=(); [[ $b == fw-learn* ]] && features=(--features learn)
      # The runner (.cargo/config.toml) is QEMU; stdout is the binary defmt log, not kept here.
      if timeout 60 "$CARGO" "${cargo_args[@]}" run --quiet --release --target "$t" --bin "$b" "${features[@]}" \
           >/dev/null 2>&1; then
        echo "firmware-build: self-test ok   $t $b (cargo run)"
      else
        echo "firmware-build: self-test FAIL $t $b (cargo run; exit status $?)" >&2; exit 1
      fi
    done
  fi
done
