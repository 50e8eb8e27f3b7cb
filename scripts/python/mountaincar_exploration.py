#!/usr/bin/env python3
"""How often lawer's first collection can reach MountainCarContinuous-v0's flag: episodes of the
initial policy's exploration (eq. 15 with no data: mean 0, std sigma_init = half the action
range, i.i.d. per step, clipped to [-1, 1]) from gymnasium's own starts, against episodes
that hold each sampled action for K steps (temporally correlated noise of the same
marginal). Counts the episodes that terminate (reach the flag) within 999 steps; no
learning involved (docs/python.md).

    python scripts/python/mountaincar_exploration.py [--episodes 400] [--seed 0]
"""
import argparse

import gymnasium as gym
import numpy as np

p = argparse.ArgumentParser()
p.add_argument("--episodes", type=int, default=400)
p.add_argument("--seed", type=int, default=0)
args = p.parse_args()
env = gym.make("MountainCarContinuous-v0")
rng = np.random.default_rng(args.seed)
for hold in (1, 10, 50):
    reached = 0
    for e in range(args.episodes):
        env.reset(seed=args.seed * 100_000 + e)
        a = 0.0
        for t in range(999):
            if t % hold == 0:
                a = float(np.clip(rng.normal(0.0, 1.0), -1.0, 1.0))
            _, _, terminated, truncated, _ = env.step(np.array([a], dtype=np.float32))
            if terminated or truncated:
                break
        reached += int(terminated)
    print(f"action held {hold:>2} steps: {reached} of {args.episodes} episodes reach the flag "
          f"({100 * reached / args.episodes:.1f}%)", flush=True)
