#!/usr/bin/env bash
# The foreign-data suite (issue 38): every log of scripts/foreign/pendulum.py fitted by
# `lawer fit` as a custom system with no task knowledge (kernels chosen from the data), with
# the default thinning and --per-cell auto at several seeds and with --per-cell 0, then flown by the runtime on
# the built-in pendulum from the log's own episode starts and from 100 random starts. Prints
# a markdown table (and writes OUT/suite.csv): fit seconds, kept transitions, the offline
# estimate and its interval, and the plant's returns.
#
#   bash scripts/foreign/suite.sh [OUT_DIR] [SEEDS] [SETS]    (default out/foreign "0 1")
# FULL_LIMIT=S bounds each --per-cell 0 fit (default 600 s); APPEND=1 adds to OUT/suite.csv.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-out/foreign}
seeds=${2:-"0 1"}
sets=${3:-"good mediocre random mixture expert"}
cargo build --release -q -p lawer-trainer
lawer=target/release/lawer
mkdir -p "$out"
python3 scripts/foreign/pendulum.py "$out" --only "$(echo $sets | tr ' ' ',')"
custom=(--state-dims 2 --angle-dims 0 --action-bounds=-5:5 --state theta,omega --action u)
[ -f "$out/suite.csv" ] && [ -n "${APPEND:-}" ] || echo "set,fit,seed,seconds,kept,estimate,low,high,low_support,plant_data_starts,plant_random_mean,plant_random_se,plant_bottom" > "$out/suite.csv"
row() { # set fit seed dir
  local set=$1 fit=$2 seed=$3 dir=$4
  local starts random bottom
  starts=$($lawer run "$dir/policy.lawer" --task pendulum --any-task --starts "$out/$set.starts.csv" --json 2>/dev/null)
  random=$($lawer run "$dir/policy.lawer" --task pendulum --any-task --random-starts 100 --seed 7 --json 2>/dev/null)
  bottom=$($lawer run "$dir/policy.lawer" --task pendulum --any-task --json 2>/dev/null)
  python3 - "$set" "$fit" "$seed" "$dir/report.json" "$starts" "$random" "$bottom" >> "$out/suite.csv" <<'PY'
import json, sys
s, fit, seed, rep, starts, rnd, bottom = sys.argv[1:]
r = json.load(open(rep)); e = r["offline_estimate"]
st, rn, b = json.loads(starts), json.loads(rnd), json.loads(bottom)
print(",".join(str(x) for x in [s, fit, seed, round(r["fit_seconds"], 1), r["transitions_kept"],
      round(e["value"], 2), round(e["interval"][0], 2), round(e["interval"][1], 2),
      round(e["low_support_fraction"], 4), round(st["mean_return"], 2),
      round(rn["mean_return"], 2), round(rn["standard_error"], 2), round(b["return"], 2)]))
PY
  tail -1 "$out/suite.csv"
}
for set in $sets; do
  for seed in $seeds; do
    d="$out/fit-$set-default-$seed"
    $lawer fit --data "$out/$set.csv" "${custom[@]}" --seed "$seed" --out "$d" --json > /dev/null
    row "$set" default "$seed" "$d"
    d="$out/fit-$set-auto-$seed"
    $lawer fit --data "$out/$set.csv" "${custom[@]}" --seed "$seed" --per-cell auto --out "$d" --json > /dev/null
    row "$set" auto "$seed" "$d"
  done
  d="$out/fit-$set-all"
  # The issue's terms: the full fit counts where it finishes in 10 minutes.
  if timeout "${FULL_LIMIT:-600}" $lawer fit --data "$out/$set.csv" "${custom[@]}" --per-cell 0 \
      --out "$d" --json > /dev/null; then
    row "$set" all - "$d"
  else
    echo "$set,all,-,>${FULL_LIMIT:-600},,,,,,,,," >> "$out/suite.csv"
    echo "$set: the full fit did not finish in ${FULL_LIMIT:-600} s"
  fi
done
python3 - "$out/suite.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| set | fit | seed | seconds | kept | offline estimate [90%] | low support | plant, log's starts | plant, 100 random starts | plant, bottom |")
print("| --- | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
for r in rows:
    if not r['estimate']:
        print(f"| {r['set']} | {r['fit']} | - | {r['seconds']} | did not finish | | | | | |")
        continue
    print(f"| {r['set']} | {r['fit']} | {r['seed']} | {r['seconds']} | {r['kept']} | {r['estimate']} [{r['low']}, {r['high']}] "
          f"| {100*float(r['low_support']):.1f}% | {r['plant_data_starts']} | {r['plant_random_mean']} +- {r['plant_random_se']} | {r['plant_bottom']} |")
PY
