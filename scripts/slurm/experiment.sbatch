#!/usr/bin/env bash
# One shard of a `lawer experiment` grid per task of a Slurm job array.
#
#   sbatch --array=0-$((N-1)) scripts/slurm/experiment.sbatch N LAWER TASK [ARGS...] --out DIR
#
# N is the grid's shard count, given here and not read from the array: an array task
# re-submitted alone (sbatch --array=3 ...) must still run shard 3 of N, not 3 of 1.
# ARGS are `lawer experiment`'s (--algo, --trials, --cycles, ...); DIR is a folder every
# node sees. Threads come from SLURM_CPUS_PER_TASK (one trial per thread at a time; a
# trial's result does not depend on its thread count). Trial files are written whole
# (a temporary file, then a rename), so a killed task leaves no partial result, and one
# run again skips the trials its shard already finished. scripts/slurm/grid.sh submits a
# whole grid with this script and a report job after it.
#SBATCH --job-name=lawer-shard
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -lt 3 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=0-(N-1) experiment.sbatch N LAWER TASK [ARGS...] --out DIR" >&2
  exit 2
fi
shards=$1 lawer=$2
shift 2
threads=${SLURM_CPUS_PER_TASK:-1}
export RAYON_NUM_THREADS=$threads
echo "shard $SLURM_ARRAY_TASK_ID/$shards on $(uname -n | cut -d. -f1), $threads threads: $*"
exec "$lawer" experiment "$@" --shard "$SLURM_ARRAY_TASK_ID/$shards" --jobs "$threads"
