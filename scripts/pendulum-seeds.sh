#!/usr/bin/env bash
# Regenerates docs/pendulum.md: `lawer train pendulum --seed S --cycles 20` for S = 1..5,
# with the exported and the last collection's returns, every collection's return and the
# wall times; then `lawer run` on each snapshot (the f32 runtime).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
keep=${KEEP_DIR:-}
for s in 1 2 3 4 5; do
  $L train pendulum --seed $s --cycles 20 --out "$dir/s$s" --json >"$dir/t$s.json"
  $L run "$dir/s$s/policy.lawer" --task pendulum --json >"$dir/r$s.json"
done
python3 - "$dir" > docs/pendulum.md <<'PY'
import json, statistics, sys
d = sys.argv[1]
rows = []
for s in range(1, 6):
    t = json.load(open(f"{d}/t{s}.json")); r = json.load(open(f"{d}/r{s}.json"))
    rows.append((s, t, r))
print("# Pendulum swing-up: LAWER, 20 collections, seeds 1-5\n")
print("`bash scripts/pendulum-seeds.sh` regenerates this page (`lawer train pendulum --seed S")
print("--cycles 20`, defaults: tau = 4, L = 150, export best). Optimum (grid DP, docs/design.md): about -169.5.\n")
print("| seed | exported return (trainer f64) | runtime f32 (`lawer run`) | final (theta, omega) | exported collection | last collection's return | train seconds | snapshot bytes |")
print("| ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
for s, t, r in rows:
    fs = r['final_state']
    print(f"| {s} | {t['final_return']:.2f} | {r['return']:.2f} | ({fs[0]:.3f}, {fs[1]:.3f}) | {t['exported_cycle']} | {t['last_cycle_return']:.2f} | {t['train_seconds']:.1f} | {t['snapshot_bytes']} |")
ex = [t['final_return'] for _, t, _ in rows]; la = [t['last_cycle_return'] for _, t, _ in rows]
print(f"\nExported: median {statistics.median(ex):.2f}, worst {min(ex):.2f}. Last collection: median {statistics.median(la):.2f}, worst {min(la):.2f}.\n")
print("Return after every collection:\n")
print("| seed | " + " | ".join(str(c) for c in range(1, 21)) + " |")
print("| ---: |" + " ---: |" * 20)
for s, t, _ in rows:
    print(f"| {s} | " + " | ".join(f"{c['return']:.0f}" for c in t['cycles']) + " |")
print("\nTransitions kept after forgetting, collection 20: " + ", ".join(str(t['cycles'][-1]['transitions']) for _, t, _ in rows) + ".")
PY
[ -n "$keep" ] && cp -r "$dir" "$keep"
cat docs/pendulum.md
