#!/usr/bin/env python3
"""Prints docs/stable.md from the trial files of scripts/stable.sh (argument: their folder)."""
import glob
import json
import os
import statistics as st
import sys

from curves import max_fall

out = sys.argv[1]
TASKS = [("pendulum", ["lawer", "lawer-guard", "lawer-guard-lq", "lawer-guard-catch"]),
         ("puddle-2d", ["lawer-auto", "lawer-guard-auto", "lawer-guard-lq-auto"]),
         ("puddle-3d", ["lawer-auto", "lawer-guard-auto", "lawer-guard-lq-auto"]),
         ("acrobot", ["lawer-auto", "lawer-guard-auto", "lawer-guard-lq-auto",
                      "lawer-guard-catch-auto"])]


def trials(task, algo):
    files = glob.glob(os.path.join(out, task, algo, "trial-*.json"))
    rs = [json.load(open(f)) for f in files]
    return sorted(rs, key=lambda r: r["trial"])


def row(task, algo, rs):
    last = [r["curve"][-1] for r in rs]
    best = [r["final_return"] for r in rs]
    falls = [max_fall(r["curve"]) for r in rs]
    cyc = len(rs[0]["curve"])
    fall = f"{100 * max(falls):.1f}%" if cyc > 10 else "n/a"
    return (f"| {task} | {algo} | {len(rs)} | {cyc} | {st.median(best):.2f} | "
            f"**{st.median(last):.2f}** | {min(last):.2f} | {fall} | "
            f"{sum(r['success'] for r in rs)}/{len(rs)} | {st.mean(r['seconds'] for r in rs):.1f} |")


print("# Learning that does not fall back: `lawer-guard` and `lawer-guard-lq` against the paper's LAWER\n")
print("`bash scripts/stable.sh` regenerates this page and its figures (about 2 hours 40 minutes on 2 cores;")
print("the trial files stay in `out/stable/`). Every trial runs `lawer experiment` (trial K uses")
print("seed K), two at a time, one thread each. **Last collection** is the return, from the")
print("task's fixed start and without exploration, of the policy the learner holds after the last")
print("collection: for the paper's LAWER its last FQI run's, for the variants the held policy")
print("(trainer/src/guard.rs, trainer/src/lq.rs). **Final** is the best collection's, the paper's figure (for the")
print("guard, by construction, the same as the last). **Fall** is the largest drop below a trial's")
print("best so far, relative, over collections 11 on. Success as in docs/results.md.\n")
print("**Plant steps** are not in these rows: their trials ran before the plant ledger")
print("(trainer/src/plant.rs) counted them. docs/plant.md measures them for the paper's LAWER,")
print("`lawer-safe` and, on a noisy pendulum, `lawer-guard`; README's variant table gives the rest")
print("per collection from the code.\n")
print("| task | algorithm | trials | collections | final (median) | last collection (median) | last collection (worst) | fall after 10 (worst) | success | seconds per trial |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
have = {}
for task, algos in TASKS:
    for algo in algos:
        rs = trials(task, algo)
        if rs:
            have[(task, algo)] = rs
            print(row(task, algo, rs))

print("\n## Seconds per trial\n")
print("Two trials at a time; a variant's extra cost is its candidates' exploration-free episodes")
print("and, for `lawer-guard-lq`, the local models. Where trials of the recorded run shared the")
print("machine with other work, docs/results.md (\"Beyond the paper\") says so.\n")
print("| task | paper's LAWER (s) | variant (s) | ratio | trials timed |")
print("| --- | ---: | ---: | ---: | --- |")
for task, (paper, *variants) in TASKS:
    for v in variants:
        if (task, paper) in have and (task, v) in have:
            a, b = have[(task, paper)], have[(task, v)]
            n = min(len(a), len(b))
            sa = st.mean(r["seconds"] for r in a[:n])
            sb = st.mean(r["seconds"] for r in b[:n])
            print(f"| {task} | {sa:.1f} ({paper}) | {sb:.1f} ({v}) | {sb / sa:.2f}x | 1-{n} |")

for task, (paper, *variants) in TASKS:
    for guard in variants:
        if (task, guard) not in have:
            continue
        g = have[(task, guard)]
        p = {r["trial"]: r for r in have.get((task, paper), [])}
        cyc = len(g[0]["curve"])
        local = any(r.get("relabelled") for r in g)
        caught = any(r.get("caught") is not None for r in g)
        print(f"\n## {task}, {guard}: every collection\n")
        if guard == variants[-1]:
            print(f"![learning curves, {task}](stable/curves-{task}.png)\n")
        print(f"Return of the held policy after every collection ({guard}); the last columns give the")
        print(f"paper's ({paper}) best and last collection for the same seed, and the held policy's")
        print("greediness multiplier `kappa` and kernel multiplier `beta` after the last collection", end="")
        if local:
            print(",\nwhether its actions are the local LQR ones, and how many support points the local")
            print("models relabelled in the last collection" + (", and whether it carries the catch.\n" if caught else ".\n"))
        else:
            print(".\n")
        extra = (" local | relabelled |" if local else "") + (" catch |" if caught else "")
        print("| seed | " + " | ".join(str(c) for c in range(1, cyc + 1)) +
              f" | {paper} best | {paper} last | kappa | beta |{extra} success |")
        print("| ---: |" + " ---: |" * (cyc + 5 + (2 if local else 0) + (1 if caught else 0)))
        for r in g:
            q = p.get(r["trial"])
            pb = f"{q['final_return']:.1f}" if q else ""
            pl = f"{q['curve'][-1]:.1f}" if q else ""
            kappa = r.get("kappa") or [float("nan")]
            beta = r.get("beta") or [float("nan")]
            cells = ""
            if local:
                held = (r.get("local") or [None])[-1]
                count = (r.get("relabelled") or [None])[-1]
                cells = f" {'yes' if held else 'no'} | {count} |"
            if caught:
                cells += f" {'yes' if (r.get('caught') or [False])[-1] else 'no'} |"
            print(f"| {r['trial']} | " + " | ".join(f"{x:.1f}" for x in r["curve"]) +
                  f" | {pb} | {pl} | {kappa[-1]:g} | {beta[-1]:g} |{cells} {'yes' if r['success'] else 'no'} |")
