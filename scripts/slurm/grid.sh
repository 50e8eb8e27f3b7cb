#!/usr/bin/env bash
# Submits a whole experiment grid (tasks x algorithms x trials) to Slurm from one command:
# one job array per line of GRIDFILE, one array task per shard, and a report job that runs
# once every array has ended (--dependency=afterany).
#
#   scripts/slurm/grid.sh --out DIR [--lawer BIN] [--shards N] [--cpus C] [--partition P]
#                         [--time T] GRIDFILE
#   scripts/slurm/grid.sh --out DIR [--lawer BIN] [--cpus C] [--partition P] [--time T]
#                         --resubmit
#
# GRIDFILE has one `lawer experiment` per line without --out, --shard and --jobs, each with
# --algo and --trials (`#` starts a comment), e.g. scripts/slurm/stable.grid:
#   pendulum --algo lawer,lawer-guard --trials 10 --cycles 20
# DIR must be a folder every node sees (trial files land in DIR/TASK/ALGORITHM/trial-K.json,
# Slurm's logs in DIR/slurm-logs). --shards: array tasks per line (default: one per planned
# trial). Each line's grid is recorded first (`lawer experiment --plan-only`), so `lawer
# report` knows the trials of a task that never started. --resubmit asks `lawer report`
# which planned trials have no result and submits only their shards (same shard numbers
# of the same N), and the report job again. BIN defaults to `lawer` on PATH, else
# target/release/lawer; it must be reachable from every node.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out="" lawer="" shards="" cpus=1 partition="" time_limit="" resubmit="" gridfile=""
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --lawer) lawer=$2; shift 2 ;;
    --shards) shards=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --partition) partition=$2; shift 2 ;;
    --time) time_limit=$2; shift 2 ;;
    --resubmit) resubmit=1; shift ;;
    -h | --help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    -*) echo "grid.sh: unknown option $1" >&2; exit 2 ;;
    *) gridfile=$1; shift ;;
  esac
done
[ -n "$out" ] || { echo "grid.sh: --out DIR is needed (a folder every node sees)" >&2; exit 2; }
if [ -z "$resubmit" ] && [ ! -f "$gridfile" ]; then
  echo "grid.sh: no grid file '${gridfile}' (or use --resubmit)" >&2
  exit 2
fi
if [ -z "$lawer" ]; then
  lawer=$(command -v lawer || echo "$PWD/target/release/lawer")
elif [[ $lawer != */* ]]; then
  lawer=$(command -v "$lawer" || echo "$lawer")   # a bare name: found on PATH
fi
[ -e "$lawer" ] && lawer=$(cd "$(dirname "$lawer")" && pwd)/$(basename "$lawer")
[ -x "$lawer" ] || { echo "grid.sh: $lawer is not an executable lawer (--lawer BIN)" >&2; exit 2; }
mkdir -p "$out/slurm-logs"
out=$(cd "$out" && pwd)
common=(--parsable --cpus-per-task="$cpus")
[ -n "$partition" ] && common+=(--partition="$partition")
[ -n "$time_limit" ] && common+=(--time="$time_limit")
jobs=()

# submit_array SHARDS ARRAY-SPEC TASK ARGS...: one array job; its id goes to `jobs`.
submit_array() {
  local n=$1 spec=$2
  shift 2
  local id
  id=$(sbatch "${common[@]}" --array="$spec" --job-name="lawer-$1" \
    --output="$out/slurm-logs/%x-%A_%a.out" \
    "$here/experiment.sbatch" "$n" "$lawer" "$@" --out "$out")
  id=${id%%;*}
  jobs+=("$id")
  echo "$1: job $id, shards $spec of $n: $*" | tee -a "$out/slurm-logs/jobs"
}

# planned ARGS...: how many trials a line plans (its --algo and --trials, both required).
planned() {
  local algos="" trials="" prev=""
  for a in "$@"; do
    case $prev in --algo) algos=$a ;; --trials) trials=$a ;; esac
    case $a in --algo=*) algos=${a#--algo=} ;; --trials=*) trials=${a#--trials=} ;; esac
    prev=$a
  done
  if [ -z "$algos" ] || [ -z "$trials" ]; then
    echo "grid.sh: every line needs --algo and --trials: $*" >&2
    return 2
  fi
  local commas=${algos//[^,]/}
  echo $(( (${#commas} + 1) * trials ))
}

if [ -n "$resubmit" ]; then
  # (shards, array spec, experiment args) of every shard with a missing trial.
  lines=$("$lawer" report "$out" --json --out "$out/report" | python3 -c '
import json, sys
missing = json.load(sys.stdin)["missing"]
groups = {}
for m in missing:
    c = m["command"]
    assert c[0] == "experiment" and c[-4] == "--shard" and c[-2] == "--out", c
    key = (m["shards"], tuple(c[1:-4]))
    groups.setdefault(key, set()).add(m["shard"])
for (n, args), shards in sorted(groups.items()):
    print("\t".join([str(n), ",".join(map(str, sorted(shards)))] + list(args)))
')
  if [ -z "$lines" ]; then
    echo "nothing missing under $out: no job submitted"
    exit 0
  fi
  while IFS=$'\t' read -r -a f; do
    submit_array "${f[0]}" "${f[1]}" "${f[@]:2}"
  done <<< "$lines"
else
  while read -r -a line; do
    [ ${#line[@]} -eq 0 ] && continue
    case ${line[0]} in \#*) continue ;; esac
    total=$(planned "${line[@]}")
    n=${shards:-$total}
    [ "$n" -gt "$total" ] && n=$total
    "$lawer" experiment "${line[@]}" --out "$out" --shard "0/$n" --plan-only >/dev/null
    submit_array "$n" "0-$((n - 1))" "${line[@]}"
  done < <(sed 's/#.*//' "$gridfile"; echo)   # echo: a last line without a newline counts
fi
[ ${#jobs[@]} -gt 0 ] || { echo "grid.sh: $gridfile has no experiment line" >&2; exit 2; }
deps=$(IFS=:; echo "${jobs[*]}")
rid=$(sbatch "${common[@]}" --dependency="afterany:$deps" --job-name=lawer-report \
  --output="$out/slurm-logs/%x-%j.out" "$here/report.sbatch" "$lawer" "$out")
rid=${rid%%;*}
echo "report: job $rid after $deps -> $out/report" | tee -a "$out/slurm-logs/jobs"
