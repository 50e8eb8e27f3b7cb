#!/usr/bin/env bash
# Regenerates docs/results/ (summary.csv, curves.csv, report.md, PNG + SVG figures): trials of
# LAWER (tau 2 / 4 / 8) and the CE baselines on each task, then `lawer report`.
#
# Defaults are the paper's protocol (20 collections, the task's L, 600 Rprop epochs, 10 trials).
# On a small machine shrink it, e.g. (what docs/results.md reports, 2 cores):
#   CYCLES=10 ITERATIONS=50 NET_EPOCHS=100 TASKS=pendulum bash scripts/results.sh
# Results go to $OUT (default out/experiments); finished trials are skipped, so the script
# resumes after a kill, and SHARD=I/N spreads the trials of each task over N machines (then
# copy the folders together and run only the report: REPORT_ONLY=1).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
OUT=${OUT:-out/experiments}
TASKS=${TASKS:-"pendulum pendulum-c2-0.025 acrobot puddle-2d puddle-3d"}
TRIALS=${TRIALS:-10}
BASELINE_TRIALS=${BASELINE_TRIALS:-$TRIALS}
args=(--cycles "${CYCLES:-20}" --jobs "${JOBS:-1}" --out "$OUT")
[ -n "${ITERATIONS:-}" ] && args+=(--iterations "$ITERATIONS")
[ -n "${NET_EPOCHS:-}" ] && args+=(--net-epochs "$NET_EPOCHS")
[ -n "${SHARD:-}" ] && args+=(--shard "$SHARD")
if [ -z "${REPORT_ONLY:-}" ]; then
  for task in $TASKS; do
    algos=lawer,ce-tree
    [ "$task" = acrobot ] && algos=lawer,lawer-tau2,lawer-tau8,ce-tree   # the tau sweep (Fig. 2a)
    $L experiment "$task" --algo "$algos" --trials "$TRIALS" "${args[@]}"
    $L experiment "$task" --algo ce-lwr,ce-net --trials "$BASELINE_TRIALS" "${args[@]}"
  done
fi
$L report "$OUT" --out docs/results
