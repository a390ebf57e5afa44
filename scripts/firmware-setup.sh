#!/usr/bin/env bash
# firmware-setup.sh - everything `peristalsis pil` needs beyond the host Rust toolchain:
# Debian's Rust + core sources, ld.lld-16, llvm-16, qemu-system-arm (scripts/setup-embedded.sh),
# a C compiler, and the QEMU instruction-count plugin built from scripts/qemu-plugin/insncount.c
# into target/embedded/qemu-plugins/insncount.so (where `peristalsis pil` looks for it), and its
# profiling variant insnprofile.so (scripts/firmware-profile.sh).
# Idempotent. Then build the firmware with scripts/firmware-build.sh.
#   usage: bash scripts/firmware-setup.sh [--defmt-print]   (--defmt-print: also
#          `cargo install defmt-print` to decode the firmware's log; a few minutes to build)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
bash "$ROOT/scripts/setup-embedded.sh"
if ! command -v gcc >/dev/null || ! command -v mkfifo >/dev/null; then
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends gcc libc6-dev coreutils
fi
# insncount.so: the counter `peristalsis pil` uses; insnprofile.so: the same counts and a
# per-address profile of the step windows (scripts/firmware-profile.sh).
for name in insncount insnprofile; do
  src=$ROOT/scripts/qemu-plugin/$name.c
  out=$ROOT/target/embedded/qemu-plugins/$name.so
  mkdir -p "$(dirname "$out")"
  if [ ! -f "$out" ] || [ "$src" -nt "$out" ] || [ "$ROOT/scripts/qemu-plugin/plugin.h" -nt "$out" ]; then
    gcc -O2 -shared -fPIC -Wall -Wextra -o "$out" "$src"
  fi
  echo "firmware-setup: plugin $out"
done
if [ "${1:-}" = --defmt-print ] && ! command -v defmt-print >/dev/null; then
  cargo install defmt-print --locked
fi
command -v defmt-print >/dev/null && echo "firmware-setup: $(defmt-print --version)" \
  || echo "firmware-setup: defmt-print not installed (optional: bash scripts/firmware-setup.sh --defmt-print)"
