#!/usr/bin/env bash
# build.sh - builds the C reference plant in three variants into OUT (default target/c-reference):
#   OUT/cref-baseline  -O2, baseline x86-64 (SSE2): what the Rust workspace's default build targets
#   OUT/cref-avx2      -O3 -march=x86-64-v3 (AVX2): the kernels the Rust plant picks at run time here
#   OUT/cref-native    -O3 -march=native: every vector unit of this machine (AVX-512 where there is;
#                      valgrind cannot run that one)
#   OUT/cref-avx2-rest as cref-avx2, and the membrane pass skips the rings exactly at rest, as the Rust
#                      plant does (-DCREF_SKIP_RESTING): the like-for-like yardstick of that skip
# All without fused multiply-add (-ffp-contract=off), without errno from sqrt (-fno-math-errno) and
# without floating-point traps (-fno-trapping-math, what LLVM assumes for Rust), so the selects of the
# contact and contraction loops vectorize; no -ffast-math: the arithmetic is the Rust plant's, operation
# for operation, so every variant agrees with it bit for bit (tests/c_reference.rs).
#   usage: [CC=cc] bash bench/c-reference/build.sh [OUT]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../target/c-reference}"
cc="${CC:-cc}"
command -v "$cc" >/dev/null || { echo "c-reference: no C compiler \`$cc\` (apt-get install gcc, or set CC)" >&2; exit 1; }
mkdir -p "$out"
common=(-std=c99 -Wall -Wextra -Wpedantic -ffp-contract=off -fno-math-errno -fno-trapping-math)
"$cc" "${common[@]}" -O2 -march=x86-64 -o "$out/cref-baseline" "$here/main.c" "$here/plant.c" -lm
"$cc" "${common[@]}" -O3 -march=x86-64-v3 -o "$out/cref-avx2" "$here/main.c" "$here/plant.c" -lm
"$cc" "${common[@]}" -O3 -march=native -o "$out/cref-native" "$here/main.c" "$here/plant.c" -lm
"$cc" "${common[@]}" -O3 -march=x86-64-v3 -DCREF_SKIP_RESTING -o "$out/cref-avx2-rest" "$here/main.c" "$here/plant.c" -lm
