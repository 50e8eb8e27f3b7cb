#!/usr/bin/env bash
# CI's Slurm test: a one-node Slurm cluster (tests/slurm/cluster.sh) runs the grid of
# tests/slurm/small.grid (2 algorithms x 4 trials of a short pendulum run) as a job array of
# 8 shards through scripts/slurm/grid.sh, and
#   1. its trial files are those of the same grid run locally without Slurm (wall-clock
#      seconds aside), and its merged report is byte for byte the local one
#      (`lawer report --no-timings`); the report job found nothing missing;
#   2. a second submission has one array task killed while it runs: the report job fails
#      naming that trial and its shard, `grid.sh --resubmit` submits only that shard, and
#      then the report says nothing is missing and the trial files are again the local ones.
# Needs root (or sudo), slurm-wlm and munge (.ci/run installs them). About 90 s on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build -q -p lawer-trainer
lawer=$PWD/target/debug/lawer
work=$(mktemp -d /tmp/lawer-slurm-test.XXXXXX)
# shellcheck source=tests/slurm/cluster.sh
source tests/slurm/cluster.sh start
trap 'bash tests/slurm/cluster.sh stop' EXIT
fail() { echo "slurm test: $*" >&2; exit 1; }

# wait_idle: until no job is queued or running (10 minutes at most).
wait_idle() {
  for _ in $(seq 1 600); do
    [ -z "$(squeue -h -o %i)" ] && return 0
    sleep 1
  done
  squeue >&2
  fail "jobs still queued after 10 minutes"
}

read -r -a line < <(grep -v '^#' tests/slurm/small.grid)
echo "== the grid locally, without Slurm: ${line[*]}"
RAYON_NUM_THREADS=2 "$lawer" experiment "${line[@]}" --jobs 2 --out "$work/local" >/dev/null
"$lawer" report "$work/local" --no-timings --out "$work/local-report" >/dev/null

echo "== the grid as a Slurm job array of 8 shards"
scripts/slurm/grid.sh --out "$work/slurm" --lawer "$lawer" tests/slurm/small.grid
wait_idle
grep -q "nothing missing" "$work"/slurm/slurm-logs/lawer-report-*.out \
  || fail "the report job did not find the grid complete: $(cat "$work"/slurm/slurm-logs/lawer-report-*.out)"
python3 tests/slurm/same_trials.py "$work/local" "$work/slurm"
"$lawer" report "$work/slurm" --no-timings --out "$work/slurm-report" >/dev/null
diff -r "$work/local-report" "$work/slurm-report" || fail "the Slurm report differs from the local one"
echo "report: the same as the local one ($(ls "$work/slurm-report" | wc -l) files)"

echo "== one array task killed while it runs, then re-submitted alone"
submitted=$(scripts/slurm/grid.sh --out "$work/kill" --lawer "$lawer" tests/slurm/small.grid)
echo "$submitted"
array=$(echo "$submitted" | sed -n 's/^pendulum: job \([0-9]*\),.*/\1/p')
[ -n "$array" ] || fail "no array job id in grid.sh's output"
# Shard 5 of 8 runs lawer-safe trial 2 (the plan: lawer trials 1-4, then lawer-safe's).
state=""
for _ in $(seq 1 1500); do
  state=$(squeue -h -j "${array}_5" -o %T 2>/dev/null || true)
  [ "$state" = RUNNING ] || [ -z "$state" ] && break
  sleep 0.2
done
[ "$state" = RUNNING ] || fail "shard 5 was not seen running (state '$state')"
scancel "${array}_5"
wait_idle
killed=$work/kill/pendulum/lawer-safe/trial-2.json
[ ! -e "$killed" ] || fail "shard 5 finished before it was killed"
grep -q "pendulum lawer-safe trial 2 (shard 5/8)" "$work"/kill/slurm-logs/lawer-report-*.out \
  || fail "the report job did not name the killed shard: $(cat "$work"/kill/slurm-logs/lawer-report-*.out)"
if "$lawer" report "$work/kill" --complete >/dev/null 2>&1; then
  fail "lawer report --complete passed with a trial missing"
fi
resubmitted=$(scripts/slurm/grid.sh --out "$work/kill" --lawer "$lawer" --resubmit)
echo "$resubmitted"
echo "$resubmitted" | grep -q "shards 5 of 8" || fail "--resubmit did not submit shard 5 alone"
wait_idle
rid=$(echo "$resubmitted" | sed -n 's/^report: job \([0-9]*\) .*/\1/p')
grep -q "nothing missing" "$work/kill/slurm-logs/lawer-report-$rid.out" \
  || fail "after the re-submission the report still misses trials"
"$lawer" report "$work/kill" --complete >/dev/null
python3 tests/slurm/same_trials.py "$work/local" "$work/kill"
echo "slurm test: passed ($work)"
