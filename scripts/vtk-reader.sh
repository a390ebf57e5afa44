#!/usr/bin/env bash
# vtk-reader.sh - a Python with VTK's own readers (the `vtk` wheel from PyPI: the library ParaView
# reads .vtu files with) in target/vtk-venv, where hil/tests/viz.rs finds it to open the ParaView
# series of `simulate --vtk` (hil/tests/vtk_reads.py). Kept between runs; a no-op once it imports.
#   usage: bash scripts/vtk-reader.sh         PYTHON=python3.12 to pick the interpreter
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PYTHON=${PYTHON:-python3}
VENV=$ROOT/target/vtk-venv

if "$VENV/bin/python" -c 'import vtkmodules.vtkIOXML' 2>/dev/null; then
  exit 0
fi
# Debian's python3 needs python3-venv for `-m venv` (ensurepip); a pyenv or python.org build has it.
if ! "$PYTHON" -c 'import venv, ensurepip' 2>/dev/null; then
  apt-get update -q && apt-get install -y -q --no-install-recommends python3-venv
fi
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install -q vtk
"$VENV/bin/python" -c 'import vtkmodules.vtkIOXML
from vtkmodules.vtkCommonCore import vtkVersion
print("vtk-reader: VTK", vtkVersion.GetVTKVersion())'
