#!/usr/bin/env bash
# python-check.sh - the Python door, as a new user gets it: maturin builds the wheel (abi3, one for
# CPython 3.9+), a fresh venv installs it with only the venv on PATH (no cargo: binaries only), then
# python/tests: the
# Gymnasium env checker, the human window's final_dz, and a seeded random agent's episode replayed
# by `peristalsis simulate --policy windows:FILE`, final_dz equal to 1e-12. Then one episode timed
# in Python and in the CLI.
#   usage: bash scripts/python-check.sh         PYTHON=python3.12 to pick the interpreter
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"

# The extension's Rust is formatted like the workspace (it is outside it, so `cargo fmt --all` skips it).
(cd python && cargo fmt --check)

PYTHON=${PYTHON:-python3}
VENV=$ROOT/target/python-venv

# Debian's python3 needs python3-venv for `-m venv` (ensurepip); a pyenv or python.org build has it.
if ! "$PYTHON" -c 'import venv, ensurepip' 2>/dev/null; then
  apt-get update -q && apt-get install -y -q --no-install-recommends python3-venv
fi
# The wheel, built once by maturin in a build venv (the extension's Rust build is cached in
# target/python between runs; the CLI below is the workspace's own).
BUILD_VENV=$ROOT/target/python-build-venv
WHEELS=$ROOT/target/wheels
[ -x "$BUILD_VENV/bin/maturin" ] || { "$PYTHON" -m venv "$BUILD_VENV" && "$BUILD_VENV/bin/python" -m pip install -q "maturin>=1.7,<2"; }
rm -rf "$WHEELS"
CARGO_TARGET_DIR=$ROOT/target/python "$BUILD_VENV/bin/maturin" build -q --release -m python/Cargo.toml -o "$WHEELS"
WHEEL=$(ls "$WHEELS"/peristalsis_gym-*.whl)
echo "python-check: built $(basename "$WHEEL")"

# A user's install: a fresh venv, the wheel and its dependencies as binaries only, with nothing but
# the venv on PATH (no cargo, no rustc, no compiler: a source build would fail here).
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
env -u CARGO -u RUSTC PATH="$VENV/bin" "$VENV/bin/python" -m pip install -q --upgrade pip
env -u CARGO -u RUSTC PATH="$VENV/bin" "$VENV/bin/python" -m pip install -q --only-binary=:all: "$WHEEL" gymnasium pytest

# The CLI the tests compare with (a no-op after `cargo test --workspace --release`).
cargo build -q --release -p hil --bin peristalsis
export PERISTALSIS_BIN=$ROOT/target/release/peristalsis PERISTALSIS_REQUIRE_TOOLS=1

# From the repository root, so `import peristalsis_gym` is the installed package, not python/'s source.
"$VENV/bin/python" -m pytest -q -p no:cacheprovider python/tests

# One episode of the human window: the Python loop over the extension against the CLI's own loop.
"$VENV/bin/python" - <<'PY'
import json, subprocess, time, os
from peristalsis_gym import HUMAN_WINDOW, OesophagusEnv
env = OesophagusEnv()
runs = 20
env.reset()
clock = time.perf_counter()
for _ in range(runs):
    env.reset()
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(HUMAN_WINDOW)
python_ms = (time.perf_counter() - clock) / runs * 1e3
command = [os.environ["PERISTALSIS_BIN"], "simulate", "--json", "--repeat", str(runs)]
cli = json.loads(subprocess.run(command, check=True, capture_output=True, text=True).stdout)
print(f"python-check: one episode (400 steps): Python env {python_ms:.2f} ms, "
      f"CLI simulate {cli['episode_seconds'] * 1e3:.2f} ms; final_dz {info['distance']!r} vs {cli['final_dz']!r}")
PY
