"""`lawer.train` on gymnasium environments: the loop's contract (`reset(seed=...)`, `step`,
`terminated` ends the backup, `truncated` does not, every step counted) on an environment
written here, and learning on gymnasium's own Pendulum-v1."""

import gymnasium as gym
import numpy as np
import pytest

import lawer


class Corridor(gym.Env):
    """A point on [-1, 1] pushed by a force in [-1, 1]: reaching either end terminates (a
    terminal state), 25 steps truncate; it records every call it gets."""

    def __init__(self):
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.calls, self.t, self.x = [], 0, 0.0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.calls.append(("reset", seed))
        self.t, self.x = 0, float(self.np_random.uniform(-0.5, 0.5))
        return np.array([self.x], dtype=np.float32), {}

    def step(self, action):
        assert isinstance(action, np.ndarray) and action.dtype == np.float32
        assert self.calls[-1][0] != "done", "stepped after the episode ended"
        self.t += 1
        self.x += 0.2 * float(action[0])
        terminated = abs(self.x) >= 1.0
        truncated = not terminated and self.t >= 25
        self.calls.append(("done" if terminated or truncated else "step", terminated))
        return np.array([np.clip(self.x, -1, 1)], dtype=np.float32), -abs(self.x), terminated, truncated, {}


def test_the_loop_respects_terminated_and_truncated():
    env = Corridor()
    policy, report = lawer.train(
        env, collections=3, episodes=4, steps=40, bandwidth=[20.0, 4.0], iterations=10,
        per_cell=10_000, seed=1, progress=False,
    )
    resets = [c for c in env.calls if c[0] == "reset"]
    assert len(resets) == 12 and len({s for _, s in resets}) == 12, "one distinct seed per episode"
    ended = [c for c in env.calls if c[0] == "done"]
    assert len(ended) == 12, "every episode ran to terminated or truncated (25 < 40 steps)"
    steps = sum(1 for c in env.calls if c[0] != "reset")
    assert report["plant"]["data"] == steps == report["plant_steps"]
    assert report["plant"]["resets"] == 0 and report["plant"]["evaluation"] == 0
    # Terminated episodes end in a terminal transition; truncated ones leave none.
    assert report["terminal_transitions"] == sum(1 for c in ended if c[1])
    assert policy.state_dim == 1 and policy.action_dim == 1
    assert [c["cycle"] for c in report["cycles"]] == [1, 2, 3]


def test_per_cell_zero_keeps_every_transition():
    _, kept = lawer.train(Corridor(), collections=2, episodes=3, steps=30, bandwidth=[20.0, 4.0],
                          iterations=5, per_cell=0, seed=2, progress=False)
    _, thinned = lawer.train(Corridor(), collections=2, episodes=3, steps=30, bandwidth=[20.0, 4.0],
                             iterations=5, per_cell=1, seed=2, progress=False)
    assert kept["cycles"][-1]["transitions"] == kept["plant"]["data"]
    assert 0 < thinned["cycles"][-1]["transitions"] < thinned["plant"]["data"]


def test_hold_repeats_each_exploring_draw_and_is_checked():
    class Recording(Corridor):
        def step(self, action):
            self.calls.append(("action", float(action[0])))
            return super().step(action)

    env = Recording()
    _, report = lawer.train(env, collections=1, episodes=2, steps=30, bandwidth=[20.0, 4.0],
                            iterations=3, hold=5, seed=3, progress=False)
    assert report["hold"] == 5
    episode, actions = [], []
    for c in env.calls:
        if c[0] == "reset" and episode:
            actions.append(episode)
            episode = []
        elif c[0] == "action":
            episode.append(c[1])
    actions.append(episode)
    for ep in actions:
        for t, a in enumerate(ep):
            assert a == ep[t - t % 5], "each draw is held for 5 steps from the episode's start"
    with pytest.raises(ValueError, match="hold"):
        lawer.train(Corridor(), steps=30, hold=0)


def test_the_same_seed_gives_the_same_policy():
    a, _ = lawer.train(Corridor(), collections=2, episodes=3, steps=30, bandwidth=[20.0, 4.0],
                       iterations=5, seed=4, progress=False)
    b, _ = lawer.train(Corridor(), collections=2, episodes=3, steps=30, bandwidth=[20.0, 4.0],
                       iterations=5, seed=4, progress=False)
    assert a.to_bytes() == b.to_bytes()


def test_unsupported_variants_and_spaces_are_refused():
    with pytest.raises(ValueError, match="only 'lawer'"):
        lawer.train(Corridor(), algo="lawer-guard-catch")
    with pytest.raises(ValueError, match="1-D Box"):
        lawer.train(gym.make("CartPole-v1"))


def test_pendulum_v1_swings_up_from_gymnasiums_random_starts():
    """A short run (4,000 steps) already beats a policy that does nothing by a wide margin;
    the full budget's figures (10,000 steps, 5 seeds) are scripts/python/pendulum.py's."""
    env = gym.make("Pendulum-v1")
    policy, report = lawer.train(env, collections=4, episodes=5, seed=0, progress=False)
    assert report["plant_steps"] == 4000

    def mean_return(act, n=20):
        total = 0.0
        for k in range(n):
            obs, _ = env.reset(seed=50_000 + k)
            for _ in range(200):
                obs, r, terminated, truncated, _ = env.step(act(obs))
                total += r
                if terminated or truncated:
                    break
        return total / n

    idle = mean_return(lambda obs: np.zeros(1, dtype=np.float32))
    learnt = mean_return(policy.act)
    assert learnt > idle + 300, (learnt, idle)


def test_auto_kernels_narrow_as_the_data_grow():
    """`bandwidth="auto"` is the first collection's choice narrowed at the local linear rate,
    `D * (N / N_1)^(2 / (S + A + 4))`; `"first"` keeps it; a misspelt mode raises."""
    run = lambda bw: lawer.train(Corridor(), collections=3, episodes=3, steps=30, bandwidth=bw,
                                 iterations=5, per_cell=0, seed=4, progress=False)[1]
    first, auto = run("first"), run("auto")
    assert (first["bandwidth"]["selection"], auto["bandwidth"]["selection"]) == ("first", "first-scaled")
    assert first["cycles"][0]["transitions"] == auto["cycles"][0]["transitions"]
    scale = (auto["plant"]["data"] / auto["cycles"][0]["transitions"]) ** (2 / 6)
    assert scale > 1.1
    for key in ("state", "action"):
        np.testing.assert_allclose(auto["bandwidth"][key], np.array(first["bandwidth"][key]) * scale, rtol=1e-9)
    with pytest.raises(ValueError, match="bandwidth must be"):
        lawer.train(Corridor(), collections=1, episodes=1, steps=5, bandwidth="frist", progress=False)
