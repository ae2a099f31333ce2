"""Bad input raises a Python exception with a clear message, never a crash."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import wisemove


@pytest.mark.parametrize("env_id", ["WiseMove/Intersection-v0", "WiseMove/Stop-v0"])
def test_wrong_action_shape(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    for bad in (np.zeros(3, np.float32), np.zeros((1, 2)), [1.0], "fast", None):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    # a list of two numbers is fine
    env.step([0.0, 0.0])


@pytest.mark.parametrize("env_id", ["WiseMove/Intersection-v0", "WiseMove/Wait-v0"])
def test_nan_and_inf_actions(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="component 0 is NaN"):
        env.step(np.array([np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="component 1 is inf"):
        env.step(np.array([0.0, np.inf]))
    env.step(np.zeros(2, np.float32))  # the env is unharmed


def test_unknown_scenario_field() -> None:
    with pytest.raises(ValueError, match="unknown field `max_stepz`"):
        gym.make("WiseMove/Intersection-v0", max_stepz=3)
    with pytest.raises(ValueError, match="unknown field `max_otherz`"):
        wisemove.OptionEnv("Stop", traffic={"max_otherz": 3})
    with pytest.raises(ValueError, match="dt"):
        wisemove.IntersectionEnv(dt=-1.0)
    with pytest.raises(ValueError, match="scenario file"):
        wisemove.IntersectionEnv(scenario="/no/such/file.json")
    with pytest.raises(ValueError):
        wisemove.IntersectionVectorEnv(2, dt=float("nan"))


def test_unknown_option_and_bad_params() -> None:
    with pytest.raises(ValueError, match="Stopp"):
        wisemove.OptionEnv("Stopp")
    with pytest.raises(ValueError, match="unknown field"):
        wisemove.OptionEnv("Stop", params={"nope": 1})


def test_dicts_handed_to_rust_are_checked_where_they_go_wrong(tmp_path) -> None:
    # the bridge takes dicts: a value JSON has no form for names its place
    with pytest.raises(ValueError, match=r"scenario\.traffic\.max_others: inf is not a finite number"):
        wisemove.IntersectionEnv(traffic={"max_others": float("inf")})
    with pytest.raises(ValueError, match=r"params\.timeouts\.stop: NaN is not a finite number"):
        wisemove.OptionEnv("Stop", params={"timeouts": {"stop": float("nan")}})
    with pytest.raises(ValueError, match=r"config\.gamma: NaN"):
        wisemove.train_low("Stop", tmp_path / "x", steps=10, config={"gamma": float("nan")})
    assert not (tmp_path / "x").exists()
    with pytest.raises(ValueError, match="scenario: expected a dict"):
        wisemove._wisemove.World('{"dt": 0.1}')


def test_malformed_formula_shows_caret_and_span() -> None:
    src = "G(in_stop_region => (in_stop_region U ))"
    with pytest.raises(ValueError) as e:
        wisemove.Monitor(src)
    err = e.value
    assert isinstance(err, wisemove.FormulaError)
    text = str(err)
    assert src in text and "^" in text and "expected" in text
    assert err.span == (38, 39)
    assert err.formula == src
    with pytest.raises(wisemove.FormulaError) as e:
        wisemove.Monitor("G stoped", aps=["stopped", "in_stop_region"])
    assert "stopped" in e.value.suggestions
    assert "did you mean" in str(e.value)
    with pytest.raises(ValueError, match="invalid atomic proposition name"):
        wisemove.Monitor("G a", aps=["a", "U"])


def test_missing_policy_file(tmp_path) -> None:
    h = tmp_path / "h.json"
    h.write_text(
        json.dumps(
            {
                "options": {"KeepLane": {"policy": "programmed"}, "Stop": {"policy": {"learned": "gone.safetensors"}}},
                "high_level": {"policy": "programmed"},
            }
        )
    )
    with pytest.raises(ValueError, match=r"options\.Stop\.policy.*gone\.safetensors"):
        wisemove.Hierarchy(h)
    with pytest.raises(ValueError, match="gone.safetensors"):
        gym.make("WiseMove/HighLevel-v0", hierarchy=str(h))
    corrupt = tmp_path / "bad.safetensors"
    corrupt.write_bytes(b"not a policy")
    h.write_text(h.read_text().replace("gone.safetensors", "bad.safetensors"))
    with pytest.raises(ValueError, match="bad.safetensors"):
        wisemove.Hierarchy(h)
    with pytest.raises(ValueError, match="reading hierarchy file"):
        wisemove.Hierarchy(tmp_path / "missing.json")
    h.write_text('{"options": {}, "high_level": {"policy": "programmed"}, "extra": 1}')
    with pytest.raises(ValueError, match="extra"):
        wisemove.Hierarchy(h)


def test_wrong_state_and_bad_high_level_actions() -> None:
    env = wisemove.HighLevelEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="out of range"):
        env.step(9)
    with pytest.raises(ValueError):
        env.step("KeepLane")
    with pytest.raises(ValueError):
        env.step(1.5)
    opt = wisemove.OptionEnv("Stop")
    with pytest.raises(RuntimeError, match="reset"):
        opt.step(np.zeros(2, np.float32))
    with pytest.raises(gym.error.Error, match="Seed"):
        wisemove.IntersectionEnv().reset(seed=-1)
    with pytest.raises(ValueError, match="seed"):
        wisemove.IntersectionEnv().reset(seed=2**64)


def test_bad_evaluation_and_training_arguments(tmp_path) -> None:
    h = wisemove.Hierarchy()
    with pytest.raises(ValueError, match="episodes"):
        h.evaluate(episodes=0)
    with pytest.raises(ValueError, match="mcts_exploration: must be finite"):
        h.evaluate(episodes=1, mcts_iterations=10, mcts_exploration=-1.0)
    with pytest.raises(ValueError, match="Stopp"):
        wisemove.train_low("Stopp", tmp_path / "x", steps=10)
    with pytest.raises(ValueError, match="unknown field"):
        wisemove.train_low("Stop", tmp_path / "y", steps=10, config={"gama": 0.9})
    with pytest.raises(ValueError, match="no checkpoint"):
        wisemove.train_low(resume=tmp_path / "nothing")
    with pytest.raises(ValueError, match="hierarchy file"):
        wisemove.train_high(tmp_path / "missing.json", tmp_path / "z", steps=10)
    # a hierarchy whose policy file is corrupt is refused before the run's folder is made
    (tmp_path / "w.safetensors").write_bytes(b"garbage")
    bad = tmp_path / "bad.json"
    bad.write_text('{"options": {"Stop": {"policy": {"learned": "w.safetensors"}}}, "high_level": {"policy": "programmed"}}')
    with pytest.raises(ValueError, match="w.safetensors"):
        wisemove.train_high(bad, tmp_path / "high", steps=10)
    assert not (tmp_path / "high").exists()


def test_training_runs_are_checked_as_the_cli_checks_them(tmp_path) -> None:
    # one definition of a run's checks (LowRun::check, HighRun::check): sizes the
    # machine cannot hold are refused before any work, from Python as from the CLI
    with pytest.raises(ValueError, match="buffer_size"):
        wisemove.train_low("Stop", tmp_path / "a", steps=10, config={"buffer_size": 10**12})
    with pytest.raises(ValueError, match="validation_episodes=0"):
        wisemove.train_low("Stop", tmp_path / "b", steps=10, validations=2, validation_episodes=0)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
