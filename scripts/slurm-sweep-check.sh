#!/usr/bin/env bash
# The sweep on a real Slurm: starts the one-node cluster (scripts/slurm-local.sh), submits the example
# array (scripts/slurm/sweep.sbatch) for a small sweep (4 grid points x 2 seeds, 200 episodes), waits,
# merges with scripts/slurm/merge.sbatch, runs the same sweep without Slurm into another directory, and
# compares the two merged CSVs (every row identical: the table column is relative to the sweep
# directory). Exits non-zero on any difference or failed task.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
ms() { echo $(($(date +%s%N) / 1000000)); }
start=$(ms)

bash scripts/slurm-local.sh
cargo build --release -q -p hil --bin peristalsis
work=$(mktemp -d /tmp/slurm-sweep-check.XXXXXX)
trap 'rm -rf "$work"' EXIT

cat >"$work/grid.toml" <<'GRID'
[grid]
k_s = [60, 150]
f_c = [15, 30]
[learner]
episodes = 200
test_episodes = 8
validation_episodes = 4
GRID
export PERISTALSIS=$repo/target/release/peristalsis GRID=$work/grid.toml OUT=$work/slurm
export SWEEP_ARGS="--seeds 2 --seed 1"

before=$(ms)
# 4 array tasks of 1 CPU on the 2-CPU node: 2 cells each, two tasks at a time.
sbatch --wait --array=0-3 --cpus-per-task=1 --time=00:10:00 --output="$work/task-%A_%a.out" \
    scripts/slurm/sweep.sbatch >"$work/submit.out" || {
    echo "slurm-sweep-check: the array failed" >&2
    cat "$work"/*.out >&2
    exit 1
}
sbatch --wait --output="$work/merge-%j.out" scripts/slurm/merge.sbatch >/dev/null || {
    echo "slurm-sweep-check: the merge job failed" >&2
    cat "$work"/merge-*.out >&2
    exit 1
}
slurm_ms=$(($(ms) - before))
grep -h "ran .* cells" "$work"/task-*.out
tasks=$(grep -l "ran 2 of 8 cells" "$work"/task-*.out | wc -l)
if [[ $tasks -ne 4 ]]; then
    echo "slurm-sweep-check: $tasks of 4 array tasks ran their 2 cells" >&2
    cat "$work"/task-*.out >&2
    exit 1
fi

"$PERISTALSIS" sweep "$GRID" --out "$work/local" $SWEEP_ARGS --threads 2 --quiet --merge

rows=$(($(wc -l <"$work/slurm/sweep.csv") - 1))
if [[ $rows -ne 8 ]]; then
    echo "slurm-sweep-check: the Slurm sweep merged $rows rows, expected 8" >&2
    cat "$work/slurm/sweep.csv" >&2
    exit 1
fi
if ! diff -u "$work/local/sweep.csv" "$work/slurm/sweep.csv"; then
    echo "slurm-sweep-check: merged CSVs differ (above: - without Slurm, + with Slurm)" >&2
    exit 1
fi
total_ms=$(($(ms) - start))
printf 'slurm-sweep-check: %d rows identical with and without Slurm; Slurm array + merge %d.%03d s, total %d.%03d s\n' \
    "$rows" $((slurm_ms / 1000)) $((slurm_ms % 1000)) $((total_ms / 1000)) $((total_ms % 1000))
