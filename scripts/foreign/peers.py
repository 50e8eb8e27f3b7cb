#!/usr/bin/env python3
"""The batch peers of issue 38, fitted to a foreign pendulum log and flown on the foreign plant.

    python3 scripts/foreign/peers.py extratrees LOG.csv OUT.json [--seed N]
    python3 scripts/foreign/peers.py iql LOG.csv OUT.json [--seed N] [--steps 20000]
    python3 scripts/foreign/peers.py lawer SNAPSHOT OUT.json --starts LOG.starts.csv

- `extratrees`: tree-based batch fitted Q iteration (Ernst, Geurts & Wehenkel 2005) with
  scikit-learn's ExtraTreesRegressor (50 trees, all features per split, leaves of 2), 11
  torques over [-5, 5], 100 iterations, gamma 0.99; the greedy policy over the 11 torques.
- `iql`: implicit Q-learning (Kostrikov et al. 2021) with d3rlpy's `IQLConfig()` defaults,
  20,000 gradient steps on the CPU; actions scaled to [-1, 1] by d3rlpy's MinMaxActionScaler
  with the bounds (its networks squash to [-1, 1]); episodes end where a row's state is not
  the previous row's next state; the policy's deterministic action.
- `lawer`: a lawer snapshot through the `lawer` Python package (the runtime's `f32`
  evaluation, what the firmware computes), for the same evaluator as the peers.

Every policy is flown on the plant of scripts/foreign/pendulum.py (its own integrator, not
lawer's) exploration-free for 150 steps from three sets of starts: the log's own episode
starts (`--starts`, default LOG with `.csv` replaced by `.starts.csv`), 100 random starts
(theta uniform, at rest, seed 7 of Python's `random`) and the bottom at rest. The peers see
the log's columns as they are (theta wrapped to [-pi, pi), omega, u), as lawer does.
Prints and writes one JSON object: training seconds (the fit alone), the returns.
"""

import argparse
import csv
import json
import math
import os
import random
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pendulum as plant  # noqa: E402  (the foreign plant: its step, bounds, reward)

GAMMA, TORQUES, ITERATIONS = 0.99, 11, 100


def read_log(path):
    """Arrays (observations, actions, rewards, next_observations, terminals) of a log."""
    import numpy as np

    with open(path) as f:
        rows = list(csv.DictReader(f))
    col = lambda k: np.array([float(r[k]) for r in rows])
    obs = np.stack([col("theta"), col("omega")], axis=1)
    nxt = np.stack([col("next_theta"), col("next_omega")], axis=1)
    return obs, col("u")[:, None], col("reward"), nxt, col("terminal") > 0.5


def episode_ends(obs, nxt, terminals):
    """Whether each row ends its episode: the next row does not start at its next state."""
    import numpy as np

    ends = np.ones(len(obs), dtype=bool)
    ends[:-1] = ~np.all(np.isclose(nxt[:-1], obs[1:], rtol=0.0, atol=1e-12), axis=1)
    return ends | terminals


def starts_of(path):
    with open(path) as f:
        return [(float(r["theta"]), float(r["omega"])) for r in csv.DictReader(f)]


def episodes(act, starts):
    """Every start's exploration-free return, flown in lockstep: `act` maps an (N, 2) array
    of states to N torques, once per step for all episodes."""
    import numpy as np

    states = [list(s) for s in starts]
    totals = [0.0] * len(states)
    for _ in range(plant.STEPS):
        torques = act(np.array(states, dtype=float))
        for k, (th, om) in enumerate(states):
            u = plant.clip(float(torques[k]))
            totals[k] += -th * th - plant.C2 * u * u
            states[k] = list(plant.step(th, om, u))
    return totals


def fly(act, log_starts):
    rng = random.Random(7)
    rand = [(plant.wrap(-math.pi + 2 * math.pi * rng.random()), 0.0) for _ in range(100)]
    returns = episodes(act, rand)
    m = sum(returns) / len(returns)
    se = math.sqrt(sum((r - m) ** 2 for r in returns) / (len(returns) - 1) / len(returns))
    logged = episodes(act, log_starts)
    return {
        "log_starts": sum(logged) / len(logged),
        "random_100": m,
        "random_100_se": se,
        "bottom": episodes(act, [(plant.wrap(math.pi), 0.0)])[0],
    }


def extratrees(log, seed):
    import numpy as np
    from sklearn.ensemble import ExtraTreesRegressor

    obs, act, rew, nxt, term = log
    torques = np.linspace(-plant.U_MAX, plant.U_MAX, TORQUES)
    x = np.hstack([obs, act])
    nx = np.vstack([np.hstack([nxt, np.full((len(nxt), 1), u)]) for u in torques])
    t0 = time.perf_counter()
    model = None
    for _ in range(ITERATIONS):
        if model is None:
            target = rew
        else:
            q = model.predict(nx).reshape(TORQUES, len(nxt)).max(axis=0)
            target = rew + GAMMA * np.where(term, 0.0, q)
        model = ExtraTreesRegressor(n_estimators=50, max_features=None, min_samples_split=2,
                                    random_state=seed, n_jobs=-1).fit(x, target)
    seconds = time.perf_counter() - t0
    model.set_params(n_jobs=1)  # summing the trees in one order: the same actions every run

    def policy(states):
        grid = np.vstack([np.hstack([states, np.full((len(states), 1), u)]) for u in torques])
        q = model.predict(grid).reshape(TORQUES, len(states))
        return torques[np.argmax(q, axis=0)]

    return policy, seconds


def iql(log, seed, steps):
    import d3rlpy
    import numpy as np

    obs, act, rew, nxt, term = log
    ends = episode_ends(obs, nxt, term)
    data = d3rlpy.dataset.MDPDataset(
        observations=obs.astype(np.float32), actions=act.astype(np.float32),
        rewards=rew.astype(np.float32), terminals=term.astype(np.float32),
        timeouts=(ends & ~term).astype(np.float32))
    d3rlpy.seed(seed)
    scaler = d3rlpy.preprocessing.MinMaxActionScaler(
        minimum=np.array([-plant.U_MAX]), maximum=np.array([plant.U_MAX]))
    algo = d3rlpy.algos.IQLConfig(gamma=GAMMA, action_scaler=scaler).create(device=False)
    t0 = time.perf_counter()
    algo.fit(data, n_steps=steps, n_steps_per_epoch=steps, show_progress=False,
             logger_adapter=d3rlpy.logging.NoopAdapterFactory())
    seconds = time.perf_counter() - t0

    def policy(states):
        return algo.predict(states.astype(np.float32))[:, 0]

    return policy, seconds


def lawer_policy(path):
    import lawer
    import numpy as np

    p = lawer.Policy.load(path)
    return lambda states: p.act(states)[:, 0]


def main():
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    a.add_argument("learner", choices=["extratrees", "iql", "lawer"])
    a.add_argument("input", help="the log (extratrees, iql) or the snapshot (lawer)")
    a.add_argument("out")
    a.add_argument("--seed", type=int, default=0)
    a.add_argument("--steps", type=int, default=20000, help="IQL's gradient steps")
    a.add_argument("--starts", help="the log's episode starts (default LOG.starts.csv)")
    args = a.parse_args()
    starts = args.starts or args.input[: -len(".csv")] + ".starts.csv"
    if args.learner == "lawer":
        policy, seconds = lawer_policy(args.input), None
    elif args.learner == "extratrees":
        policy, seconds = extratrees(read_log(args.input), args.seed)
    else:
        policy, seconds = iql(read_log(args.input), args.seed, args.steps)
    result = {"learner": args.learner, "seed": args.seed, "train_seconds": seconds,
              **fly(policy, starts_of(starts))}
    text = json.dumps(result)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text + "\n")
    os.replace(tmp, args.out)
    print(text)


if __name__ == "__main__":
    main()
