#!/usr/bin/env python3
"""Prints docs/plant.md from the trial files of scripts/plant.sh (argument: their folder)."""
import glob
import json
import math
import os
import statistics as st
import sys

from curves import max_fall

out = sys.argv[1]
CLEAN = [("pendulum", ["lawer", "lawer-safe"]),
         ("puddle-2d", ["lawer-auto", "lawer-safe-auto", "lawer-safe-lq-auto"]),
         ("puddle-3d", ["lawer-auto", "lawer-safe-lq-auto"])]
NOISY = [("pendulum", ["lawer", "lawer-guard", "lawer-safe"])]


def trials(cond, task, algo, seeds=range(1, 11)):
    """The trial files of `algo` whose seed is in `seeds` (trial K uses seed K)."""
    files = glob.glob(os.path.join(out, cond, task, algo, "trial-*.json"))
    rs = [json.load(open(f)) for f in files]
    return sorted((r for r in rs if r["trial"] in seeds), key=lambda r: r["trial"])


CONFIRM = range(11, 21)


def learning(p):
    return p["data"] + p["evaluation"] + p["probes"]


def row(cond, task, algo, rs, base, label=None):
    last = [r["curve"][-1] for r in rs]
    best = [r["final_return"] for r in rs]
    cyc = len(rs[0]["curve"])
    fall = f"{100 * max(max_fall(r['curve']) for r in rs):.1f}%" if cyc > 10 else "n/a"
    held = [r["held_out"][-1] for r in rs if r.get("held_out")]
    held = f"{st.mean(held):.2f}" if held else "-"
    hfall = [max_fall(r["held_out"]) for r in rs if r.get("held_out")]
    hfall = f"{100 * max(hfall):.1f}%" if hfall and cyc > 10 else "n/a"
    steps = st.mean(learning(r["plant"]) for r in rs)
    report = st.mean(r["plant"]["report"] for r in rs)
    resets = st.mean(r["plant"]["resets"] for r in rs)
    secs = st.mean(r["learning_seconds"] for r in rs)
    ratio = tratio = "-"
    if base:
        ratio = f"{steps / st.mean(learning(r['plant']) for r in base):.2f}x"
        tratio = f"{secs / st.mean(r['learning_seconds'] for r in base):.2f}x"
    seeds = f"{rs[0]['trial']}-{rs[-1]['trial']}"
    return (f"| {cond} | {label or task} | {algo} | {seeds} | {cyc} | {st.median(best):.2f} | "
            f"**{st.median(last):.2f}** | {min(last):.2f} | {fall} | "
            f"{sum(r['success'] for r in rs)}/{len(rs)} | {held} | {hfall} | {steps:,.0f} | {ratio} | "
            f"{report:,.0f} | {resets:.0f} | {secs:.1f} | {tratio} |")


print("# Learning on a plant: every step counted, policies chosen without the plant\n")
print("`bash scripts/plant.sh` regenerates this page (the trial files stay in `out/plant/`;")
print("about 2.5 hours on 2 cores). Every trial runs `lawer experiment` (trial K uses seed K),")
print("two at a time, one thread each. Columns as in docs/stable.md; besides them:\n")
print("- **held-out (last)**: the mean, over trials, of the held policy's mean exploration-free")
print("  return after the last collection from the held-out starts (20 per collection noise-free,")
print("  100 under noise; `trainer/src/starts.rs` `held_out_starts`, a stream of their own that no")
print("  selection sees; the same starts every collection, and under noise the same noise, since")
print("  it is a function of seed, state and action: a held policy that is not replaced scores the")
print("  same again, so this is one fixed test set per seed, not a fresh sample each collection).")
print("  Their episodes are counted as **report** steps and never influence learning. Held-out")
print("  starts are random task starts, much easier than the pendulum's hanging-down fixed start.")
print("- **held-out fall after 10**: the largest drop of that mean below its best so far over")
print("  collections 11 on, relative, worst over seeds.")
print("- **plant steps**: per trial, the steps learning cost (data entering the history, the one")
print("  evaluation episode per collection, probes such as the kernel choice's exploring")
print("  episodes), from the ledger of `trainer/src/plant.rs`; **x paper** is that over the paper's")
print("  LAWER of the same task and condition. **resets**: times the plant was set to a state that")
print("  is not a task start.")
print("- **learning s**: wall seconds per trial of learning (collections, FQI, selection; not the")
print("  reporting), and **x paper** the same ratio against the paper's LAWER on the same seeds. The")
print("  algorithms of one `lawer experiment` call run one after the other, so machine load can")
print("  differ between them; the noisy `lawer-guard` trials ran in a call of their own.")
print("- **seeds**: 1-10 as in docs/stable.md; the `lawer-safe` thresholds (16 replicates, the 10%")
print("  quantile, the 5% robustness slack, the support threshold) were set looking at seeds 1-8,")
print("  so the **confirmation** rows (seeds 11-20) are the ones no choice was tuned on.")
print("- Under noise, **last collection** and **fall after 10** are single noisy episodes from a")
print("  jittered fixed start (a different jitter each collection): read the held-out columns.\n")
print("## How `lawer-safe` chooses without the plant\n")
print("After every collection and FQI run (`trainer/src/safe.rs`), the candidates are the guard's")
print("eq. 15 policies (greediness `kappa`, kernel multiplier `beta`; for `lawer-safe-lq` also with")
print("the local LQR relabelling of `trainer/src/lq.rs`, for `lawer-safe-catch` also with each catch")
print("law fitted to the history near the set point). Each is scored by its return over an episode")
print("from the fixed start in a model of the plant made of the history (`trainer/src/offline/`:")
print("eq. 13's smoother over the logged state changes and rewards; where the data's joint kernel")
print("mass near `(s, pi(s))` is below one datum's, or where the model takes the episode from an")
print("allowed state into one the task forbids (a puddle: `Task::forbidden`, what a success must")
print("avoid), every remaining step scores the history's worst reward; an episode that starts in a")
print("puddle is not failed for being there, only if it enters one again after leaving). The best")
print("replaces the held policy only if it scores")
print("higher than the held policy on the same history, the 10% quantile of 16 paired")
print("Poisson-bootstrap differences is positive, and its offline mean from the 8 other fixed")
print("starts is at most 5% worse. The collections run")
print("the newest FQI run's stochastic policy, so the data are the paper's. No candidate episode,")
print("no probe, no reset: the plant steps are the paper's, which the ledger test")
print("(`trainer/tests/ledger.rs`) asserts.\n")
print("## What each learner asks of the plant\n")
print("| learner | plant steps per collection (pendulum) | resets | chooses its policy with | a physical plant can run it |")
print("| --- | ---: | ---: | --- | --- |")
print("| `lawer` (the paper's) | 1,500 data + 150 evaluation | 0 | nothing: every FQI run's policy | yes |")
print("| `lawer-safe`, `lawer-safe-lq` | 1,500 data + 150 evaluation (the paper's) | 0 | offline scores on the history (`trainer/src/safe.rs`) | yes |")
print("| `lawer-guard` | 1,500 data + 150 + one noise-free episode per candidate (18) + 9-start tests | 0 | the candidates' returns on the plant | simulator only: it needs free, noise-free re-evaluation |")
print("| `lawer-guard-lq` | the guard's, with 36 candidates | 0 | the same | simulator only |")
print("| `lawer-guard-catch` | the guard-lq's + 100 probes near the upright + the catch candidates' episode tails | 100 + one per restarted tail | the same | simulator only: probes with chosen velocities near an unstable state, episodes restarted mid-way |")
print("\nThe measured counts are in the tables below (the guard's under noise). `--bandwidth auto`'s")
print("exploring episodes start from task starts and are counted as probes. `--held-out` and")
print("`--diagnose` are reporting only; on a physical plant they too would be episodes to run, and")
print("held-out starts need the plant set to random task starts.\n")
print("## Results\n")
print("| condition | task | algorithm | seeds | collections | final (median) | last collection (median) | last collection (worst) | fall after 10 (worst) | success | held-out (last) | held-out fall after 10 (worst) | plant steps | x paper | report steps | resets | learning s | x paper |")
print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for cond, groups in (("clean", CLEAN), ("noisy", NOISY)):
    for task, algos in groups:
        for seeds in (range(1, 11), CONFIRM):
            base = trials(cond, task, algos[0], seeds)
            for algo in algos:
                rs = trials(cond, task, algo, seeds)
                if rs:
                    label = task if seeds.start == 1 else f"{task} (confirmation)"
                    print(row(cond, task, algo, rs, base[: len(rs)], label))

print("\n## Noisy pendulum: the held policy's held-out mean, collection by collection\n")
print("`--plant-noise 0.02` adds Gaussian torque noise of 2% of the bound to every applied action")
print("(the transition records the commanded one) and `--start-jitter 0.05` jitters every start's")
print("angle by Gaussian noise of standard deviation 0.05 rad; both are deterministic per seed. A policy's return is the mean of")
print("its 100 held-out noisy episodes. **Worst fall** is, over seeds, the largest drop of that")
print("mean below its best so far after collection 10, relative; **seeds within 3%** counts the")
print("seeds whose fall stays at most 3%.\n")
print("| algorithm | trials | held-out after 10 (median) | held-out last (median) | held-out last (worst) | worst fall after 10 | seeds within 3% | plant steps x paper |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for task, algos in NOISY:
    base = trials("noisy", task, algos[0])
    for algo in algos:
        rs = trials("noisy", task, algo)
        if not rs:
            continue
        falls = [max_fall(r["held_out"]) for r in rs]
        ratio = st.mean(learning(r["plant"]) for r in rs) / st.mean(learning(r["plant"]) for r in base[:len(rs)])
        print(f"| {algo} | {len(rs)} | {st.median(r['held_out'][9] for r in rs):.2f} | "
              f"{st.median(r['held_out'][-1] for r in rs):.2f} | {min(r['held_out'][-1] for r in rs):.2f} | "
              f"{100 * max(falls):.1f}% | {sum(f <= 0.03 for f in falls)}/{len(rs)} | {ratio:.2f}x |")
    for algo in algos:
        rs = trials("noisy", task, algo)
        if not rs:
            continue
        cyc = len(rs[0]["held_out"])
        print(f"\n### {algo}: held-out mean after every collection\n")
        print("| seed | " + " | ".join(str(i) for i in range(1, cyc + 1)) + " | fall after 10 |")
        print("| ---: | " + " | ".join("---:" for _ in range(cyc)) + " | ---: |")
        for r in rs:
            print(f"| {r['trial']} | " + " | ".join(f"{x:.1f}" for x in r["held_out"]) +
                  f" | {100 * max_fall(r['held_out']):.1f}% |")

print("\n## Diagnostic: do the offline scores rank the candidates as the plant does?\n")
print("With `--diagnose`, every candidate of every collection is also run from the fixed start on")
print("the plant (reporting only). Per collection: Spearman's rank correlation of the offline")
print("scores with those returns, and the **regret**, the truly best candidate's return less the")
print("return of the best-scored one (0: the offline choice was the plant's; when the acceptance")
print("test then keeps the held policy, the regret is of the candidate, not of what is held).\n")
print("| task | algorithm | collections (seeds 1-20) | rank correlation (median) | rank correlation (quartiles) | regret (median) | regret (mean) | regret 0 in |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
for cond, groups in (("clean", CLEAN),):
    for task, algos in groups:
        for algo in algos:
            rs = [r for r in trials(cond, task, algo, range(1, 21)) if r.get("diagnosis")]
            pairs = [p for r in rs for p in r["diagnosis"]]
            if not pairs:
                continue
            rho = sorted(p[0] for p in pairs if p[0] is not None and not math.isnan(p[0]))
            reg = [p[1] for p in pairs]
            q = st.quantiles(rho, n=4) if len(rho) > 1 else [math.nan] * 3
            zero = sum(x <= 1e-9 for x in reg)
            print(f"| {task} | {algo} | {len(pairs)} | {st.median(rho):.2f} | {q[0]:.2f} .. {q[2]:.2f} | "
                  f"{st.median(reg):.2f} | {st.mean(reg):.2f} | {zero}/{len(reg)} |")
