"""Every environment passes Gymnasium's checker; spaces, info, overrides, rendering."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wisemove


@pytest.mark.parametrize("env_id", wisemove.ENV_IDS)
def test_check_env_passes(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        # the unbounded observation Box and the physical-unit action Box are
        # deliberate; they only warn
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
    env.close()


def test_registered_ids() -> None:
    for env_id in wisemove.ENV_IDS:
        assert env_id in gym.envs.registration.registry
    assert len(wisemove.ENV_IDS) == 8


def test_every_world_is_registered_from_its_rust_definition() -> None:
    assert wisemove.WORLDS == [
        ("simple_intersection", "WiseMove/Intersection-v0"),
        ("two_way_stop", "WiseMove/TwoWayStop-v0"),
    ]
    assert wisemove.DEFAULT_WORLD == "simple_intersection"
    for world, gym_id in wisemove.WORLDS:
        assert gym_id in wisemove.ENV_IDS
        spec = gym.spec(gym_id)
        assert spec.kwargs == ({} if world == wisemove.DEFAULT_WORLD else {"world": world})
        env = gym.make(gym_id)
        assert env.unwrapped.world.scenario["world"] == world
        env.close()


def test_intersection_info_and_reward_follow_the_world() -> None:
    env = gym.make("WiseMove/Intersection-v0")
    obs, info = env.reset(seed=3)
    assert obs.shape == (82,) and obs.dtype == np.float32
    assert set(info) >= {"outcome", "reason", "aps", "verdicts", "fired", "step"}
    assert info["outcome"] is None and info["step"] == 0
    assert set(info["verdicts"]) == {
        "stop_in_stop_region",
        "stop_before_intersection",
        "priority_at_intersection",
        "stay_on_road",
        "drive_forward",
        "speed_limit",
    }
    assert all(a in wisemove.AP_NAMES for a in info["aps"])
    done, n = False, 0
    while not done:
        obs, reward, terminated, truncated, info = env.step(np.array([2.0, 0.0], np.float32))
        done = terminated or truncated
        n += 1
    # full throttle: over the speed limit or through the stop region, a violation
    assert info["outcome"] in {"violation", "collision", "success", "timeout"}
    assert terminated != truncated
    assert truncated == (info["outcome"] == "timeout")
    assert info["step"] == n
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(2, np.float32))


def test_scenario_overrides_as_keywords() -> None:
    env = gym.make("WiseMove/Intersection-v0", traffic={"min_others": 0, "max_others": 0})
    obs, _ = env.reset(seed=1)
    present = [i for i, n in enumerate(wisemove.OBSERVATION_NAMES) if n.endswith("_present")]
    assert not obs[present].any()
    env6 = gym.make("WiseMove/Intersection-v0", traffic={"min_others": 6, "max_others": 6})
    obs6, _ = env6.reset(seed=1)
    assert obs6[present].sum() >= 1
    short = gym.make("WiseMove/Intersection-v0", max_steps=5)
    short.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, info = short.step(np.zeros(2, np.float32))
    assert truncated and not terminated and info["outcome"] == "timeout"


def test_scenario_file_and_dict(tmp_path) -> None:
    f = tmp_path / "sc.json"
    f.write_text('{"max_steps": 7}')
    env = wisemove.IntersectionEnv(scenario=f)
    assert env.world.scenario["max_steps"] == 7
    env = wisemove.IntersectionEnv(scenario={"max_steps": 9}, dt=0.05)
    scenario = env.world.scenario
    assert scenario["max_steps"] == 9 and scenario["dt"] == 0.05
    assert scenario == json.loads(wisemove.scenario_json(json.dumps({"max_steps": 9, "dt": 0.05})))


def test_rgb_array_frames() -> None:
    for env_id in ("WiseMove/Intersection-v0", "WiseMove/Stop-v0", "WiseMove/HighLevel-v0"):
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.shape[1] == 624  # the default 100 m roads at 6 px/m
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3


def test_option_env_additional_ltl_switch() -> None:
    on = gym.make("WiseMove/Follow-v0")
    off = gym.make("WiseMove/Follow-v0", additional_ltl=False)
    assert on.unwrapped.world.additional_ltl and not off.unwrapped.world.additional_ltl
    env = gym.make("WiseMove/Stop-v0")
    obs, _ = env.reset(seed=4)
    done = False
    while not done:
        obs, r, terminated, truncated, info = env.step(np.array([-1.0, 0.0], np.float32))
        done = terminated or truncated
    assert info["termination"] is not None and isinstance(info["success"], bool)
    assert truncated == (info["termination"] == "timeout")


def test_only_wait_sees_the_way_is_clear_flag() -> None:
    names = wisemove.OPTION_OBSERVATION_NAMES
    assert len(names) == len(wisemove.OBSERVATION_NAMES)
    slot = names.index("ego_way_is_clear")
    assert wisemove.OBSERVATION_NAMES[slot] == "ego_acceleration"
    seen: dict[str, set[float]] = {"Wait": set(), "Stop": set()}
    for option, values in seen.items():
        env = gym.make(f"WiseMove/{option}-v0")
        for seed in range(5):
            obs, info = env.reset(seed=seed)
            done = False
            while not done:
                clear = "way_is_clear" in info["aps"]
                values.add(float(obs[slot]))
                if option == "Wait":
                    assert obs[slot] == float(clear), (seed, info["step"])
                # hold still: Wait's starts wait for traffic to clear
                obs, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0], np.float32))
                done = terminated or truncated
    assert seen["Wait"] == {0.0, 1.0} and seen["Stop"] == {0.0}


def test_high_level_mask_and_steps() -> None:
    env = gym.make("WiseMove/HighLevel-v0")
    obs, info = env.reset(seed=5)
    mask = env.unwrapped.action_masks()
    assert mask.dtype == bool and mask.shape == (5,) and mask[0]
    assert (info["action_mask"].astype(bool) == mask).all()
    h = wisemove.Hierarchy()
    steps = 0
    done = False
    while not done:
        a = h.act(env.unwrapped)
        assert env.unwrapped.action_masks()[a]
        obs, r, terminated, truncated, info = env.step(a)
        done = terminated or truncated
        steps += 1
    assert info["outcome"] in {"success", "violation", "collision", "timeout"}
    assert steps >= 2


def test_high_level_masked_action_terminates_or_raises() -> None:
    env = wisemove.HighLevelEnv()
    env.reset(seed=5)
    masked = [i for i, m in enumerate(env.action_masks()) if not m]
    assert masked, "Wait is not available at the start"
    _, r, terminated, truncated, info = env.step(masked[0])
    assert terminated and not truncated and info["masked_action"]
    assert info["outcome"] == "violation" and r == env.world.violation_reward
    strict = wisemove.HighLevelEnv(masked_action="raise")
    strict.reset(seed=5)
    with pytest.raises(ValueError, match="masked"):
        strict.step(masked[0])


def test_the_high_level_mask_leaves_out_the_shields_vetoes() -> None:
    """An agent that always takes the first allowed option (KeepLane whenever it may)
    fails without the shield; with it, the mask leaves out the unsafe choices."""

    def run(shield: bool) -> int:
        env = wisemove.HighLevelEnv(shield=shield)
        successes = 0
        for seed in range(8):
            _, info = env.reset(seed=500 + seed)
            plain = wisemove.HighLevelEnv()
            plain.reset(seed=500 + seed)
            assert not (env.action_masks() & ~plain.action_masks()).any()  # a subset
            done = False
            while not done:
                mask = env.action_masks()
                assert mask.any()
                _, _, terminated, truncated, info = env.step(int(np.flatnonzero(mask)[0]))
                done = terminated or truncated
            successes += int(info["success"])
        return successes

    plain = run(False)
    shielded = run(True)
    assert plain <= 1, plain
    assert shielded >= plain + 4, (plain, shielded)
