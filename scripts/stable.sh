#!/usr/bin/env bash
# Regenerates docs/stable.md and its figures: the variants beyond the paper against the
# paper's LAWER, 10 trials each (trial K uses seed K), two trials at a time on one thread
# each, so the seconds per trial of one task compare with each other.
#   pendulum   20 collections, the task's L (150): lawer, lawer-guard, lawer-guard-lq,
#              lawer-guard-catch
#   puddle-2d   5 collections, L = 50: lawer-auto, lawer-guard-auto, lawer-guard-lq-auto
#   puddle-3d  10 collections, L = 50: the same three
#   (the puddle worlds have no set point, so lawer-guard-catch is lawer-guard-lq there)
#   acrobot     8 collections, L = 100: lawer-guard-auto, lawer-guard-lq-auto and
#               lawer-guard-catch-auto (10 trials),
#               lawer-auto (trials 1-3 in the same run, for the seconds; docs/results.md has
#               its 10)
# Finished trials are skipped (OUT=out/stable by default), so a killed run resumes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
out=${OUT:-out/stable}
export RAYON_NUM_THREADS=2
x() { "$L" experiment "$@" --jobs 2 --out "$out" >/dev/null; }
x pendulum --algo lawer,lawer-guard,lawer-guard-lq,lawer-guard-catch --trials 10 --cycles 20
x puddle-2d --algo lawer-auto,lawer-guard-auto,lawer-guard-lq-auto --trials 10 --cycles 5 --iterations 50
x puddle-3d --algo lawer-auto,lawer-guard-auto,lawer-guard-lq-auto --trials 10 --cycles 10 --iterations 50
x acrobot --algo lawer-guard-auto,lawer-guard-lq-auto,lawer-guard-catch-auto --trials 10 --cycles 8 --iterations 100
x acrobot --algo lawer-auto --trials 3 --cycles 8 --iterations 100
"$L" report "$out" --out "$out/report" >/dev/null
for t in pendulum puddle-2d puddle-3d acrobot; do
  cp "$out/report/curves-$t.png" "docs/stable/curves-$t.png"
done
python3 scripts/stable.py "$out" > docs/stable.md
