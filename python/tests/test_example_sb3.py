"""The third-party example (examples/sb3_lagrangian.py): its reward − λ·cost wrapper
on a short random run (no Stable-Baselines3 needed), and the whole example on a
short run where Stable-Baselines3 is installed (test.sh does not install it)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest


def _example(root):  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("sb3_lagrangian", root / "examples" / "sb3_lagrangian.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_wrapper_penalises_the_cost_and_ascends_lambda(root) -> None:  # type: ignore[no-untyped-def]
    ex = _example(root)
    env = ex.LagrangianReward(
        gym.make("WiseMove/KeepLane-v0", terminate_on="collision"), cost_limit=0.0, lambda_lr=0.5
    )
    plain = gym.make("WiseMove/KeepLane-v0", terminate_on="collision")
    rng = np.random.default_rng(0)
    for seed in range(15):
        env.reset(seed=seed)
        plain.reset(seed=seed)
        lam = env.lam
        while True:
            a = rng.uniform(-1, 1, size=2).astype(np.float32)
            _, r, t, tr, info = env.step(a)
            _, r0, t0, tr0, info0 = plain.step(a)
            assert (t, tr) == (t0, tr0) and info["cost"] == info0["cost"]
            assert r == pytest.approx(float(r0) - lam * info0["cost"])
            if t or tr:
                break
    assert len(env.episode_costs) == 15 and sum(env.episode_costs) > 0
    assert env.lam == pytest.approx(0.5 * sum(env.episode_costs))
    with pytest.raises(ValueError, match="cost_limit"):
        ex.LagrangianReward(plain, cost_limit=-1.0)


def test_the_example_runs_with_stable_baselines3(root) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("stable_baselines3")
    out = subprocess.run(
        [sys.executable, str(root / "examples" / "sb3_lagrangian.py"), "--steps", "300", "--episodes", "3"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "cost per episode" in out
