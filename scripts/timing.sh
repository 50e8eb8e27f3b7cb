#!/usr/bin/env bash
# Seconds per trial of LAWER and CE-Tree under the same conditions: trials alternate (LAWER
# trial k, CE-Tree trial k, then k + 1), one at a time, single-threaded, so machine noise and
# background load fall on both alike. docs/results.md's timing table comes from this.
#
#   bash scripts/timing.sh                          # puddle-2d and puddle-3d, 3 trials each
#   TASKS="pendulum" TRIALS=5 bash scripts/timing.sh
#
# Settings follow the reduced protocol of scripts/results.sh (CYCLES, ITERATIONS override).
# Results go to $OUT (default out/timing); `lawer report` writes its tables and figures to
# $OUT/report, and the tables (report.md, summary.csv) are copied to docs/timing/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
OUT=${OUT:-out/timing}
TASKS=${TASKS:-"puddle-2d puddle-3d"}
TRIALS=${TRIALS:-3}
export RAYON_NUM_THREADS=1

settings() {
  case $1 in
    pendulum | pendulum-c2-0.025) echo "--cycles ${CYCLES:-10} --iterations ${ITERATIONS:-50}" ;;
    acrobot) echo "--cycles ${CYCLES:-8} --iterations ${ITERATIONS:-100}" ;;
    puddle-2d | puddle-3d) echo "--cycles ${CYCLES:-5} --iterations ${ITERATIONS:-50}" ;;
    *) echo "unknown task $1" >&2; exit 2 ;;
  esac
}

for k in $(seq 1 "$TRIALS"); do
  for task in $TASKS; do
    for algo in lawer ce-tree; do
      # shellcheck disable=SC2046
      $L experiment "$task" --algo "$algo" --trials "$k" --jobs 1 --out "$OUT" $(settings "$task")
    done
  done
done
$L report "$OUT" --out "$OUT/report"
mkdir -p docs/timing
cp "$OUT/report/report.md" "$OUT/report/summary.csv" docs/timing/
