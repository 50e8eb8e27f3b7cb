"""`Policy` evaluates through lawer-runtime: the fixture's golden vectors (the trainer's f64
evaluation) within the runtime's f32 and fixed-point tolerances."""

import json

import numpy as np
import pytest

import lawer


def golden(fixtures, name="pendulum.golden.json"):
    g = json.loads((fixtures / name).read_text())
    states = np.array(g["states"])
    rows = lambda key: np.array(g[key]).reshape(len(states), -1)  # noqa: E731
    return states, rows("mean"), rows("std"), np.array(g["kernel_weight"])


def test_evaluate_matches_the_trainers_golden_vectors(fixtures):
    policy = lawer.Policy.load(fixtures / "pendulum.lawer")
    states, mean, std, weight = golden(fixtures)
    m, s, w = policy.evaluate(states)
    assert m.dtype == np.float32 and m.shape == mean.shape and w.shape == (len(states),)
    np.testing.assert_allclose(m, mean, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(s, std, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(w, weight, rtol=1e-3)
    one = policy.evaluate(states[0])
    assert one[0].shape == (1,) and one[2] == pytest.approx(w[0])
    np.testing.assert_array_equal(policy.act(states), m)
    np.testing.assert_array_equal(policy.act(states[3]), m[3])


def test_quantized_and_compacted_policies_stay_close(fixtures):
    policy = lawer.Policy.load(fixtures / "pendulum.lawer")
    states, mean, _, _ = golden(fixtures)
    span = 10.0  # the pendulum's action range, [-5, 5]
    fixed = policy.quantize()
    assert fixed.quantized and not policy.quantized
    # The fixed-point path's own tolerance (tests/tests/quantized.rs): 0.2% of the range.
    assert np.max(np.abs(fixed.act(states)[:, 0] - mean[:, 0])) <= 2e-3 * span
    small = policy.compact(64)
    assert small.info()["support_points"] <= 64 < policy.info()["support_points"]
    assert policy.compact(64, quantize=True).quantized
    with pytest.raises(ValueError, match="already fixed point"):
        fixed.quantize()


def test_sample_is_the_gaussian_clipped_and_seeded(fixtures):
    policy = lawer.Policy.load(fixtures / "pendulum.lawer")
    states = np.repeat(golden(fixtures)[0][:1], 4000, axis=0)
    a = policy.sample(states, np.random.default_rng(5))
    b = policy.sample(states, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    mean, std, _ = policy.evaluate(states[:1])
    assert np.all((a >= -5) & (a <= 5))
    assert abs(a.mean() - mean[0, 0]) < 4 * std[0, 0] / np.sqrt(4000) + 0.05
    assert policy.sample(states[0]).shape == (1,)


def test_bad_observations_and_bytes_raise_value_error(fixtures):
    policy = lawer.Policy.load(fixtures / "pendulum.lawer")
    with pytest.raises(ValueError, match="columns"):
        policy.evaluate(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="not finite"):
        policy.act(np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="not a lawer snapshot"):
        lawer.Policy.load(b"not a snapshot")
    broken = bytearray(policy.to_bytes())
    broken[len(broken) // 2] ^= 0xFF
    with pytest.raises(ValueError):
        lawer.Policy.load(bytes(broken))
