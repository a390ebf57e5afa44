#!/usr/bin/env bash
# firmware-panics.sh - the controller links no panic path into the firmware: disassembles each built
# fw-greedy and fw-learn and fails if any function of the `controller` crate calls into
# `core::panicking` (a division by zero, an unwrap, an index, a float-to-fixed conversion that
# checks NaN by panicking). The support crates' own panic paths (defmt's re-entrance check,
# semihosting's write) are listed, not failed: they are not the controller's arithmetic.
#   usage: bash scripts/firmware-panics.sh [TARGET...]   (after scripts/firmware-build.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TARGETS=${*:-thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf}
OBJDUMP=$(command -v llvm-objdump || ls /usr/bin/llvm-objdump-* 2>/dev/null | head -1 || true)
if [ -z "$OBJDUMP" ]; then
  echo "firmware-panics: llvm-objdump not found (Debian: apt-get install llvm)" >&2
  exit 1
fi
fail=0
for t in $TARGETS; do
  for fw in fw-greedy fw-learn fw-greedy-local fw-learn-local; do
    elf="$ROOT/target/embedded/$t/release/$fw"
    if [ ! -f "$elf" ]; then
      echo "firmware-panics: $elf not built (bash scripts/firmware-build.sh)" >&2
      exit 1
    fi
    # Each function that contains a call to core::panicking, by name.
    callers=$("$OBJDUMP" -d --demangle "$elf" | awk '
      /^[0-9a-f]+ <.*>:$/ { f = $0; sub(/^[0-9a-f]+ </, "", f); sub(/>:$/, "", f) }
      /bl[ \t].*<core::panicking::/ { print f }' | sort -u)
    own=$(printf '%s\n' "$callers" | grep -E '^<*controller::' || true)
    others=$(printf '%s\n' "$callers" | grep -vE '^<*controller::' | grep -v '^$' | tr '\n' ';' || true)
    if [ -n "$own" ]; then
      echo "firmware-panics: FAIL $t $fw: the controller calls a panic from:"; printf '    %s\n' $own
      fail=$((fail + 1))
    else
      echo "firmware-panics: ok   $t $fw (support crates' panic paths: ${others:-none})"
    fi
  done
done
exit $((fail > 0))
