#!/usr/bin/env python3
"""lawer.train on a gymnasium environment: steps, seconds and the learnt policy's mean return
over 100 seeded random starts that no training episode used (docs/python.md).

    python scripts/python/gym_bench.py Pendulum-v1 --seeds 0,1,2,3,4
    python scripts/python/gym_bench.py MountainCarContinuous-v0 --hold 10
    python scripts/python/gym_bench.py Pendulum-v1 --seeds 300,301 --starts 50 --eval-base 10000 --bandwidth first

Prints one line per seed and a Markdown table; `--json FILE` writes the figures. The
evaluation starts are reset(seed=EVAL_BASE + k), k < --starts (EVAL_BASE 1_000_000 unless
--eval-base says); training resets use seeds the trainer derives from --seeds (mixed 64-bit
values), so no evaluation start is a training one.
"""

import argparse
import json
import statistics
import time

import gymnasium as gym
import numpy as np

import lawer


def mean_return(env, act, starts: int, base: int = 1_000_000) -> float:
    total = 0.0
    for k in range(starts):
        obs, _ = env.reset(seed=base + k)
        while True:
            obs, r, terminated, truncated, _ = env.step(act(obs))
            total += r
            if terminated or truncated:
                break
    return total / starts


def bare_step_seconds(env, steps: int = 5000, repeats: int = 5) -> float:
    """Seconds per env.step with the action space's own samples, from a Python loop: the
    environment's cost without lawer (the fastest of `repeats` runs: the machine is noisy,
    and the overhead is the difference of two timings)."""
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        best = min(best, (time.perf_counter() - t) / steps)
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("env")
    p.add_argument("--seeds", default="0,1,2,3,4")
    p.add_argument("--collections", type=int, default=10)
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--steps", type=int, default=None)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--starts", type=int, default=100)
    p.add_argument("--eval-base", type=int, default=1_000_000,
                   help="evaluation starts are reset(seed=EVAL_BASE + k); 10000 for the tuning seeds of docs/python.md")
    p.add_argument("--bandwidth", default="auto", help="auto (chosen on the first collection, narrowed as the data grow), first (not narrowed), doubling, or S+A numbers")
    p.add_argument("--hold", type=int, default=1, help="steps each exploring action is held (1: the paper's per-step noise)")
    p.add_argument("--env-kwargs", default="{}", help='JSON keyword arguments of gym.make, e.g. \'{"g": 9.81}\'')
    p.add_argument("--json", default=None)
    args = p.parse_args()
    kwargs = json.loads(args.env_kwargs)
    make = lambda: gym.make(args.env, **kwargs)
    env = make()
    bare = bare_step_seconds(env)
    rows = []
    for seed in [int(s) for s in args.seeds.split(",")]:
        t = time.perf_counter()
        policy, report = lawer.train(
            make(), collections=args.collections, episodes=args.episodes,
            steps=args.steps, gamma=args.gamma, seed=seed, progress=False, hold=args.hold,
            bandwidth=args.bandwidth if args.bandwidth in ("auto", "first", "doubling")
            else [float(x) for x in args.bandwidth.split(",")],
        )
        seconds = time.perf_counter() - t
        steps = report["plant_steps"]
        bare = min(bare, bare_step_seconds(env))
        overhead = report["environment_seconds"] / steps - bare
        ret = mean_return(make(), policy.act, args.starts, args.eval_base)
        row = dict(seed=seed, env_steps=steps, resets=report["plant"]["resets"],
                   train_seconds=round(seconds, 1),
                   env_seconds=round(report["environment_seconds"], 2),
                   overhead_us_per_step=round(1e6 * overhead, 1),
                   exported_cycle=report["exported_cycle"],
                   best_exploring_return=round(max(c["exploring_return"] for c in report["cycles"]), 1),
                   support_points=report["support_points"],
                   snapshot_bytes=report["snapshot_bytes"],
                   mean_return=round(ret, 1))
        print(json.dumps(row), flush=True)
        rows.append(row)
    bare = min(bare, bare_step_seconds(env))
    for r in rows:
        r["overhead_us_per_step"] = round(1e6 * (r["env_seconds"] / r["env_steps"] - bare), 1)
    rets = [r["mean_return"] for r in rows]
    print(f"\n{args.env}: {args.collections} collections x {args.episodes} episodes, gamma {args.gamma}, "
          f"kernels {args.bandwidth}, actions held {args.hold} steps; "
          f"bare env.step {1e6 * bare:.1f} us; mean return over {args.starts} held-out starts from seed {args.eval_base}\n")
    print("| seed | env steps | train s | env s | overhead us/step | exported | best exploring | M | bytes | mean return |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['seed']} | {r['env_steps']} | {r['train_seconds']} | {r['env_seconds']} | "
              f"{r['overhead_us_per_step']} | {r['exported_cycle']} | {r['best_exploring_return']} | {r['support_points']} | "
              f"{r['snapshot_bytes']} | {r['mean_return']} |")
    if args.env.startswith("Pendulum"):  # issue 39's bar, and a run that never swung up
        print(f"\n{sum(x >= -170 for x in rets)} of {len(rets)} at or above -170, "
              f"{sum(x < -300 for x in rets)} below -300")
    print(f"median {statistics.median(rets):.1f}, worst {min(rets):.1f}, mean {np.mean(rets):.1f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(env=args.env, args=vars(args), bare_step_us=1e6 * bare, rows=rows), f, indent=2)


if __name__ == "__main__":
    main()
