#!/bin/bash
# An operability sweep as a Slurm job array: 8 array tasks, each running one
# shard of the cases (cranetwin reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN
# and SLURM_ARRAY_TASK_COUNT). Results go to $OUT on a shared file system; a
# requeued or rerun task runs only the cases its shard has not written yet.
# Submit it with the merge as a dependent job: deploy/slurm/submit.sh
#
#SBATCH --job-name=cranetwin-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=cranetwin-sweep-%A_%a.log
set -euo pipefail
SWEEP=${SWEEP:-sweeps/lift_operability.toml}
OUT=${OUT:-results/lift_operability}
CRANETWIN=${CRANETWIN:-cranetwin}
exec "$CRANETWIN" sweep "$SWEEP" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT"
