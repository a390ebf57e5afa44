#!/usr/bin/env bash
# bench-lammps.sh - LAMMPS against the plant on the same scene, in the same run.
#
# Exports the default scene with a fixed absolute pattern (rings 8,9 held all episode: one
# `run 400` in LAMMPS, no Python coupling), times `lmp` on it REPEAT times (process wall time and
# LAMMPS's own "Loop time", i.e. the time stepping alone), times the plant on the same scene and
# pattern (`peristalsis simulate --repeat PLANT_REPEAT`), and prints both and the ratios.
#   usage: [REPEAT=5] [PLANT_REPEAT=200] [POLICY=rings:8,9] bash scripts/bench-lammps.sh
#          [scene options of peristalsis, e.g. --set substeps=4]
# Needs LAMMPS (bash scripts/install-lammps.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
REPEAT=${REPEAT:-5}; PLANT_REPEAT=${PLANT_REPEAT:-200}
command -v lmp >/dev/null || { echo "bench-lammps: lmp not found: run scripts/install-lammps.sh" >&2; exit 1; }
export OMPI_MCA_pml=${OMPI_MCA_pml:-ob1}   # skip Open MPI's transport probing (start-up only)

dir=$(mktemp -d /tmp/peristalsis-bench-lammps.XXXXXX)
trap 'rm -rf "$dir"' EXIT
POLICY=${POLICY:-rings:8,9}
cargo build -q --release -p hil --bin peristalsis
peristalsis=target/release/peristalsis

# Export the same scene and pattern (a fixed pattern: one `run`, no coupling).
"$peristalsis" lammps --out "$dir" --policy "$POLICY" "$@" >/dev/null

walls=(); loops=()
for i in $(seq "$REPEAT"); do
  t0=$(date +%s.%N)
  (cd "$dir" && lmp -in in.lammps -log log.lammps -screen none -nocite)
  t1=$(date +%s.%N)
  walls+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.6f", b - a}')")
  loops+=("$(awk '/^Loop time of/ {s += $4} END {print s}' "$dir/log.lammps")")
done
lammps_dz=$(awk '!/^#/ {if (!n++) z0 = $2; z = $2} END {printf "%.15g", z - z0}' "$dir/trajectory.txt")
"$peristalsis" simulate --policy "$POLICY" --repeat 20 "$@" >/dev/null   # warm the caches
plant_json=$("$peristalsis" simulate --policy "$POLICY" --repeat "$PLANT_REPEAT" --json "$@" | tr -d '\n')
plant_ep=$(sed -E 's/.*"episode_seconds": *([^,}]*).*/\1/' <<<"$plant_json")
plant_dz=$(sed -E 's/.*"final_dz": *([^,}]*).*/\1/' <<<"$plant_json")

min() { printf '%s\n' "$@" | sort -g | head -n1; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.1f", a / b}'; }
mean() { printf '%s\n' "$@" | awk '{s += $1} END {printf "%.6f", s / NR}'; }
lw=$(min "${walls[@]}"); ll=$(min "${loops[@]}")
steps=$(grep -o 'run [0-9]*' "$dir/in.lammps" | tail -n1 | cut -d' ' -f2)
echo "scene: default${*:+ with $*}; fixed pattern $POLICY; $steps physics steps per episode; $(grep -c '^set atom' "$dir/start.lammps") atoms"
echo "LAMMPS ($REPEAT runs): process wall min $lw s (mean $(mean "${walls[@]}")), loop time min $ll s (mean $(mean "${loops[@]}")); final_dz $lammps_dz"
echo "plant  ($PLANT_REPEAT episodes): $plant_ep s per episode; final_dz $plant_dz"
echo "ratio LAMMPS/plant: loop time $(ratio "$ll" "$plant_ep")x, process wall $(ratio "$lw" "$plant_ep")x"
