#!/usr/bin/env bash
# install-lammps.sh - install LAMMPS (the `lmp` binary) and its Python module for the plant's
# LAMMPS cross-check (tests/lammps_crosscheck.rs, plant::lammps, scripts/bench-lammps.sh).
#
# Debian 12 (bookworm) packages: `lammps` (lmp + liblammps0) and `python3-lammps`. The Python
# module dlopens `liblammps.so`, but liblammps0 ships only `liblammps.so.0`, so we make a private
# folder holding a `liblammps.so` symlink; the window-policy driver (plant/lammps/driver.py) puts
# that folder on LD_LIBRARY_PATH itself (override it with PERISTALSIS_LAMMPS_LIBDIR). The driver
# runs under Debian's /usr/bin/python3 (override with PERISTALSIS_PYTHON), which sees the module.
#
# Idempotent: apt runs only when a package is missing (apt-get update only then, too).
#   usage: bash scripts/install-lammps.sh        (as root, or with sudo available)
set -euo pipefail
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
PKGS=(lammps python3-lammps)
LIBDIR=${PERISTALSIS_LAMMPS_LIBDIR:-/usr/local/lib/peristalsis-lammps}

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-lammps: installing ${missing[*]}"
  if ! DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"; then
    $SUDO apt-get update -q
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
else
  echo "install-lammps: all packages present (${PKGS[*]})"
fi

# The shared library, as the package lists it.
real=$(dpkg -L liblammps0 2>/dev/null | grep -E '/liblammps\.so\.0$' | head -n1 || true)
if [ -z "$real" ] || [ ! -e "$real" ]; then
  echo "install-lammps: cannot find liblammps.so.0 in package liblammps0" >&2
  exit 1
fi
$SUDO mkdir -p "$LIBDIR"
if [ "$(readlink "$LIBDIR/liblammps.so" 2>/dev/null || true)" != "$real" ]; then
  $SUDO ln -sfn "$real" "$LIBDIR/liblammps.so"
fi
echo "install-lammps: $LIBDIR/liblammps.so -> $real"

# Sanity checks: the styles the exported decks use, and the Python module loading the library.
help=$(lmp -h)
for style in gran/hertz/history spring/self addforce print nve sphere; do
  grep -qw -- "$style" <<<"$help" || { echo "install-lammps: lmp lacks style $style" >&2; exit 1; }
done
# Debian's python3 (a pyenv or venv python3 earlier on PATH does not see dist-packages).
PYTHON=${PERISTALSIS_PYTHON:-/usr/bin/python3}
LD_LIBRARY_PATH="$LIBDIR${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" "$PYTHON" - <<'PY'
from lammps import lammps
lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
print("install-lammps: python3-lammps OK, LAMMPS", lmp.version())
lmp.close()
PY
echo "install-lammps: lmp $(command -v lmp) has gran/hertz/history, spring/self, addforce"
