#!/bin/bash
# Submits the sweep's job array and its merge, the merge held until every
# array task has succeeded. Run from the repository (or the container's
# /opt/cranetwin) on a login node; SWEEP, OUT and CRANETWIN pass through.
#   deploy/slurm/submit.sh
set -euo pipefail
here=$(dirname "$0")
array=$(sbatch --parsable --export=ALL "$here/sweep.sbatch")
sbatch --dependency="afterok:${array%%;*}" --export=ALL "$here/merge.sbatch"
