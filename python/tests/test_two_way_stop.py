"""The second world from Python: its environments pass Gymnasium's checker, the
option and high-level environments take ``world=``, and its hierarchy evaluates as
the CLI does."""

from __future__ import annotations

import json
import subprocess
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wisemove
from conftest import ROOT, cli_binary


@pytest.mark.parametrize(
    "env_id",
    [
        "WiseMove/TwoWayStop-v0",
        *(f"WiseMove/{name}-v0" for name in wisemove.OPTION_NAMES),
        "WiseMove/HighLevel-v0",
    ],
)
def test_check_env_passes_on_the_two_way_stop(env_id: str) -> None:
    env = gym.make(env_id, world="two_way_stop")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
    env.close()


def test_the_world_runs_with_its_own_aps_and_rules() -> None:
    env = gym.make("WiseMove/TwoWayStop-v0")
    obs, info = env.reset(seed=3)
    assert obs.shape == (len(wisemove.OBSERVATION_NAMES),)
    assert "yield_to_major_road" in info["verdicts"]
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(np.array([2.0, 0.0], dtype=np.float32))
    # full throttle through the stop region breaks a rule of this world
    assert info["outcome"] == "violation"
    env.close()
    with pytest.raises(ValueError, match="gap"):
        gym.make("WiseMove/Intersection-v0", gap={"time_margin": 1.0})
    with pytest.raises(ValueError, match="roundabout"):
        gym.make("WiseMove/Intersection-v0", world="roundabout")


def test_the_option_environment_takes_the_worlds_specification() -> None:
    env = gym.make("WiseMove/Wait-v0", world="two_way_stop")
    env.reset(seed=1)
    spec = json.loads(wisemove.Spec(str(ROOT / "configs/two_way_stop/options.json")).json())
    assert "gap_is_safe" in spec["options"]["Wait"]["precondition"]
    env.close()
    # the two-way stop's specification names an AP the all-way stop lacks
    with pytest.raises(ValueError, match="gap_is_safe"):
        gym.make("WiseMove/Wait-v0", spec=str(ROOT / "configs/two_way_stop/options.json"))


def test_the_programmed_hierarchy_evaluates_as_the_cli_does(tmp_path) -> None:
    path = ROOT / "configs/two_way_stop/programmed.json"
    report = wisemove.Hierarchy(str(path)).evaluate(episodes=50, seed=7)
    assert report["success"] >= 94.0, report
    binary = cli_binary()
    if binary is None:
        pytest.skip("the wisemove binary is not built")
    out = tmp_path / "r.json"
    subprocess.run(
        [binary, "evaluate", "--hierarchy", str(path), "--episodes", "50", "--seed", "7",
         "--json", str(out)],
        check=True,
        capture_output=True,
    )
    cli = json.loads(out.read_text())
    for key in ("success", "violation", "collision", "timeout", "mean_steps"):
        assert report[key] == cli[key], key


def test_the_vector_environment_steps_the_second_world() -> None:
    venv = gym.make_vec(
        "WiseMove/TwoWayStop-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    obs, _ = venv.reset(seed=0)
    assert obs.shape[0] == 4
    for _ in range(20):
        obs, *_ = venv.step(np.zeros((4, 2), dtype=np.float32))
    venv.close()
