"""`lawer.fit` is `lawer fit`: the same bytes, the same checks, nothing lost on bad input."""

import json

import numpy as np
import pytest

import lawer
from conftest import damped_log, run_cli

ARGS = dict(action_low=[-2.0], action_high=[2.0], bandwidth=[4.0, 4.0, 1.0], iterations=15)


def test_fit_from_arrays_gives_the_cli_bytes(tmp_path, lawer_bin):
    log = damped_log()
    np.savez(tmp_path / "log.npz", **log)
    out = tmp_path / "cli"
    done = run_cli(
        lawer_bin, "fit", "--data", tmp_path / "log.npz", "--state-dims", 2,
        "--action-bounds=-2:2", "--bandwidth", "4,4,1", "--iterations", 15, "--out", out, "--json",
    )
    assert done.returncode == 0, done.stderr
    cli = (out / "policy.lawer").read_bytes()
    policy, report = lawer.fit(**log, **ARGS, return_report=True)
    assert policy.to_bytes() == cli
    # The dict form with the d3rlpy/Minari names (Minari's `terminations` too) is the same fit.
    minari = {k if k != "terminals" else "terminations": v for k, v in log.items()}
    assert lawer.fit(minari, **ARGS).to_bytes() == cli
    cli_report = json.loads((out / "report.json").read_text())
    assert report["data_sha256"] == cli_report["data_sha256"]
    assert report["offline_estimate"]["value"] == pytest.approx(cli_report["offline_estimate"]["value"])
    assert report["transitions"] == len(log["rewards"])


def test_choose_offline_is_the_cli_s_choice(tmp_path, lawer_bin):
    log = damped_log()
    np.savez(tmp_path / "log.npz", **log)
    out = tmp_path / "cli"
    done = run_cli(
        lawer_bin, "fit", "--data", tmp_path / "log.npz", "--state-dims", 2,
        "--action-bounds=-2:2", "--bandwidth", "4,4,1", "--iterations", 15, "--choose", "offline",
        "--out", out, "--json",
    )
    assert done.returncode == 0, done.stderr
    policy, report = lawer.fit(**log, **ARGS, choose="offline", return_report=True)
    assert policy.to_bytes() == (out / "policy.lawer").read_bytes()
    assert report["offline_choice"] == json.loads(done.stdout)["offline_choice"]
    assert "choose=offline" in policy.info()["identity"]["settings"]
    with pytest.raises(ValueError, match="choose"):
        lawer.fit(**log, **ARGS, choose="best")


def test_a_policy_saved_in_python_loads_in_inspect_and_back(tmp_path, lawer_bin):
    policy = lawer.fit(**damped_log(), **ARGS)
    path = tmp_path / "p.lawer"
    policy.save(path)
    done = run_cli(lawer_bin, "inspect", path, "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert (summary["state_dim"], summary["action_dim"]) == (2, 1)
    assert summary == policy.info()
    for source in (path, str(path), path.read_bytes()):
        assert lawer.Policy.load(source).to_bytes() == policy.to_bytes()


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.update(actions=np.zeros((len(d["rewards"]), 2))), "actions has shape"),
        (lambda d: d["rewards"].__setitem__(7, np.nan), "rewards[7, 0] = NaN is not finite"),
        (lambda d: d["actions"].__setitem__((3, 0), 2.5), "outside the bounds"),
        (lambda d: d.update(terminals=np.full(len(d["rewards"]), 0.5)), "must be 0 or 1"),
        (lambda d: d.update(next_observations=d["next_observations"][:-1]), "rows"),
    ],
)
def test_bad_arrays_raise_value_error_and_lose_nothing(tmp_path, change, message):
    log = damped_log()
    change(log)
    before = {k: v.copy() for k, v in log.items()}
    keep = tmp_path / "kept.lawer"
    keep.write_bytes(b"a file that was there")
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        lawer.fit(**log, **ARGS)
    for k, v in before.items():
        np.testing.assert_array_equal(log[k], v)
    assert keep.read_bytes() == b"a file that was there"


def test_bad_settings_raise_the_commands_messages():
    log = damped_log()
    with pytest.raises(ValueError, match="angle"):
        lawer.fit(**log, **{**ARGS, "angle_dims": [2]})
    with pytest.raises(ValueError, match="gamma"):
        lawer.fit(**log, **ARGS, gamma=1.5)
    with pytest.raises(ValueError, match="missing arrays: terminals"):
        lawer.fit({k: v for k, v in log.items() if k != "terminals"}, **ARGS)


def test_a_failed_save_keeps_the_file_that_was_there(tmp_path):
    policy = lawer.fit(**damped_log(), **ARGS)
    target = tmp_path / "no-such-dir" / "p.lawer"
    with pytest.raises(RuntimeError, match="cannot write"):
        policy.save(target)
    there = tmp_path / "there.lawer"
    there.write_bytes(b"old")
    policy.save(there)
    assert there.read_bytes() == policy.to_bytes()
    assert not [p for p in tmp_path.iterdir() if p.name not in ("there.lawer",)]
