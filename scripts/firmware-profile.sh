#!/usr/bin/env bash
# firmware-profile.sh - where a firmware step's instructions go: one `peristalsis pil` run with the
# profiling plugin (scripts/qemu-plugin/insnprofile.c: the counts of insncount.c plus, per guest
# address, the instructions executed inside the step windows), summed by function with
# llvm-symbolizer-16 (the innermost inlined function of each address), per measured window.
# Build the firmware first (scripts/firmware-build.sh TARGET); PIL arguments after the target.
#   usage: bash scripts/firmware-profile.sh [TARGET] [pil arguments...]
#   e.g.   bash scripts/firmware-profile.sh thumbv6m-none-eabi --mode learn --episodes 2 --seed 3
#          (a local build: --firmware target/embedded/TARGET/release/fw-greedy-local --table ...)
#          TOP=40 (functions shown, default 25); LINES=1 sums by source line instead of function
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
target=${1:-thumbv7m-none-eabi}; (($#)) && shift
(($#)) || set -- --mode greedy --episodes 3
mode=greedy elf=
for ((i = 1; i <= $#; i++)); do
  j=$((i + 1))
  [ "${!i}" = --mode ] && mode=${!j}
  [ "${!i}" = --firmware ] && elf=${!j}
done
elf=${elf:-$ROOT/target/embedded/$target/release/fw-$mode}
[ -f "$elf" ] || { echo "firmware-profile: $elf missing: bash scripts/firmware-build.sh $target" >&2; exit 1; }
bash scripts/firmware-setup.sh >/dev/null
cargo build --release --quiet -p hil
out=$ROOT/target/embedded/profile/$target-$(basename "$elf").txt
mkdir -p "$(dirname "$out")"
PERISTALSIS_QEMU_PLUGIN=$ROOT/target/embedded/qemu-plugins/insnprofile.so INSN_PROFILE=$out \
  "$ROOT/target/release/peristalsis" pil --target "$target" "$@" --json > "${out%.txt}.json"
python3 - "$out" "$elf" "${TOP:-25}" "${LINES:-0}" <<'PY'
import collections, subprocess, sys
path, elf, top, by_line = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1"
rows = [l.split() for l in open(path)]
windows = int(next(r[2] for r in rows if r[:2] == ["#", "windows"]))
counts = {int(a, 16): int(c) for a, c in (r for r in rows if r[0] != "#")}
addrs = sorted(counts)
sym = subprocess.run(["llvm-symbolizer-16", "--obj", elf, "--functions=short", "--demangle"],
                     input="".join(f"{a:#x}\n" for a in addrs), capture_output=True, text=True, check=True).stdout
blocks = [b.splitlines() for b in sym.strip("\n").split("\n\n")]
total = collections.Counter()
for a, b in zip(addrs, blocks):
    key = (b[0] + "  " + b[1].rsplit("/", 1)[-1]) if by_line else b[0]
    total[key] += counts[a]
steps = max(windows - 1, 1)  # window 0 is the empty window
all_ = sum(counts.values())
print(f"firmware-profile: {path}: {windows} windows, {all_ / steps:.1f} instructions a window (the empty one spread over all)")
for key, c in total.most_common(top):
    print(f"{c / steps:8.1f}  {100 * c / all_:5.1f}%  {key}")
PY
