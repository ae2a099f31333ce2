"""The vector environment: N worlds stepped inside Rust in one call, GIL released.

``gymnasium.make_vec("WiseMove/Intersection-v0", num_envs=64,
vectorization_mode="vector_entry_point")`` or :class:`IntersectionVectorEnv` directly.
Autoreset is Gymnasium's ``NEXT_STEP`` mode: the step after a world's episode ended
returns that world's new first observation (reward 0, neither flag) and ignores its
action. ``reset(seed=s)`` gives world ``i`` the episode of seed ``s + i`` (as
``SyncVectorEnv`` seeds its sub-environments); an autoreset plays ``next_seed`` of the
world's last seed, so world ``i`` follows exactly the episodes of a single
:class:`~wisemove.envs.IntersectionEnv` reset with ``s + i`` and then without seeds.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _wisemove
from ._scenario import scenario_overrides
from .envs import OBS_LEN, ScenarioArg

#: The outcomes by ``outcome_code`` (the Rust ``OutcomeKind`` order).
OUTCOMES = tuple(_wisemove.OUTCOMES)


class IntersectionVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` worlds (``simple_intersection`` by default, or ``world="two_way_stop"``) with continuous ego control.

    ``step(actions)`` takes an ``(num_envs, 2)`` array and returns batched
    observations (float32), rewards (float64), ``terminated`` and ``truncated``
    (bool) and ``info`` with ``outcome_code`` (int8: -1 running, 0 success,
    1 collision, 2 violation, 3 timeout, on the step an episode ended),
    ``episode_seed`` (uint64) and ``cost`` (float64, each world's step cost as
    :class:`~wisemove.envs.IntersectionEnv`'s ``info["cost"]``; 0 on an autoreset
    step). Keyword arguments as
    :class:`~wisemove.envs.IntersectionEnv`.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        scenario: ScenarioArg = None,
        pixels_per_metre: float = 6.0,
        **overrides: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        fields = scenario_overrides(scenario, overrides)
        self._core = _wisemove.VecWorld(int(num_envs), fields)
        probe = _wisemove.World(fields)
        self.num_envs = int(num_envs)
        self._ppm = float(pixels_per_metre)
        self.single_observation_space = spaces.Box(
            -np.inf, np.inf, shape=(OBS_LEN,), dtype=np.float32
        )
        self.single_action_space = spaces.Box(
            np.asarray(probe.action_low, dtype=np.float32),
            np.asarray(probe.action_high, dtype=np.float32),
            dtype=np.float32,
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(
        self,
        *,
        seed: int | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every world: world ``i`` plays the episode of seed ``seed + i``."""
        super().reset(seed=seed)
        if seed is None:
            base = int(self.np_random.integers(0, 2**63))
        else:
            if isinstance(seed, (list, tuple)):
                raise TypeError("seed must be one int (world i gets seed + i) or None")
            base = int(seed)
            if not 0 <= base < 2**64:
                raise ValueError(f"seed must be in [0, 2**64), got {base}")
        obs = self._core.reset(base)
        return obs, {"episode_seed": np.asarray(self._core.seeds, dtype=np.uint64)}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every world (or autoresets those whose episode ended last step)."""
        if not isinstance(actions, np.ndarray) or actions.dtype not in (np.float32, np.float64):
            actions = np.asarray(actions, dtype=np.float64)
        obs, rewards, terminated, truncated, outcomes, seeds, costs = self._core.step(actions)
        info = {"outcome_code": outcomes, "episode_seed": seeds, "cost": costs}
        return obs, rewards, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame per world with ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            return None
        return tuple(self._core.render(i, self._ppm) for i in range(self.num_envs))
