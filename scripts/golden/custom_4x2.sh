#!/usr/bin/env bash
# Makes the custom 4x2 snapshots the golden self-tests fly (tests/firmware/selftest.sh, the
# RTIC integration's tests/rtic-lm3s6965/run.sh): a `lawer fit` policy of a system no built-in
# task knows (point_mass.py: a point mass on a plane, random actions), compacted to 512
# support points, its fixed-point copy, both again with one support action moved by 1e-3 of
# its range, and 256 golden states of the unmoved ones. Writes into DIR: f32.lawer,
# fixed.lawer, f32-moved.lawer, fixed-moved.lawer, golden-f32/ and golden-fixed/.
# Usage: bash scripts/golden/custom_4x2.sh DIR [LAWER_BIN]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
work="$1"
lawer="${2:-$root/target/debug/lawer}"
mkdir -p "$work"
[ -x "$lawer" ] || (cd "$root" && cargo build -q -p lawer-trainer --bin lawer)
(cd "$root" && cargo build -q -p lawer-trainer --example move_support)
move="$root/target/debug/examples/move_support"
[ -x "$move" ] || move="$(dirname "$lawer")/examples/move_support"
python3 "$root/scripts/golden/point_mass.py" "$work/log.csv" --episodes 30 --steps 50
"$lawer" fit --data "$work/log.csv" --state-dims 4 --action-bounds=-1:1,-1:1 \
  --state x,y,vx,vy --action fx,fy --iterations 20 --no-estimate --out "$work/fit" >/dev/null
"$lawer" compact "$work/fit/policy.lawer" --budget 512 --out "$work/f32.lawer" >/dev/null
"$lawer" compact "$work/f32.lawer" --budget 512 --quantize --out "$work/fixed.lawer" >/dev/null
"$move" "$work/f32.lawer" "$work/f32-moved.lawer" 100 1 1e-3
"$lawer" compact "$work/f32-moved.lawer" --budget 512 --quantize --out "$work/fixed-moved.lawer" >/dev/null
"$lawer" golden "$work/f32.lawer" --states 256 --out "$work/golden-f32"
"$lawer" golden "$work/fixed.lawer" --states 256 --out "$work/golden-fixed"
