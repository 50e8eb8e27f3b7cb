"""Shared fixtures: the repository's paths and the `lawer` command line the Python face is
checked against (built by `cargo build -p lawer-trainer`; `LAWER_BIN` overrides)."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def lawer_bin() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("LAWER_BIN", ROOT / "target" / "debug" / "lawer"))
    if not path.exists():
        pytest.fail(f"{path} is missing: build it with `cargo build -p lawer-trainer` or set LAWER_BIN")
    return path


@pytest.fixture(scope="session")
def fixtures() -> pathlib.Path:
    return ROOT / "fixtures"


def run_cli(lawer_bin, *args) -> subprocess.CompletedProcess:
    return subprocess.run([str(lawer_bin), *map(str, args)], capture_output=True, text=True)


def damped_log(n_episodes: int = 12, steps: int = 40, seed: int = 3) -> dict:
    """Transitions of a damped point mass pushed by a bounded force (written here, apart from
    the learner), rewarded for staying near the origin; the d3rlpy/Minari array names."""
    rng = np.random.default_rng(seed)
    obs, act, rew, nxt, term = [], [], [], [], []
    for _ in range(n_episodes):
        s = rng.uniform(-1.0, 1.0, size=2)
        for _ in range(steps):
            a = rng.uniform(-2.0, 2.0, size=1)
            x, v = s
            v2 = 0.95 * v + 0.1 * a[0]
            s2 = np.array([x + 0.1 * v2, v2])
            obs.append(s), act.append(a), rew.append(-(x * x) - 0.1 * v * v), nxt.append(s2)
            term.append(False)
            s = s2
    return {
        "observations": np.array(obs),
        "actions": np.array(act),
        "rewards": np.array(rew),
        "next_observations": np.array(nxt),
        "terminals": np.array(term),
    }
