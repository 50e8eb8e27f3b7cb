#!/usr/bin/env python3
"""A log that lawer did not make, with terminal states: gymnasium's MountainCarContinuous-v0
(its dynamics, reward and starts; `terminated` at the flag) driven by random forces held for
10 steps, written as a CSV, fitted by `lawer fit` as a custom system (no task knowledge,
the default export choice), and flown back in gymnasium by the runtime (lawer.Policy):
from the log's own starts (what the offline estimate estimates) and from 100 held-out
starts. docs/batch.md, "The offline estimate".

    python scripts/foreign/mountaincar.py OUT_DIR [--episodes 20] [--seeds 0,1] [--lawer target/release/lawer]

Needs gymnasium, numpy and the lawer Python package (pip install ./python).
"""

import argparse
import json
import pathlib
import subprocess

import gymnasium as gym
import numpy as np

import lawer


def write_log(path: pathlib.Path, episodes: int) -> list:
    env = gym.make("MountainCarContinuous-v0")
    rng = np.random.default_rng(0)
    rows, returns = [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=5000 + ep)
        total = 0.0
        for t in range(999):
            if t % 10 == 0:
                a = float(np.clip(rng.normal(0.0, 1.0), -1.0, 1.0))
            nxt, r, terminated, truncated, _ = env.step(np.array([a], dtype=np.float32))
            rows.append((float(obs[0]), float(obs[1]), a, float(r), float(nxt[0]), float(nxt[1]), int(terminated)))
            total += r
            obs = nxt
            if terminated or truncated:
                break
        returns.append(total)
    with open(path, "w") as f:
        f.write("s0,s1,a0,reward,next_s0,next_s1,done\n")
        for r in rows:
            f.write(",".join(repr(x) for x in r[:6]) + f",{r[6]}\n")
    print(f"{len(rows)} transitions, {sum(r[6] for r in rows)} terminal of {episodes} episodes, "
          f"behaviour's mean return {np.mean(returns):.2f}")
    return returns


def fly(policy: "lawer.Policy", base: int, n: int) -> float:
    env = gym.make("MountainCarContinuous-v0")
    total = 0.0
    for k in range(n):
        obs, _ = env.reset(seed=base + k)
        while True:
            obs, r, terminated, truncated, _ = env.step(policy.act(obs.astype(np.float32)))
            total += r
            if terminated or truncated:
                break
    return total / n


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seeds", default="0,1", help="thinning seeds of lawer fit")
    p.add_argument("--lawer", default="target/release/lawer")
    args = p.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = out / "mountaincar.csv"
    write_log(log, args.episodes)
    for seed in args.seeds.split(","):
        d = out / f"fit-{seed}"
        done = subprocess.run([args.lawer, "fit", "--data", str(log), "--state-dims", "2",
                               "--action-bounds=-1:1", "--seed", seed, "--out", str(d), "--json"],
                              check=True, capture_output=True, text=True)
        rep = json.loads(done.stdout)
        e, c = rep["offline_estimate"], rep["offline_choice"]
        policy = lawer.Policy.load(str(d / "policy.lawer"))
        print(json.dumps(dict(
            seed=int(seed), kept=rep["transitions_kept"], fit_seconds=round(rep["fit_seconds"], 1),
            estimate=round(e["value"], 2), interval=[round(x, 2) for x in e["interval"]], horizon=e["horizon"],
            exported=c["exported"], candidate=[c["kappa"], c["beta"]],
            confirmation=c["confirmation"] and [round(x, 2) for x in c["confirmation"]],
            log_starts=round(fly(policy, 5000, args.episodes), 2), held_out=round(fly(policy, 1_000_000, 100), 2))),
            flush=True)


if __name__ == "__main__":
    main()
