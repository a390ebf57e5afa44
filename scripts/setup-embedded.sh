#!/usr/bin/env bash
# setup-embedded.sh - install what this project needs to build its `controller` crate for bare-metal
# Cortex-M (thumbv6m / thumbv7m / thumbv7em) on Debian 12 (bookworm), and to run firmware in QEMU.
#
# Debian's Rust (rustc-web/cargo-web, 1.9x) has no prebuilt `core` for thumb targets, so we build it
# from source with -Zbuild-std=core; rust-web-src provides that source. No rustup target or nightly
# is needed (RUSTC_BOOTSTRAP=1 unlocks -Z on the stable Debian compiler, see check-no-std.sh).
#
# Idempotent: apt runs only when a package is missing; running it again is a no-op check.
#   usage: bash scripts/setup-embedded.sh        (as root, or with sudo available)
set -euo pipefail
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
PKGS=(rustc-web cargo-web rust-web-src lld-16 llvm-16 qemu-system-arm)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup-embedded: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup-embedded: all packages present (${PKGS[*]})"
fi

# Sanity checks: the Debian toolchain, core sources for build-std, the linker, the emulator.
/usr/bin/rustc --version
/usr/bin/cargo --version
test -f /usr/lib/rustlib/src/rust/library/core/src/lib.rs \
  || { echo "setup-embedded: rust-web-src installed but core sources missing" >&2; exit 1; }
ld.lld-16 --version | head -1
llvm-size-16 --version | head -2 | tail -1
qemu-system-arm --version | head -1
if [ "$(command -v cargo)" != /usr/bin/cargo ]; then
  echo "setup-embedded: NOTE 'cargo' in PATH is $(command -v cargo || echo none), not Debian's;" \
       "embedded builds must use /usr/bin/cargo with RUSTC=/usr/bin/rustc (scripts/check-no-std.sh does)"
fi
echo "setup-embedded: ok"
