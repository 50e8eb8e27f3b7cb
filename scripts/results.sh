#!/usr/bin/env bash
# Regenerates the figures docs/results.md shows (docs/results/*.png): trials of LAWER (the
# paper's kernels, tau 2 / 4 / 8, and kernels chosen from data) and the CE baselines on each
# task, then `lawer report` into $OUT-report/ (summary.csv, curves.csv, report.md, PNG + SVG
# figures; not kept in the repository), and only the figures the page shows are copied.
#
#   bash scripts/results.sh                     # the paper's protocol: 20 collections, the
#                                               # task's L, 600 Rprop epochs, 10 trials of all
#   PROTOCOL=reduced bash scripts/results.sh    # what docs/results.md reports (2 cores, hours)
#
# Results go to $OUT (default out/experiments); finished trials are skipped, so the script
# resumes after a kill, and SHARD=I/N spreads the trials of each task over N machines (then
# copy the folders together and run only the report: REPORT_ONLY=1). TASKS restricts the
# tasks; JOBS runs that many trials at once (timings are comparable with JOBS=1).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
OUT=${OUT:-out/experiments}
TASKS=${TASKS:-"pendulum pendulum-c2-0.025 acrobot puddle-2d puddle-3d"}
PROTOCOL=${PROTOCOL:-paper}
common=(--jobs "${JOBS:-1}")
[ -n "${SHARD:-}" ] && common+=(--shard "$SHARD")

# run TASK CYCLES ITERATIONS NET_EPOCHS ALGOS:TRIALS...
run() {
  local task=$1 cycles=$2 iterations=$3 epochs=$4
  shift 4
  local args=("${common[@]}" --out "${RUN_OUT:-$OUT}" --cycles "$cycles" --net-epochs "$epochs")
  [ "$iterations" != task ] && args+=(--iterations "$iterations")
  [ -n "${RUN_KEEP:-}" ] && args+=(--max-transitions "$RUN_KEEP")
  for spec in "$@"; do
    $L experiment "$task" --algo "${spec%%:*}" --trials "${spec##*:}" "${args[@]}"
  done
}

plan() {
  local task=$1
  if [ "$PROTOCOL" = paper ]; then
    local algos=lawer,lawer-auto,ce-tree,ce-lwr,ce-net
    [ "$task" = pendulum ] && algos=$algos,lawer-tau2,lawer-tau8   # the tau sweep (Fig. 2a)
    run "$task" 20 task 600 "$algos:10"
    return
  fi
  case $task in
    pendulum) run pendulum 10 50 100 lawer,lawer-tau2,lawer-tau8,lawer-auto,ce-tree,ce-lwr,ce-net:10 ;;
    pendulum-c2-0.025) run "$task" 10 50 100 lawer,ce-tree:10 ;;
    acrobot) run acrobot 8 100 100 lawer-auto,lawer,ce-tree,ce-net,ce-lwr:10 ;;   # CE-Tree: 16 min a trial here
    puddle-2d | puddle-3d)
      run "$task" 5 50 100 lawer,lawer-auto,ce-tree,ce-net:10
      # tau with chosen kernels (8 on both worlds, 2.5 and 1.5 on puddle-3d); CE-LWR with 5
      # collections only on puddle-2d (8-26 min a trial here).
      if [ "$task" = puddle-2d ]; then
        run "$task" 5 50 100 lawer-auto-tau8,ce-lwr:10
      else
        run "$task" 5 50 100 lawer-auto-tau8,lawer-auto-tau2.5,lawer-auto-tau1.5:10
      fi
      # CE-LWR on puddle-3d: one collection only (6 min a trial here), beside LAWER with the
      # same settings, in a folder of its own.
      if [ "$task" = puddle-3d ]; then
        RUN_OUT="$OUT-first" run "$task" 1 50 100 ce-lwr,lawer,lawer-auto:10
      fi
      # Does LAWER with chosen kernels keep improving? 10 collections, in a folder of its own.
      RUN_OUT="$OUT-long" run "$task" 10 50 100 lawer-auto:10
      # And with the paper's 20 collections.
      RUN_OUT="$OUT-20" run "$task" 20 50 100 lawer-auto:10
      # Does the history cap (5000 / 3000 transitions) limit it? All 5 collections kept, and
      # one collection's worth.
      RUN_KEEP=10000 RUN_OUT="$OUT-keep" run "$task" 5 50 100 lawer-auto:10
      RUN_KEEP=2000 RUN_OUT="$OUT-cap2000" run "$task" 5 50 100 lawer-auto:10 ;;
    *) echo "unknown task $task" >&2; exit 2 ;;
  esac
}

if [ -z "${REPORT_ONLY:-}" ]; then
  for task in $TASKS; do plan "$task"; done
fi
R="$OUT-report"
$L report "$OUT" --out "$R"
if [ -d "$OUT-long" ]; then $L report "$OUT-long" --out "$R/long"; fi
if [ -d "$OUT-20" ]; then $L report "$OUT-20" --out "$R/twenty"; fi
if [ -d "$OUT-keep" ]; then $L report "$OUT-keep" --out "$R/keep"; fi
if [ -d "$OUT-cap2000" ]; then $L report "$OUT-cap2000" --out "$R/cap2000"; fi
if [ -d "$OUT-first" ]; then $L report "$OUT-first" --out "$R/puddle3d-first"; fi
# The repository keeps the figures docs/results.md shows, nothing else.
grep -o '](results/[^)]*\.png)' docs/results.md | sed 's/^](results\///; s/)$//' | sort -u |
  while read -r f; do
    if [ -f "$R/$f" ]; then mkdir -p "docs/results/$(dirname "$f")"; cp "$R/$f" "docs/results/$f"; fi
  done
