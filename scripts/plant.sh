#!/usr/bin/env bash
# Regenerates docs/plant.md: what learning costs in plant steps, and the variants that choose
# their policies without the plant (lawer-safe, lawer-safe-lq) beside the paper's LAWER and
# lawer-guard, 10 trials each (trial K uses seed K), two trials at a time on one thread each,
# so the seconds per trial of one task and condition compare with each other.
#   clean   pendulum 20 collections: lawer, lawer-safe, seeds 1-20 (11-20: the confirmation
#           seeds, no choice tuned on them; --diagnose: every candidate also run on the plant,
#           counted as reporting)
#           puddle-2d 5 collections, L = 50: lawer-auto, lawer-safe-auto, lawer-safe-lq-auto,
#           seeds 1-20 (11-20: confirmation seeds)
#           puddle-3d 10 collections, L = 50: lawer-auto, lawer-safe-lq-auto
#   noisy   pendulum 20 collections, --plant-noise 0.02 --start-jitter 0.05, 100 held-out
#           episodes per collection: lawer-safe, lawer (10 trials), lawer-guard (trials 1-5)
# Every trial reports its held policy from held-out starts (20 per collection, 100 under
# noise) that no selection sees. Finished trials are skipped (OUT=out/plant by default).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=${LAWER:-target/release/lawer}
out=${OUT:-out/plant}
export RAYON_NUM_THREADS=2
x() { "$L" experiment "$@" --jobs 2 >/dev/null; }
x pendulum --algo lawer,lawer-safe --trials 20 --cycles 20 --held-out 20 --diagnose --out "$out/clean"
x puddle-2d --algo lawer-auto,lawer-safe-auto,lawer-safe-lq-auto --trials 20 --cycles 5 --iterations 50 --held-out 20 --out "$out/clean"
noisy="--plant-noise 0.02 --start-jitter 0.05 --held-out 100 --out $out/noisy"
x pendulum --algo lawer-safe,lawer --trials 10 --cycles 20 $noisy
x puddle-3d --algo lawer-auto,lawer-safe-lq-auto --trials 10 --cycles 10 --iterations 50 --held-out 20 --out "$out/clean"
x pendulum --algo lawer-guard --trials 5 --cycles 20 $noisy
python3 scripts/plant.py "$out" > docs/plant.md
