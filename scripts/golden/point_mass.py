#!/usr/bin/env python3
"""A log of a system none of lawer's tasks is: a point mass on a plane (x, y, vx, vy) pushed by
two forces in [-1, 1], driven to the origin; random actions from random starts. Standard
library only. Writes CSV with the columns `lawer fit --state x,y,vx,vy --action fx,fy` reads.

    python3 scripts/golden/point_mass.py OUT.csv [--episodes 40] [--steps 50] [--seed 7]
"""
import argparse
import random

p = argparse.ArgumentParser()
p.add_argument("out")
p.add_argument("--episodes", type=int, default=40)
p.add_argument("--steps", type=int, default=50)
p.add_argument("--seed", type=int, default=7)
args = p.parse_args()
rng = random.Random(args.seed)
dt = 0.1
rows = ["x,y,vx,vy,fx,fy,reward,next_x,next_y,next_vx,next_vy,terminal"]
for _ in range(args.episodes):
    s = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)]
    for _ in range(args.steps):
        f = [rng.uniform(-1, 1), rng.uniform(-1, 1)]
        x, y, vx, vy = s
        vx2, vy2 = 0.98 * vx + dt * f[0], 0.98 * vy + dt * f[1]
        n = [x + dt * vx2, y + dt * vy2, vx2, vy2]
        r = -(x * x + y * y) - 0.1 * (vx * vx + vy * vy) - 0.01 * (f[0] ** 2 + f[1] ** 2)
        rows.append(",".join(f"{v:.6f}" for v in s + f + [r] + n) + ",0")
        s = n
with open(args.out, "w") as fh:
    fh.write("\n".join(rows) + "\n")
