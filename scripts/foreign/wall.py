#!/usr/bin/env python3
"""A log whose goal depends on the action, for the thinning's terminal rows (docs/batch.md,
"Terminal rows and the thinning"): a 1-D point `x' = min(1, x + 0.05 a + noise)` in [-1, 1]
against a wall at x = 1, -1 per step, 60 steps; the episode ends (terminal) only on a push
a > 0.9 at the wall. Behaviour: Gaussian actions (mean 0.3, sd 0.5) held for 5 steps, starts
uniform in [0.6, 1]. The rows crowd the cells at the wall, where most of them do not end.
Written as a CSV, fitted by `lawer fit` with every default at several thinning seeds, and
flown back in the same numpy plant from the log's starts and from 100 others.

    python scripts/foreign/wall.py OUT_DIR [--episodes 60] [--log-seed 0] [--seeds 0,1,2] [--lawer target/release/lawer]

Needs numpy and the lawer Python package (pip install ./python).
"""

import argparse
import json
import pathlib
import subprocess

import numpy as np

import lawer

STEPS = 60


def step(x: float, a: float, rng) -> tuple:
    n = min(1.0, x + 0.05 * a + rng.normal(0.0, 0.002))
    return max(-1.0, n), -1.0, bool(n >= 1.0 and a > 0.9)


def write_log(path: pathlib.Path, episodes: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    rows, starts = [], []
    for _ in range(episodes):
        x = rng.uniform(0.6, 1.0)
        starts.append(x)
        for t in range(STEPS):
            if t % 5 == 0:
                a = float(np.clip(rng.normal(0.3, 0.5), -1.0, 1.0))
            n, r, done = step(x, a, rng)
            rows.append((x, a, r, n, int(done)))
            x = n
            if done:
                break
    with open(path, "w") as f:
        f.write("s0,a0,reward,next_s0,done\n")
        f.writelines(f"{x!r},{a!r},{r!r},{n!r},{d}\n" for x, a, r, n, d in rows)
    print(f"{len(rows)} transitions, {sum(r[4] for r in rows)} terminal of {episodes} episodes")
    return starts


def fly(policy: "lawer.Policy", starts: list, seed: int) -> float:
    rng = np.random.default_rng(seed)
    total = 0.0
    for x in starts:
        for _ in range(STEPS):
            x, r, done = step(x, float(policy.act(np.array([x], np.float32))[0]), rng)
            total += r
            if done:
                break
    return total / len(starts)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out")
    p.add_argument("--episodes", type=int, default=60)
    p.add_argument("--log-seed", type=int, default=0)
    p.add_argument("--seeds", default="0,1,2", help="thinning seeds of lawer fit")
    p.add_argument("--lawer", default="target/release/lawer")
    args = p.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = out / f"wall-{args.log_seed}.csv"
    starts = write_log(log, args.episodes, args.log_seed)
    held = list(np.random.default_rng(77).uniform(0.6, 1.0, 100))
    for seed in args.seeds.split(","):
        d = out / f"fit-{args.log_seed}-{seed}"
        done = subprocess.run([args.lawer, "fit", "--data", str(log), "--state-dims", "1",
                               "--action-bounds=-1:1", "--seed", seed, "--out", str(d), "--json"],
                              check=True, capture_output=True, text=True)
        rep = json.loads(done.stdout)
        e = rep["offline_estimate"]
        policy = lawer.Policy.load(str(d / "policy.lawer"))
        print(json.dumps(dict(
            seed=int(seed), kept=rep["transitions_kept"],
            terminal_rows_kept=[rep.get("terminal_rows_kept"), rep.get("terminal_rows")],
            estimate=round(e["value"], 2), interval=[round(x, 2) for x in e["interval"]],
            log_starts=round(fly(policy, starts, 1), 2), held_out=round(fly(policy, held, 2), 2))),
            flush=True)


if __name__ == "__main__":
    main()
