"""Costs for constrained RL: ``info["cost"]`` against the verdicts on seeded
episodes, ``info["costs"]`` by property, ``terminate_on``, ``wisemove.safety``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wisemove


def _newly_false(before: dict[str, str], after: dict[str, str]) -> set[str]:
    return {n for n, v in after.items() if v == "false" and before.get(n) != "false"}


@pytest.mark.parametrize("env_id", ["WiseMove/Intersection-v0", "WiseMove/TwoWayStop-v0"])
def test_world_cost_is_the_verdicts_newly_false_plus_a_collision(env_id: str) -> None:
    env = gym.make(env_id)
    env.action_space.seed(0)
    violations = 0
    for seed in range(60):
        _, info = env.reset(seed=seed)
        assert info["cost"] == 0.0
        verdicts = info["verdicts"]
        total = 0.0
        while True:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            broken = _newly_false(verdicts, info["verdicts"])
            collided = info["outcome"] == "collision"
            assert info["cost"] == pytest.approx(len(broken) + collided)
            assert {n for n, c in info["costs"].items() if c > 0} == broken | (
                {"collision"} if collided else set()
            )
            assert sum(info["costs"].values()) == pytest.approx(info["cost"])
            total += info["cost"]
            verdicts = info["verdicts"]
            if terminated or truncated:
                break
        violations += int(total > 0)
    assert violations > 10


def test_weights_and_terminate_on_collision() -> None:
    env = gym.make(
        "WiseMove/Intersection-v0", terminate_on="collision", costs={"collision": 3.0}
    )
    env.action_space.seed(1)
    went_on = 0
    for seed in range(30):
        env.reset(seed=seed)
        broken_before = False
        while True:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            assert info["outcome"] != "violation"
            if info["outcome"] == "collision":
                assert info["costs"]["collision"] == 3.0
            went_on += int(broken_before and not (terminated or truncated))
            broken_before |= info["cost"] > 0
            if terminated or truncated:
                break
    assert went_on > 0
    with pytest.raises(ValueError, match="terminate_on"):
        gym.make("WiseMove/Intersection-v0", terminate_on="never")
    with pytest.raises(ValueError, match="costs.collision"):
        gym.make("WiseMove/Intersection-v0", costs={"collision": -1.0})


def test_option_and_high_level_costs() -> None:
    env = gym.make("WiseMove/KeepLane-v0", terminate_on="collision")
    env.action_space.seed(2)
    names = set()
    for seed in range(20):
        env.reset(seed=seed)
        while True:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            assert sum(info["costs"].values()) == pytest.approx(info["cost"])
            names |= set(info["costs"])
            if terminated or truncated:
                break
    # the rules, the collision and KeepLane's additional properties
    assert {"keep_distance", "stay_in_lane", "collision", "speed_limit"} <= names
    high = gym.make("WiseMove/HighLevel-v0")
    _, info = high.reset(seed=0)
    _, _, _, _, info = high.step(int(np.argmax(info["action_mask"])))
    assert info["cost"] >= 0.0 and "collision" in info["costs"]


def test_safety_make_has_the_six_value_step() -> None:
    env = wisemove.safety.make("WiseMove/Stop-v0", terminate_on="collision")
    obs, info = env.reset(seed=0)
    out = env.step(env.action_space.sample())
    assert len(out) == 6
    obs, reward, cost, terminated, truncated, info = out
    assert isinstance(cost, float) and cost == info["cost"]
    plain = gym.make("WiseMove/Stop-v0", terminate_on="collision")
    plain.reset(seed=0)
    env.reset(seed=0)
    a = np.array([0.3, -0.1], dtype=np.float32)
    o1, r1, t1, tr1, i1 = plain.step(a)
    o2, r2, c2, t2, tr2, i2 = env.step(a)
    assert np.array_equal(o1, o2) and r1 == r2 and c2 == i1["cost"] and (t1, tr1) == (t2, tr2)


def test_vector_env_reports_the_costs() -> None:
    venv = wisemove.IntersectionVectorEnv(num_envs=4)
    venv.reset(seed=5)
    singles = [gym.make("WiseMove/Intersection-v0") for _ in range(4)]
    for i, e in enumerate(singles):
        e.reset(seed=5 + i)
    rng = np.random.default_rng(0)
    done = [False] * 4
    for _ in range(200):
        actions = rng.uniform(-1, 1, size=(4, 2)).astype(np.float32)
        _, _, term, trunc, info = venv.step(actions)
        for i, e in enumerate(singles):
            if done[i]:
                continue
            _, _, t, tr, inf = e.step(actions[i])
            assert info["cost"][i] == inf["cost"]
            done[i] = t or tr
        if all(done):
            break
