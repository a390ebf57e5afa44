#!/usr/bin/env bash
# setup-embedded.sh - install what this project needs to build its `controller` crate for bare-metal
# Cortex-M (thumbv6m / thumbv7m / thumbv7em) on Debian 12 (bookworm), and to run firmware in QEMU.
#
# Debian's Rust (rustc-web/cargo-web, 1.9x) has no prebuilt `core` for thumb targets, so we build it
# from source with -Zbuild-std=core; rust-web-src provides that source. No rustup target or nightly
# is needed (RUSTC_BOOTSTRAP=1 unlocks -Z on the stable Debian compiler, see check-no-std.sh).
#
# Two toolchains build the firmware (scripts/firmware-build.sh picks one, FIRMWARE_TOOLCHAIN=auto):
# rustup first, where it is installed: the thumb targets are added here (`rustup target add`,
# prebuilt `core`, rustc's rust-lld); that needs the network, so failing to add them is not an
# error. Debian's Rust above is the offline fallback, always installed (QEMU, ld.lld-16 and
# llvm-size-16 are needed either way). CI uses the Debian path (scripts/firmware-check.sh).
#
# Idempotent: apt runs only when a package is missing; running it again is a no-op check.
#   usage: bash scripts/setup-embedded.sh        (as root, or with sudo available)
#          SKIP_RUSTUP=1 to leave rustup alone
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
       "Debian-path builds use /usr/bin/cargo with RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1" \
       "(in hil/firmware also --config .cargo/debian.toml; scripts/firmware-build.sh does this)"
fi
THUMB_TARGETS=(thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf)
if [ "${SKIP_RUSTUP:-0}" != 1 ] && command -v rustup >/dev/null; then
  installed=$(rustup target list --installed 2>/dev/null || true)
  for t in "${THUMB_TARGETS[@]}"; do
    grep -qx "$t" <<<"$installed" || timeout 120 rustup target add "$t" >/dev/null 2>&1 || true
  done
  installed=$(rustup target list --installed 2>/dev/null || true)
  have=$(grep -c '^thumbv' <<<"$installed" || true)
  if [ "$have" -ge ${#THUMB_TARGETS[@]} ]; then
    echo "setup-embedded: rustup $(rustc --version | cut -d' ' -f2) has the thumb targets: firmware-build.sh (auto) uses rustup"
  else
    echo "setup-embedded: rustup could not add all thumb targets (offline?): firmware-build.sh (auto) uses Debian's toolchain"
  fi
else
  echo "setup-embedded: no rustup: firmware-build.sh uses Debian's toolchain"
fi
echo "setup-embedded: ok"
