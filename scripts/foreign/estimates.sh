#!/usr/bin/env bash
# The offline estimate against the plant on the foreign pendulum logs (docs/batch.md, "The
# offline estimate"): every log of scripts/foreign/pendulum.py fitted by `lawer fit` with every
# default (a custom system, no task knowledge), the exported policy flown by `lawer run` on the
# built-in pendulum from the log's own starts; one line per fit with the estimate, its
# interval, the plant's return and whether the interval covers it. About 5 minutes on 2 cores.
#
#   bash scripts/foreign/estimates.sh [OUT_DIR] [SEEDS]    (default out/foreign-estimates "0 1")
# PYTHON names an interpreter with numpy for the generator (default python3).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-out/foreign-estimates}
seeds=${2:-"0 1"}
cargo build --release -q -p lawer-trainer
lawer=target/release/lawer
mkdir -p "$out"
"${PYTHON:-python3}" scripts/foreign/pendulum.py "$out" --only good,mediocre,random,mixture,expert
covered=0 fits=0
for set in good mediocre random mixture expert; do
  for seed in $seeds; do
    d="$out/fit-$set-$seed"
    $lawer fit --data "$out/$set.csv" --state-dims 2 --angle-dims 0 --action-bounds=-5:5 \
      --state theta,omega --action u --seed "$seed" --out "$d" --json > "$d.json"
    flown=$($lawer run "$d/policy.lawer" --task pendulum --any-task --starts "$out/$set.starts.csv" --json 2>/dev/null)
    line=$(python3 - "$set" "$seed" "$d.json" "$flown" <<'PY'
import json, sys
s, seed, rep, flown = sys.argv[1:]
e = json.load(open(rep))["offline_estimate"]
p = json.loads(flown)["mean_return"]
lo, hi = e["interval"]
print(f"{s} seed {seed}: estimate {e['value']:.2f} [{lo:.2f}, {hi:.2f}], plant {p:.2f}, "
      f"error {100 * (e['value'] - p) / abs(p):+.1f}%, "
      f"low support {100 * e['low_support_fraction']:.1f}%, "
      f"{'covers' if lo <= p <= hi else 'misses'}")
PY
)
    echo "$line"
    fits=$((fits + 1))
    case $line in *covers) covered=$((covered + 1)) ;; esac
  done
done
echo "the interval covers the plant on $covered of $fits fits"
