"""lawer: LAWER (fitted Q-iteration by advantage-weighted regression) from Python.

Fit a policy to logged transitions (``fit``), train one online on a gymnasium environment
(``train``), and evaluate snapshots with the runtime that microcontrollers run
(``Policy``). Everything is the Rust crates' code: ``fit`` is ``lawer fit``, ``train`` the
trainer's online loop, ``Policy.evaluate`` the ``lawer-runtime`` evaluation (``f32``, or
fixed point for a quantized snapshot). See docs/python.md.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _lawer
from ._lawer import Policy, __version__

__all__ = ["Policy", "fit", "train", "__version__"]

# The d3rlpy/Minari array names, as `lawer fit` reads them from an .npz.
_ARRAYS = ("observations", "actions", "rewards", "next_observations", "terminals")


def _number(x: float) -> str:
    return repr(float(x))


def fit(
    observations: Union[np.ndarray, Mapping[str, Any]],
    actions: Optional[np.ndarray] = None,
    rewards: Optional[np.ndarray] = None,
    next_observations: Optional[np.ndarray] = None,
    terminals: Optional[np.ndarray] = None,
    *,
    action_low: Sequence[float],
    action_high: Sequence[float],
    angle_dims: Sequence[int] = (),
    bandwidth: Union[str, Sequence[float]] = "auto",
    iterations: Optional[int] = None,
    gamma: Optional[float] = None,
    tau: Optional[float] = None,
    per_cell: Union[int, str] = 4,
    seed: int = 0,
    estimate: bool = True,
    choose: str = "offline",
    name: str = "arrays",
    return_report: bool = False,
) -> Union[Policy, Tuple[Policy, dict]]:
    """Fits LAWER to logged transitions: ``lawer fit`` on arrays, with its defaults and
    checks, giving the same snapshot bytes as the command on an ``.npz`` of the same arrays.

    ``observations`` ``(N, S)``, ``actions`` ``(N, A)``, ``rewards`` ``(N,)``,
    ``next_observations`` ``(N, S)``, ``terminals`` ``(N,)`` (bool or 0/1); or one mapping
    with those d3rlpy/Minari names (Minari's ``terminations`` too). ``bandwidth`` is
    ``"auto"`` (leave-one-out choice) or the ``S + A`` kernel diagonals; ``iterations``
    defaults to 100, ``gamma`` to 0.99, ``per_cell`` to 4 (``0`` keeps everything,
    ``"auto"`` thins only over the memory budget). ``choose="offline"`` (the default, as
    ``lawer fit``'s for a custom system) exports the eq. 15 candidate that the data's model
    rates best, from cloning the logged actions to greedier than the fit, where a second
    model confirms it; ``"fitted"`` the FQI run's policy (the paper's). Bad arrays
    raise ``ValueError`` with the command's message. With ``return_report`` the
    ``report.json`` dict comes too.
    """
    if isinstance(observations, Mapping):
        given = dict(observations)
        if "terminals" not in given and "terminations" in given:
            given["terminals"] = given["terminations"]
    else:
        given = dict(zip(_ARRAYS, (observations, actions, rewards, next_observations, terminals)))
    missing = [k for k in _ARRAYS if given.get(k) is None]
    if missing:
        raise ValueError(f"missing arrays: {', '.join(missing)} (d3rlpy/Minari names)")
    arrays = {}
    for k in _ARRAYS:
        try:
            arrays[k] = np.ascontiguousarray(np.asarray(given[k]), dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"{k} is not a numeric array: {e}") from None
    obs = arrays["observations"]
    if obs.ndim not in (1, 2):
        raise ValueError(f"observations has shape {obs.shape}, expected (N, S)")
    state_dims = 1 if obs.ndim == 1 else obs.shape[1]
    low, high = list(np.atleast_1d(action_low)), list(np.atleast_1d(action_high))
    if len(low) != len(high):
        raise ValueError(f"action_low has {len(low)} values, action_high {len(high)}")
    argv = ["--data", name, "--state-dims", str(state_dims)]
    argv.append("--action-bounds=" + ",".join(f"{_number(l)}:{_number(h)}" for l, h in zip(low, high)))
    if len(angle_dims):
        argv += ["--angle-dims", ",".join(str(int(k)) for k in angle_dims)]
    if isinstance(bandwidth, str):
        argv += ["--bandwidth", bandwidth]
    else:
        argv += ["--bandwidth", ",".join(_number(x) for x in bandwidth)]
    if iterations is not None:
        argv += ["--iterations", str(int(iterations))]
    if gamma is not None:
        argv += ["--gamma", _number(gamma)]
    if tau is not None:
        argv += ["--tau", _number(tau)]
    argv += ["--per-cell", str(per_cell), "--seed", str(int(seed))]
    if not estimate:
        argv.append("--no-estimate")
    argv += ["--choose", str(choose)]
    policy, report = _lawer.fit(arrays, argv)
    return (policy, json.loads(report)) if return_report else policy


# `bandwidth` modes of `train` and the kernel selection each names in the extension.
_SELECTIONS = {"auto": "first-scaled", "first": "first", "doubling": "doubling"}


def train(
    env: Any,
    *,
    collections: int = 10,
    episodes: int = 5,
    steps: Optional[int] = None,
    algo: str = "lawer",
    bandwidth: Union[str, Sequence[float]] = "auto",
    angle_dims: Sequence[int] = (),
    iterations: int = 100,
    gamma: float = 0.99,
    tau: Optional[float] = None,
    evaluation_episodes: int = 0,
    export: str = "offline",
    per_cell: int = 4,
    hold: int = 1,
    seed: int = 0,
    progress: bool = True,
) -> Tuple[Policy, dict]:
    """Trains LAWER online on a ``gymnasium.Env`` with ``Box`` observation and action spaces.

    Each of ``collections`` collections runs ``episodes`` episodes with the stochastic
    policy (``reset(seed=...)``, then ``step`` until ``terminated``, ``truncated`` or
    ``steps`` steps; ``terminated`` ends the Bellman backup, ``truncated`` does not), then
    FQI by AWR refits the policy on the history. ``steps`` defaults to the environment's
    ``spec.max_episode_steps``. ``bandwidth="auto"`` chooses the kernels by leave-one-out
    error on the first collection's data and narrows them as the data grow, at a local linear
    regression's rate (each ``D`` times ``(N / N_1)^(2 / (S + A + 4))``); ``"first"`` keeps
    the first choice as it is; ``"doubling"`` chooses again whenever the history has
    doubled; S + A numbers give them. The history forgets locally, keeping ``per_cell``
    transitions per cell of half a kernel width (``0`` keeps every one, up to 12,000).
    ``hold`` (beyond the paper) applies each exploring draw for that many steps: correlated
    noise that reaches sparse goals per-step noise does not (docs/python.md). With ``evaluation_episodes`` each collection's policy is also flown
    exploration-free that many times (steps counted) and the best is returned, otherwise the
    last. Returns the policy and the report: learning curve, plant steps, seconds. Only
    ``algo="lawer"`` runs on an environment: the guard variants need resets to chosen states.
    """
    if export not in ("offline", "last"):
        raise ValueError(f"export must be 'offline' or 'last', got {export!r}")
    if algo != "lawer":
        raise ValueError(
            f"algo {algo!r} does not run on an environment: of lawer's variants only 'lawer' "
            "needs nothing but reset() and step() (the guard and catch variants restart the "
            "plant from chosen states; lawer-safe needs the task's start states)"
        )
    obs_space, act_space = env.observation_space, env.action_space
    for name, space in (("observation", obs_space), ("action", act_space)):
        if not hasattr(space, "low") or len(getattr(space, "shape", ()) or ()) != 1:
            raise ValueError(f"the {name} space must be a 1-D Box, got {space}")
    low = np.asarray(act_space.low, dtype=np.float64)
    high = np.asarray(act_space.high, dtype=np.float64)
    if steps is None:
        spec = getattr(env, "spec", None)
        steps = getattr(spec, "max_episode_steps", None)
        if steps is None:
            raise ValueError("give steps: the environment has no spec.max_episode_steps")
    if isinstance(bandwidth, str):
        if bandwidth not in _SELECTIONS:
            raise ValueError(
                f"bandwidth must be 'auto', 'first', 'doubling' or S + A numbers, got {bandwidth!r}"
            )
        widths = None
    else:
        widths = [float(x) for x in bandwidth]
    policy, report = _lawer.train(
        env,
        state_dim=int(obs_space.shape[0]),
        action_low=list(low),
        action_high=list(high),
        f32_actions=np.dtype(act_space.dtype) == np.float32,
        angle_dims=[int(k) for k in angle_dims],
        gamma=float(gamma),
        bandwidth=widths,
        selection=_SELECTIONS[bandwidth] if widths is None else "first",
        collections=int(collections),
        episodes=int(episodes),
        steps=int(steps),
        iterations=int(iterations),
        tau=None if tau is None else float(tau),
        evaluation_episodes=int(evaluation_episodes),
        offline_choice=export == "offline",
        per_cell=int(per_cell),
        hold=int(hold),
        seed=int(seed),
        progress=bool(progress),
    )
    return policy, json.loads(report)
