#!/usr/bin/env bash
# The report of a grid, once its job arrays end (submitted by scripts/slurm/grid.sh with
# --dependency=afterany on them):
#
#   sbatch --dependency=afterany:JOB[:JOB...] scripts/slurm/report.sbatch LAWER DIR
#
# `lawer report --complete` fails, and says which trials are missing and which shard runs
# each of them again, if any planned trial has no result (a failed or killed array task);
# `scripts/slurm/grid.sh --resubmit --out DIR` submits those shards and this job again.
#SBATCH --job-name=lawer-report
#SBATCH --cpus-per-task=1
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: sbatch report.sbatch LAWER DIR [REPORT ARGS...]" >&2; exit 2; }
lawer=$1 dir=$2
shift 2
exec "$lawer" report "$dir" --complete --out "$dir/report" "$@"
