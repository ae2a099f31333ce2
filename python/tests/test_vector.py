"""The vector environment gives the same trajectories as N single environments."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wisemove


def test_vector_equals_single_envs_with_autoreset() -> None:
    n, steps, seed = 4, 700, 100
    venv = wisemove.IntersectionVectorEnv(n, max_steps=150)
    singles = [wisemove.IntersectionEnv(max_steps=150) for _ in range(n)]
    obs, _ = venv.reset(seed=seed)
    expected = np.stack([s.reset(seed=seed + i)[0] for i, s in enumerate(singles)])
    assert np.array_equal(obs, expected)
    rng = np.random.default_rng(0)
    pending = [False] * n
    episodes_ended = 0
    for _ in range(steps):
        actions = rng.uniform([-2, -1], [2, 1], size=(n, 2)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(actions)
        for i, s in enumerate(singles):
            if pending[i]:
                o, r, te, tr = s.reset()[0], 0.0, False, False
                pending[i] = False
            else:
                o, r, te, tr, _ = s.step(actions[i])
                pending[i] = te or tr
                episodes_ended += te or tr
            assert np.array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            assert info["episode_seed"][i] == s.episode_seed
    assert episodes_ended >= n  # autoresets were exercised


def test_make_vec_entry_point_and_spaces() -> None:
    venv = gym.make_vec("WiseMove/Intersection-v0", num_envs=3, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 82) and obs.dtype == np.float32
    assert venv.action_space.shape == (3, 2)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
    assert rew.shape == (3,) and term.dtype == bool and info["outcome_code"].shape == (3,)
    venv.close()


def test_vector_bad_actions_raise_and_change_nothing() -> None:
    venv = wisemove.IntersectionVectorEnv(2)
    obs0, _ = venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        venv.step(np.zeros((3, 2), np.float32))
    bad = np.zeros((2, 2), np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1, 0\]"):
        venv.step(bad)
    with pytest.raises(ValueError):
        venv.step(np.zeros(2, np.float32))
    ref = wisemove.IntersectionEnv()
    ref.reset(seed=0)
    o, *_ = venv.step(np.zeros((2, 2), np.float32))
    assert np.array_equal(o[0], ref.step(np.zeros(2, np.float32))[0])
    with pytest.raises(ValueError, match="at least 1"):
        wisemove.IntersectionVectorEnv(0)
