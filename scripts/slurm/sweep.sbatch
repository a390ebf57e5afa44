#!/usr/bin/env bash
# Example Slurm array job for `peristalsis sweep`: edit the #SBATCH lines and the settings below
# (or set them in the environment when submitting; sbatch passes it on). Submit, then merge once
# every task has ended:
#
#   jid=$(sbatch --parsable scripts/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch
#
# Array task I of N runs the cells whose index % N == I, each cell on one of its CPUs; the tasks
# share nothing but the sweep directory, which must be on a file system every node sees. A task that
# is killed (time limit, preemption, node failure) loses only the cells it was training: submit the
# array again and the finished cells are skipped. The array must count up by one (0-N or 1-N,
# `%K` to throttle is fine); its size is the number of shards.
#SBATCH --job-name=peristalsis-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

PERISTALSIS=${PERISTALSIS:-peristalsis}     # the binary (target/release/peristalsis after a build)
GRID=${GRID:-scripts/slurm/sweep.toml}      # the grid file (scene keys x values, learner settings)
OUT=${OUT:-sweep-results}                   # the sweep directory
SWEEP_ARGS=${SWEEP_ARGS:---seeds 10}        # seeds and any learner flags, e.g. --episodes 5000

if [[ -z ${SLURM_ARRAY_TASK_ID:-} ]]; then
    echo "sweep.sbatch: submit it as an array job: sbatch scripts/slurm/sweep.sbatch" >&2
    exit 2
fi
shard=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN))/$SLURM_ARRAY_TASK_COUNT
echo "peristalsis sweep: task $SLURM_ARRAY_JOB_ID.$SLURM_ARRAY_TASK_ID on $(hostname), shard $shard"
# shellcheck disable=SC2086 # SWEEP_ARGS is a list of flags
exec "$PERISTALSIS" sweep "$GRID" --out "$OUT" $SWEEP_ARGS \
    --shard "$shard" --threads "${SLURM_CPUS_PER_TASK:-1}"
