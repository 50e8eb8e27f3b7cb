#!/usr/bin/env bash
# lawer fit's default beside its batch peers on foreign pendulum logs (issue 38), side by side
# in one run on this machine: tree-based batch FQI (scikit-learn ExtraTrees) and IQL (d3rlpy's
# defaults), fitted to the same files, every policy flown by one evaluator on the foreign plant
# of scripts/foreign/pendulum.py (scripts/foreign/peers.py); lawer both with its default export
# (chosen offline for a custom system) and with `--choose fitted` (the paper's). Prints a
# markdown table and writes OUT/peers.csv; a run whose files are in OUT is not run again. Not
# part of CI: the peers are optional development dependencies.
#
#   python3 -m venv /tmp/peers && /tmp/peers/bin/pip install scikit-learn d3rlpy ./python
#   PYTHON=/tmp/peers/bin/python bash scripts/batch-peers.sh [OUT]      (default out/batch-peers)
#
# SETS (default "mixture expert"): the logs, `mixture` being the issue's independent set (half
# uniform random torques, half noisy energy pumping, 15,000 transitions) and `expert` its few
# expert episodes (20 swing-ups, 3,000); SEEDS (default "0 1 2"): lawer's thinning seeds and
# ExtraTrees' seeds; IQL_SEEDS (default "0"; a run takes 10-15 minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/batch-peers}
py=${PYTHON:-python3}
sets=${SETS:-"mixture expert"}
seeds=${SEEDS:-"0 1 2"}
iql_seeds=${IQL_SEEDS:-"0"}
cargo build --release -q -p lawer-trainer
lawer=target/release/lawer
mkdir -p "$out"
python3 scripts/foreign/pendulum.py "$out" --only "$(echo $sets | tr ' ' ',')"
custom=(--state-dims 2 --angle-dims 0 --action-bounds=-5:5 --state theta,omega --action u)
echo "set,learner,seed,seconds,peak_mb,log_starts,random_100,random_100_se,bottom" > "$out/peers.csv"
# row SET LEARNER SEED RESULT.json TIME_FILE [SECONDS]: one line of peers.csv.
row() {
  python3 - "$@" >> "$out/peers.csv" <<'PY'
import json, sys
s, learner, seed, result, timing = sys.argv[1:6]
r = json.load(open(result))
wall, kb = open(timing).read().split()
seconds = r["train_seconds"] if r["train_seconds"] is not None else float(wall)
print(",".join(str(x) for x in [s, learner, seed, round(seconds, 1), round(int(kb) / 1024),
      round(r["log_starts"], 2), round(r["random_100"], 2), round(r["random_100_se"], 2),
      round(r["bottom"], 2)]))
PY
  tail -1 "$out/peers.csv"
}
# timed TIME_FILE CMD..: CMD's wall seconds and peak RSS (KB) into TIME_FILE.
timed() { local t=$1; shift; /usr/bin/time -f "%e %M" -o "$t" "$@"; }
# A run whose result and timing are there is not run again (delete them to rerun).
done_() { [ -s "$1.json" ] && [ -s "$1.time" ]; }
for set in $sets; do
  starts=(--starts "$out/$set.starts.csv")
  for seed in $seeds; do
    # `lawer`: the default (for a custom system the export chosen offline); `lawer-fitted`:
    # `--choose fitted`, the FQI run's policy (the paper's).
    for learner in lawer lawer-fitted; do
      choose=(); [ $learner = lawer-fitted ] && choose=(--choose fitted)
      d="$out/$learner-$set-$seed"
      if ! done_ "$d"; then
        timed "$d.time" $lawer fit --data "$out/$set.csv" "${custom[@]}" --seed "$seed" \
          "${choose[@]}" --out "$d" --json > /dev/null
        "$py" scripts/foreign/peers.py lawer "$d/policy.lawer" "$d.json" "${starts[@]}" > /dev/null
      fi
      row "$set" $learner "$seed" "$d.json" "$d.time"
    done
    d="$out/extratrees-$set-$seed"
    done_ "$d" || timed "$d.time" "$py" scripts/foreign/peers.py extratrees "$out/$set.csv" "$d.json" --seed "$seed" "${starts[@]}" > /dev/null
    row "$set" extratrees "$seed" "$d.json" "$d.time"
  done
  for seed in $iql_seeds; do
    d="$out/iql-$set-$seed"
    done_ "$d" || timed "$d.time" "$py" scripts/foreign/peers.py iql "$out/$set.csv" "$d.json" --seed "$seed" "${starts[@]}" > /dev/null
    row "$set" iql "$seed" "$d.json" "$d.time"
  done
done
python3 - "$out/peers.csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| log | learner | seed | seconds | peak RSS MB | log's starts | 100 random starts | bottom |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
for r in rows:
    print(f"| {r['set']} | {r['learner']} | {r['seed']} | {r['seconds']} | {r['peak_mb']} | {r['log_starts']} "
          f"| {r['random_100']} +- {r['random_100_se']} | {r['bottom']} |")
print()
print("| log | learner | runs | seconds (median) | log's starts (mean) | 100 random starts (mean) | bottom (mean) |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
for s in dict.fromkeys(r["set"] for r in rows):
    for l in dict.fromkeys(r["learner"] for r in rows):
        g = [r for r in rows if r["set"] == s and r["learner"] == l]
        if not g:
            continue
        m = lambda k: statistics.mean(float(r[k]) for r in g)
        print(f"| {s} | {l} | {len(g)} | {statistics.median(float(r['seconds']) for r in g):.1f} "
              f"| {m('log_starts'):.2f} | {m('random_100'):.2f} | {m('bottom'):.2f} |")
PY
