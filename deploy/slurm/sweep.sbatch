#!/bin/bash
# An operability sweep as a Slurm job array: 8 array tasks, each running one
# shard of the cases: the task id is the shard, of CRANETWIN_SHARDS (8, as
# the array's 0-7). Results go to $OUT on a shared file system; a requeued or
# rerun task runs only the cases its shard has not written yet, so the
# failed tasks of a sweep are resubmitted by id and merged again:
#   sbatch --array=3,5 deploy/slurm/sweep.sbatch && sbatch deploy/slurm/merge.sbatch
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
# the shards of the whole sweep: keep it equal to the size of --array above
export CRANETWIN_SHARDS=${CRANETWIN_SHARDS:-8}
exec "$CRANETWIN" sweep "$SWEEP" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT"
