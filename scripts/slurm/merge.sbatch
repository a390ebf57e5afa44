#!/usr/bin/env bash
# The merge step of scripts/slurm/sweep.sbatch: one CSV (OUT/sweep.csv, a row per cell and seed)
# and a plot (OUT/sweep.svg). Submit it after the array:
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch
# It fails, naming the first, while any cell has no committed result.
#SBATCH --job-name=peristalsis-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=slurm-merge-%j.out
set -euo pipefail

PERISTALSIS=${PERISTALSIS:-peristalsis}
OUT=${OUT:-sweep-results}

exec "$PERISTALSIS" sweep merge "$OUT"
