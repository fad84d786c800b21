#!/bin/bash
# The final step of a sweep: merges the array tasks' case results into
# $OUT/results.csv and the operability plots (submitted by submit.sh to run
# after every task of sweep.sbatch succeeded).
#
#SBATCH --job-name=cranetwin-sweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=512M
#SBATCH --time=00:30:00
#SBATCH --output=cranetwin-sweep-merge-%j.log
set -euo pipefail
OUT=${OUT:-results/lift_operability}
CRANETWIN=${CRANETWIN:-cranetwin}
exec "$CRANETWIN" sweep merge "$OUT"
