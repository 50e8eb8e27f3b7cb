#!/usr/bin/env python3
"""Foreign pendulum logs: transitions that lawer's own code did not make.

A pendulum written apart from the learner (the system of docs/design.md, `0.5 m l^2 theta''
= m g sin(theta) + u`, m = l = 1, g = 9.81, theta the deviation from upright, u in [-5, 5],
r = -theta^2 - 0.005 u^2, 150 steps of 0.05 s), integrated by its own code: five RK4
sub-steps of 0.01 s (lawer's plant takes one RK4 step of 0.05 s), in plain Python with no
dependency. Each behaviour policy below writes one CSV whose columns are renamed and
reordered (`next_omega,u,theta,reward,next_theta,omega,terminal`: fit it with `--state
theta,omega --action u`), and a file of its episodes' start states (`NAME.starts.csv`,
columns theta,omega) to fly the fitted policy from.

    python3 scripts/foreign/pendulum.py OUT_DIR [--seed N] [--only NAME,..] [--scale F]

Behaviours (episodes of 150 steps; starts uniform in theta at rest unless said):
  good      energy pumping and a linear catch, Gaussian torque noise sd 1.0, 100 episodes
  mediocre  narrow noise (sd 0.3) around a weak pump with a late, soft catch, 60 episodes
  random    uniform random torques, 100 episodes
  mixture   half the episodes uniform random, half energy pumping with noise sd 1.5, 100
  expert    20 episodes of a strong swing-up-and-catch with small noise (sd 0.2), all from
            the bottom at rest (3,000 transitions)
"""

import argparse
import math
import os
import random
import sys

G, DT, SUBSTEPS, U_MAX, C2, STEPS = 9.81, 0.05, 5, 5.0, 0.005, 150
E_UP = G  # energy 0.25 omega^2 + g cos(theta) upright at rest


def wrap(x):
    return (x + math.pi) % (2.0 * math.pi) - math.pi


def deriv(th, om, u):
    return om, 2.0 * (G * math.sin(th) + u)


def step(th, om, u):
    """One control period: five RK4 sub-steps of 0.01 s with u held."""
    h = DT / SUBSTEPS
    for _ in range(SUBSTEPS):
        k1 = deriv(th, om, u)
        k2 = deriv(th + 0.5 * h * k1[0], om + 0.5 * h * k1[1], u)
        k3 = deriv(th + 0.5 * h * k2[0], om + 0.5 * h * k2[1], u)
        k4 = deriv(th + h * k3[0], om + h * k3[1], u)
        th += h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        om += h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return wrap(th), om


def clip(u):
    return max(-U_MAX, min(U_MAX, u))


def energy(th, om):
    return 0.25 * om * om + G * math.cos(th)


def pump(th, om, gain):
    """Energy pumping: dE/dt = omega u, so push along omega while E is short of upright."""
    return clip(gain * (E_UP - energy(th, om)) * om)


def catch(th, om):
    """A linear catch about upright (theta'' = 2 (g theta + u), u = -20 theta - 5 omega)."""
    return clip(-20.0 * th - 5.0 * om)


def good(th, om):
    return catch(th, om) if abs(th) < 0.6 else pump(th, om, 2.0)


def weak(th, om):
    return clip(-4.0 * th - 1.0 * om) if abs(th) < 0.3 else pump(th, om, 0.3)


def strong(th, om):
    if abs(th) < 0.7 and abs(E_UP - energy(th, om)) < 4.0:
        return catch(th, om)
    return U_MAX if (E_UP - energy(th, om)) * om >= 0 else -U_MAX


def episodes(name, rng, scale):
    """(start, controller, noise sd) for every episode of behaviour `name`."""
    bottom = (wrap(math.pi), 0.0)
    uniform = lambda: (wrap(-math.pi + 2 * math.pi * rng.random()), 0.0)
    rand_u = lambda th, om: rng.uniform(-U_MAX, U_MAX)
    n = lambda k: max(1, round(k * scale))
    if name == "good":
        return [(uniform(), good, 1.0) for _ in range(n(100))]
    if name == "mediocre":
        return [(uniform(), weak, 0.3) for _ in range(n(60))]
    if name == "random":
        return [(uniform(), rand_u, 0.0) for _ in range(n(100))]
    if name == "mixture":
        k = n(100)
        pumped = lambda th, om: pump(th, om, 2.0)
        return [(uniform(), rand_u if i % 2 == 0 else pumped, 0.0 if i % 2 == 0 else 1.5)
                for i in range(k)]
    if name == "expert":
        return [(bottom, strong, 0.2) for _ in range(n(20))]
    raise SystemExit(f"unknown behaviour {name}")


BEHAVIOURS = ["good", "mediocre", "random", "mixture", "expert"]
HEADER = "next_omega,u,theta,reward,next_theta,omega,terminal"


def write(path, lines):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def generate(name, out, seed, scale):
    rng = random.Random(f"{name}-{seed}")
    rows, starts, returns = [HEADER], ["theta,omega"], []
    for (th, om), controller, sd in episodes(name, rng, scale):
        starts.append(f"{th!r},{om!r}")
        total = 0.0
        for _ in range(STEPS):
            u = clip(controller(th, om) + (rng.gauss(0.0, sd) if sd > 0 else 0.0))
            r = -th * th - C2 * u * u
            nth, nom = step(th, om, u)
            rows.append(f"{nom!r},{u!r},{th!r},{r!r},{nth!r},{om!r},0")
            total += r
            th, om = nth, nom
        returns.append(total)
    write(os.path.join(out, f"{name}.csv"), rows)
    write(os.path.join(out, f"{name}.starts.csv"), starts)
    mean = sum(returns) / len(returns)
    print(f"{name}: {len(rows) - 1} transitions, {len(returns)} episodes, "
          f"behaviour's mean return {mean:.2f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--only", default=",".join(BEHAVIOURS))
    p.add_argument("--scale", type=float, default=1.0,
                   help="multiply every behaviour's episode count (tests use a fraction)")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    for name in a.only.split(","):
        generate(name, a.out, a.seed, a.scale)


if __name__ == "__main__":
    sys.exit(main())
