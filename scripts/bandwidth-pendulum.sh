#!/usr/bin/env bash
# Regenerates docs/bandwidth.md: the pendulum refit with the paper's kernel D = diag(30, 3),
# D_A = 2, and with the kernel chosen from the data (`lawer fit --bandwidth auto`), on two kinds
# of batch data, seeds 1..5:
#   A. exploring data (`lawer sample pendulum --episodes 80`): random actions from random starts,
#      made without any kernel; also fitted as a custom task (dims, bounds, angle dims only) and
#      run on the plant with `lawer run`;
#   B. the data of an online run's exported policy (`lawer train --save-data`), collected by
#      policies that used the paper's D.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=target/release/lawer
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for s in 1 2 3 4 5; do
  $L sample pendulum --episodes 80 --seed $s --out "$dir/x$s.csv" >/dev/null
  $L fit --data "$dir/x$s.csv" --task pendulum --per-cell 0 --out "$dir/xp$s" --json >"$dir/xp$s.json"
  $L fit --data "$dir/x$s.csv" --task pendulum --per-cell 0 --bandwidth auto --out "$dir/xa$s" --json >"$dir/xa$s.json"
  $L fit --data "$dir/x$s.csv" --state-dims 2 --action-bounds -5:5 --angle-dims 0 --iterations 150 --per-cell 0 \
    --out "$dir/xc$s" --json >"$dir/xc$s.json"
  $L run "$dir/xc$s/policy.lawer" --task pendulum --json >"$dir/xr$s.json"
  $L train pendulum --seed $s --cycles 20 --save-data "$dir/t$s.csv" --out "$dir/t$s" --json >"$dir/t$s.json"
  $L fit --data "$dir/t$s.csv" --task pendulum --per-cell 0 --out "$dir/tp$s" --json >"$dir/tp$s.json"
  $L fit --data "$dir/t$s.csv" --task pendulum --per-cell 0 --bandwidth auto --out "$dir/ta$s" --json >"$dir/ta$s.json"
done
python3 - "$dir" > docs/bandwidth.md <<'PY'
import json, statistics, sys
d = sys.argv[1]
def load(name): return json.load(open(f"{d}/{name}.json"))
def D(b): return f"({b['state'][0]:.1f}, {b['state'][1]:.2f}; {b['action'][0]:.2f})"
print("# Bandwidth selection on the pendulum\n")
print("`bash scripts/bandwidth-pendulum.sh` regenerates this page. `lawer fit` (150 FQI iterations,")
print("tau 4, every transition: `--per-cell 0`, no thinning) refits batch data with the paper's kernel D = diag(30, 3), D_A = 2, and with the kernel")
print("chosen from the data (`--bandwidth auto`: leave-one-out error of the eq. 13 smoother, one round")
print("on one-step targets and two on Bellman targets; trainer/src/bandwidth.rs). Kernel widths are")
print("1/sqrt(D). Returns are exploration-free from the fixed start (optimum about -169.5).\n")
print("## A. Exploring data (made without any kernel)\n")
print("`lawer sample pendulum --episodes 80 --seed S`: 12,000 transitions of random actions from random")
print("starts. The custom column fits the same file knowing only `--state-dims 2 --action-bounds -5:5")
print("--angle-dims 0` (D chosen) and runs its snapshot on the plant with `lawer run --task pendulum`")
print("(f32 runtime).\n")
print("| seed | paper D return | chosen D (theta, omega; action) | chosen D return | difference | selection seconds | custom task, runtime return |")
print("| ---: | ---: | --- | ---: | ---: | ---: | ---: |")
diffs = []
for s in range(1, 6):
    p, a, r = load(f"xp{s}"), load(f"xa{s}"), load(f"xr{s}")
    x = (a["return"] - p["return"]) / abs(p["return"]) * 100
    diffs.append(x)
    print(f"| {s} | {p['return']:.2f} | {D(a['bandwidth'])} | {a['return']:.2f} | {x:+.1f}% | {a['bandwidth']['seconds']:.1f} | {r['return']:.2f} |")
pa = [load(f"xp{s}")["return"] for s in range(1, 6)]; aa = [load(f"xa{s}")["return"] for s in range(1, 6)]
print(f"\nMedian return: paper D {statistics.median(pa):.2f}, chosen D {statistics.median(aa):.2f}; per seed the chosen D is {statistics.median(diffs):+.1f}% (median), {min(diffs):+.1f}% (worst) from the paper's (positive: better).\n")
print("## B. Data of an online run (collected with the paper's D)\n")
print("`lawer train pendulum --seed S --cycles 20 --save-data`: the history the exported policy was fitted")
print("on. Refitting it with the paper's D reproduces that policy exactly; every other kernel is at a")
print("disadvantage, because the data were gathered (and the best collection picked) by policies built")
print("with the paper's D.\n")
print("| seed | transitions | paper D return (= trained) | chosen D (theta, omega; action) | chosen D return | difference |")
print("| ---: | ---: | ---: | --- | ---: | ---: |")
diffs = []
for s in range(1, 6):
    p, a = load(f"tp{s}"), load(f"ta{s}")
    x = (a["return"] - p["return"]) / abs(p["return"]) * 100
    diffs.append(x)
    print(f"| {s} | {a['transitions']} | {p['return']:.2f} | {D(a['bandwidth'])} | {a['return']:.2f} | {x:+.1f}% |")
print(f"\nChosen D vs the paper's D: median {statistics.median(diffs):+.1f}%, worst {min(diffs):+.1f}%.")
PY
cat docs/bandwidth.md
