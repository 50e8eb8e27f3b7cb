#!/usr/bin/env bash
# Regenerates docs/compaction.md: the pendulum policy (seed 5, 20 collections; the fixture's) compacted to
# 64 ... 4096 support points, with snapshot bytes and exploration-free returns.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
$L train pendulum --seed 5 --cycles 20 --out "$dir" --json >"$dir/train.json"
rows=""
for m in 64 128 256 512 1024 2048 4096; do
  $L compact "$dir/policy.lawer" --budget $m --out "$dir/m$m.lawer" --json >"$dir/c$m.json"
  $L run "$dir/m$m.lawer" --task pendulum --json >"$dir/r$m.json"
done
$L run "$dir/policy.lawer" --task pendulum --json >"$dir/rfull.json"
python3 - "$dir" > docs/compaction.md <<'PY'
import json, sys, os
d = sys.argv[1]
full = json.load(open(f"{d}/rfull.json"))["return"]
train = json.load(open(f"{d}/train.json"))
print("# Compaction: support budget -> snapshot bytes -> return (pendulum)\n")
print("`bash scripts/compaction-table.sh` regenerates this table: `lawer train pendulum --seed 5")
print("--cycles 20`, then `lawer compact --budget M` of its snapshot, each flown by the f32 runtime")
print("(`lawer run`, exploration-free, from the bottom). Compaction: k-means centres of the support")
print("states (kernel-scaled, angles wrapped), each carrying its cluster's summed advantage weight")
print("and mean residual, actions fitted by least squares so that the compact mean matches the full")
print("policy's mean at every original support state, shrunk towards the full policy's mean at each")
print("centre (`trainer/src/compact.rs`; without the shrinkage the fit was ill-conditioned once M")
print("neared the support's size, and this policy flew -253 at M = 2048 and -329 at 4096).\n")
print("| budget M | support points | snapshot bytes | return | vs full |")
print("| ---: | ---: | ---: | ---: | ---: |")
for m in [64, 128, 256, 512, 1024, 2048, 4096]:
    c = json.load(open(f"{d}/c{m}.json")); r = json.load(open(f"{d}/r{m}.json"))["return"]
    print(f"| {m} | {c['support_points']} | {c['bytes']} | {r:.2f} | {100*(r-full)/abs(full):+.2f}% |")
print(f"| full | {train['support_points']} | {os.path.getsize(f'{d}/policy.lawer')} | {full:.2f} | 0 |")
print(f"\nFull policy: collection {train['exported_cycle']} of 20 (`--export best`).")
PY
cat docs/compaction.md
