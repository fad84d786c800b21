#!/bin/bash
# Submits the sweep's job array and its merge, the merge held until every
# array task has ended (afterany: a failed task must not leave the merge
# waiting for ever; the merge then names the cases still missing, and
# resubmitting the failed tasks by id and merging again completes the table).
# Run from the repository (or the container's /opt/cranetwin) on a login
# node; SWEEP, OUT, CRANETWIN and CRANETWIN_SHARDS pass through.
#   deploy/slurm/submit.sh
set -euo pipefail
here=$(dirname "$0")
array=$(sbatch --parsable --export=ALL "$here/sweep.sbatch")
sbatch --dependency="afterany:${array%%;*}" --export=ALL "$here/merge.sbatch"
