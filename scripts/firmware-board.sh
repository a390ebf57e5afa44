#!/usr/bin/env bash
# firmware-board.sh - build the real-board firmware (feature board-stm32f4: STM32F411, frames and defmt
# log over RTT, panic-probe; docs/firmware.md "A real board") and check the ELFs, since they cannot be
# flashed here: each must fit the chip (flash <= 512K, RAM <= 128K: memory/stm32f4.x), have its vector
# table and Reset in flash at 0x0800_0000, the RTT control block `_SEGGER_RTT` in RAM, and no semihosting
# call (`bkpt 0xab` faults on a board without a debugger). Builds into target/embedded-stm32f4 (not
# target/embedded: the ELF paths of the QEMU builds are the same). Toolchain: as scripts/firmware-build.sh
# (FIRMWARE_TOOLCHAIN). Called by scripts/firmware-check.sh.
#   usage: bash scripts/firmware-board.sh
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TARGET=thumbv7em-none-eabihf
FLASH_ORIGIN=0x08000000 FLASH_BYTES=$((512 * 1024)) RAM_ORIGIN=0x20000000 RAM_BYTES=$((128 * 1024))
export CARGO_TARGET_DIR=${BOARD_TARGET_DIR:-$ROOT/target/embedded-stm32f4}
bash "$ROOT/scripts/firmware-build.sh" --features board-stm32f4 "$TARGET" >&2
fail=0
for b in fw-greedy fw-learn fw-greedy-local fw-learn-local; do
  elf=$CARGO_TARGET_DIR/$TARGET/release/$b
  read -r text data bss _ < <(llvm-size-16 "$elf" | awk 'NR==2')
  flash=$((text + data)) ram=$((data + bss))
  # Addresses as 8 hex digits: compared as numbers below.
  reset=$(llvm-nm-16 "$elf" | awk '$3 == "Reset" {print $1}')
  rtt=$(llvm-nm-16 "$elf" | awk '$3 == "_SEGGER_RTT" {print $1}')
  vectors=$(llvm-readelf-16 -S "$elf" | awk '{for (i = 1; i < NF; i++) if ($i == ".vector_table") print $(i + 2)}')
  semihosting=$(llvm-objdump-16 -d "$elf" | grep -ci 'bkpt.*0xab' || true)
  problems=()
  ((flash <= FLASH_BYTES)) || problems+=("flash $flash B > $FLASH_BYTES B")
  ((ram <= RAM_BYTES)) || problems+=("static RAM $ram B > $RAM_BYTES B")
  [ -n "$vectors" ] && ((0x$vectors == FLASH_ORIGIN)) || problems+=(".vector_table at 0x${vectors:-?}, not $FLASH_ORIGIN")
  [ -n "$reset" ] && ((0x$reset >= FLASH_ORIGIN && 0x$reset < FLASH_ORIGIN + FLASH_BYTES)) \
    || problems+=("Reset at 0x${reset:-?}, not in flash")
  [ -n "$rtt" ] && ((0x$rtt >= RAM_ORIGIN && 0x$rtt < RAM_ORIGIN + RAM_BYTES)) \
    || problems+=("_SEGGER_RTT at 0x${rtt:-?}, not in RAM")
  ((semihosting == 0)) || problems+=("$semihosting semihosting calls (bkpt 0xab)")
  if ((${#problems[@]} == 0)); then
    echo "firmware-board: ok   stm32f4 $b: flash $flash / $FLASH_BYTES B, static RAM $ram / $RAM_BYTES B, Reset 0x$reset, _SEGGER_RTT 0x$rtt"
  else
    echo "firmware-board: FAIL stm32f4 $b: ${problems[*]}"; fail=$((fail + 1))
  fi
done
[ "$fail" -eq 0 ]
