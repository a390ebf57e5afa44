#!/usr/bin/env bash
# firmware-panics.sh - the QEMU firmware has no panic path: fails if any function of a built fw-* ELF
# calls into `core::panicking` (a division by zero, an unwrap, an index, a float-to-fixed conversion
# that checks NaN by panicking, defmt-semihosting's re-entrance check), naming each (disassembled);
# the one exception is defmt's dead fallback below. The firmware's own defmt logger (hil/firmware/src/log.rs) drops a nested frame
# instead of panicking. The real-board build (feature rtt) is not checked here: its own code has no
# panic (a failed self-test halts on `udf`), but rtt-target links two (an unwrap in `rtt_init!`, its
# defmt logger's re-entrance check), which on a board go to panic-probe and halt.
#   usage: bash scripts/firmware-panics.sh [TARGET...]   (after scripts/firmware-build.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TARGETS=${*:-thumbv7m-none-eabi thumbv6m-none-eabi thumbv7em-none-eabihf}
OBJDUMP=$(command -v llvm-objdump || ls /usr/bin/llvm-objdump-* 2>/dev/null | head -1 || true)
if [ -z "$OBJDUMP" ]; then
  echo "firmware-panics: llvm-objdump not found (Debian: apt-get install llvm)" >&2
  exit 1
fi
NM=${OBJDUMP/objdump/nm}
fail=0
for t in $TARGETS; do
  for fw in fw-greedy fw-learn fw-greedy-local fw-learn-local; do
    elf="$ROOT/target/embedded/$t/release/$fw"
    if [ ! -f "$elf" ]; then
      echo "firmware-panics: $elf not built (bash scripts/firmware-build.sh)" >&2
      exit 1
    fi
    dis=$("$OBJDUMP" -d --demangle "$elf")
    # Each function that calls into core::panicking, by name (core::panicking's own calls aside).
    callers=$(awk '
      /^[0-9a-f]+ <.*>:$/ { f = $0; sub(/^[0-9a-f]+ </, "", f); sub(/>:$/, "", f) }
      /(bl|b\.w|b)[ \t].*<core::panicking::/ && f !~ /^core::panicking::/ { print f }' <<<"$dis" | sort -u)
    # defmt's fallback `__defmt_default_panic` (a `panic!()`) is kept by Debian's ld.lld-16 for the
    # PROVIDE(_defmt_panic = ...) in defmt.x even when nothing calls it (rustup's rust-lld drops it):
    # dead code, allowed only while no instruction branches to it or to `_defmt_panic`.
    dead=""
    if ! grep -qE '(bl|b\.w|b)[[:space:]].*<(__defmt_default_panic|_defmt_panic)>' <<<"$dis"; then
      dead="__defmt_default_panic"
    fi
    live=$(grep -vxF "${dead:-\0}" <<<"$callers" | grep -v '^$' || true)
    symbols=$("$NM" -C "$elf" | grep -c 'core::panicking' || true)
    if [ -n "$live" ]; then
      echo "firmware-panics: FAIL $t $fw: $symbols core::panicking symbols; called from:"
      printf '%s\n' "$live" | sed 's/^/    /'
      fail=$((fail + 1))
    elif [ "$symbols" -ne 0 ]; then
      echo "firmware-panics: ok   $t $fw ($symbols core::panicking symbols, reached only from dead $dead)"
    else
      echo "firmware-panics: ok   $t $fw (no core::panicking symbol)"
    fi
  done
done
exit $((fail > 0))
