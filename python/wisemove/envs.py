"""Gymnasium environments over the Rust world (registered as ``WiseMove/...``).

- :class:`IntersectionEnv` (``WiseMove/Intersection-v0``, ``WiseMove/TwoWayStop-v0``):
  the world with continuous ego control; reward, ``terminated`` and ``truncated`` exactly as the Rust
  ``World::step`` (``truncated`` only on the step limit, a timeout).
- :class:`OptionEnv` (``WiseMove/KeepLane-v0``, ``Stop-v0``, ``Wait-v0``,
  ``Follow-v0``, ``ChangeLane-v0``): one option as ``wisemove train low`` trains it.
- :class:`HighLevelEnv` (``WiseMove/HighLevel-v0``): ``Discrete(5)`` over the options,
  one step one option execution, with ``info["action_mask"]`` and ``action_masks()``.

Costs: every step's ``info["cost"]`` is the weighted count of what was violated on
it (the traffic rules and, for options, the additional properties whose verdict
became FALSE, and a collision; weights in the scenario and the options
specification, default 1), ``info["costs"]`` the same by property name (and
``collision``), 0.0 where nothing was violated; a high-level step's is the sum over
its option's steps. ``terminate_on="collision"`` (a scenario field, so a keyword
argument of every environment) ends episodes and options on collisions only, the
cost carrying the rest. :func:`wisemove.safety.make` gives Safety-Gymnasium's
six-value ``step``.

Seeds: ``reset(seed=s)`` plays the Rust episode of seed ``s``; ``reset()`` without a
seed plays ``next_seed`` of the previous episode's seed (or, before any seeded reset,
a seed drawn from ``self.np_random``), the same sequence the vector environment's
autoresets follow.
"""

from __future__ import annotations

import os
from typing import Any, Mapping, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _wisemove
from ._scenario import scenario_overrides

OBS_LEN = len(_wisemove.OBSERVATION_NAMES)
OPTION_NAMES: tuple[str, ...] = tuple(_wisemove.OPTION_NAMES)

ScenarioArg = str | os.PathLike[str] | Mapping[str, Any] | None


def _observation_space() -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, shape=(OBS_LEN,), dtype=np.float32)


def _episode_seed(env: gym.Env[Any, Any], seed: int | None, last: int | None) -> int:
    if seed is not None:
        seed = int(seed)
        if not 0 <= seed < 2**64:
            raise ValueError(f"seed must be in [0, 2**64), got {seed}")
        return seed
    if last is not None:
        return int(_wisemove.next_seed(last))
    return int(env.np_random.integers(0, 2**63))


def _check_render_mode(render_mode: str | None) -> str | None:
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
    return render_mode


class IntersectionEnv(gym.Env[np.ndarray, np.ndarray]):
    """A world (``simple_intersection`` by default, or ``world="two_way_stop"``) with continuous ego control.

    Action: ``[acc, psi_dot]`` (m/s², rad/s) in the scenario's input bounds (outside
    values are clipped, as in Rust; a NaN or a wrong shape raises ``ValueError``).
    Observation: the world's 82 features (``wisemove.OBSERVATION_NAMES``). ``info``:
    ``outcome`` (``success``/``collision``/``violation``/``timeout`` on the last
    step, else ``None``), ``reason``, ``aps`` (the true APs), ``verdicts`` (every
    traffic rule's LTL3 verdict), ``fired`` (the rules that acted), ``step``,
    ``cost`` and ``costs`` (see the module docs), ``perceived`` (the number of
    vehicles the ego perceives) and ``true_others`` (the number present in truth;
    equal unless the scenario's ``perception`` block limits the ego's sight).

    Keyword arguments: ``scenario`` (a scenario file path or dict) and any top-level
    scenario field as an override (``traffic={"max_others": 2}``, ``dt=0.1``), with
    the same checks as a scenario file; ``render_mode="rgb_array"``;
    ``pixels_per_metre`` for the frames.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        render_mode: str | None = None,
        scenario: ScenarioArg = None,
        pixels_per_metre: float = 6.0,
        **overrides: Any,
    ) -> None:
        self.render_mode = _check_render_mode(render_mode)
        self._core = _wisemove.World(scenario_overrides(scenario, overrides))
        self._ppm = float(pixels_per_metre)
        self.observation_space = _observation_space()
        self.action_space = spaces.Box(
            np.asarray(self._core.action_low, dtype=np.float32),
            np.asarray(self._core.action_high, dtype=np.float32),
            dtype=np.float32,
        )
        self._last_seed: int | None = None
        # the fast path: the Rust step itself (it checks the action and the state)
        self.step = self._core.step  # type: ignore[method-assign]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; see the module docs for the seeds."""
        super().reset(seed=seed)
        ep = _episode_seed(self, seed, self._last_seed)
        self._last_seed = ep
        obs = self._core.reset(ep)
        return obs, self._core.info()

    def step(  # type: ignore[override]
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One world step (replaced per instance by the Rust method)."""
        return self._core.step(action)

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """An RGB frame (height × width × 3, uint8) with ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        return self._core.render(self._ppm)

    @property
    def episode_seed(self) -> int | None:
        """The seed of the current episode (``None`` before the first reset)."""
        return self._last_seed

    @property
    def ego(self) -> tuple[float, float, float, float, float]:
        """The ego's state ``(x, y, theta, v, psi)``; ``(x, y)`` is the rear axle."""
        return self._core.ego

    @property
    def world(self) -> _wisemove.World:
        """The native world this environment steps (read-only): its ``scenario``
        (every field, a dict), ``seed``, ``step_count``, ``is_over``,
        ``rule_names``, ``observation()`` and ``info()``. Stepping or resetting it
        directly bypasses this environment's seed bookkeeping."""
        return self._core


class OptionEnv(gym.Env[np.ndarray, np.ndarray]):
    """One option's environment, as ``wisemove train low`` trains it: the option's
    own starting states, its low-level reward, its additional LTL (switch it off with
    ``additional_ltl=False``, the paper's ablation), its timeout as ``truncated``.

    Action: ``[acc, psi_dot]`` normalised to ``[-1, 1]²`` and mapped affinely onto the
    scenario's input bounds (as ``train low`` and learned policies do). ``info`` is
    the world's plus ``termination`` (why the option ended) and ``success``; its
    ``cost`` and ``costs`` count the option's additional properties too.
    Observation: the option's view of the world's (``wisemove.OPTION_OBSERVATION_NAMES``:
    the features the option does not see are zero). The
    reward is the Rust float64 (``train low``'s learner stores it as float32).
    Keyword arguments as :class:`IntersectionEnv`, plus ``option`` (its name),
    ``params`` (an ``OptionParams`` dict) and ``spec`` (the options specification:
    a :class:`wisemove.Spec`, a path to a file like the shipped
    ``configs/options.json``, or ``None`` for the one shipped for the scenario's
    world) and ``profile``
    (``"shaped"``, the default; ``"verdict"``: the reward from verdicts alone, as
    ``train low --profile verdict`` trains with; ``"generic"``: the verdicts'
    rewards plus the generic per-step penalty of ``params["rewards"]["generic"]``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        option: str = "KeepLane",
        render_mode: str | None = None,
        additional_ltl: bool = True,
        scenario: ScenarioArg = None,
        params: Mapping[str, Any] | None = None,
        pixels_per_metre: float = 6.0,
        spec: Any = None,
        profile: str = "shaped",
        **overrides: Any,
    ) -> None:
        self.render_mode = _check_render_mode(render_mode)
        self._core = _wisemove.OptionEnv(
            option,
            scenario_overrides(scenario, overrides),
            bool(additional_ltl),
            None if params is None else dict(params),
            os.fspath(spec) if isinstance(spec, (str, os.PathLike)) else spec,
            profile,
        )
        self.option = option
        self._ppm = float(pixels_per_metre)
        self.observation_space = _observation_space()
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._last_seed: int | None = None
        self.step = self._core.step  # type: ignore[method-assign]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an option episode from one of the option's starting states."""
        super().reset(seed=seed)
        ep = _episode_seed(self, seed, self._last_seed)
        self._last_seed = ep
        obs = self._core.reset(ep)
        return obs, self._core.info()

    def step(  # type: ignore[override]
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One world step of the option (replaced per instance by the Rust method)."""
        return self._core.step(action)

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """An RGB frame (height × width × 3, uint8) with ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        return self._core.render(self._ppm)

    @property
    def world(self) -> _wisemove.OptionEnv:
        """The native option environment this environment steps (read-only): its
        ``option``, ``additional_ltl``, ``seed`` and ``info()``."""
        return self._core


class HighLevelEnv(gym.Env[np.ndarray, np.int64]):
    """The high level over a hierarchy's options: ``Discrete(5)`` (KeepLane, Stop,
    Wait, Follow, ChangeLane), one step one whole option execution by the hierarchy's
    low-level policies, its reward the high-level reward (as ``wisemove train high``).

    ``info["action_mask"]`` (int8, 5) and :meth:`action_masks` (bool, the masked
    learners' convention) give the options whose precondition holds. Choosing a
    masked option ends the episode as a violation of its precondition
    (``terminated``, reward ``params.high_level_rewards.violation``,
    ``info["masked_action"] = True``), so unmasked learners can train;
    ``masked_action="raise"`` raises ``ValueError`` instead.

    Keyword arguments: ``hierarchy`` (a hierarchy JSON file; by default the
    all-programmed one on the scenario's world), ``scenario`` and overrides as :class:`IntersectionEnv` (the file's
    scenario otherwise), ``render_mode``, ``shield`` (as :class:`Hierarchy`'s: the
    file's shield by default, ``True``/``False`` or a shield block; with a shield
    the mask leaves out the options it vetoes, and each option's actions pass its
    action check).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        hierarchy: str | os.PathLike[str] | None = None,
        render_mode: str | None = None,
        scenario: ScenarioArg = None,
        masked_action: str = "terminate",
        pixels_per_metre: float = 6.0,
        shield: bool | Mapping[str, Any] | None = None,
        **overrides: Any,
    ) -> None:
        if masked_action not in ("terminate", "raise"):
            raise ValueError(
                f"masked_action must be 'terminate' or 'raise', got {masked_action!r}"
            )
        self.render_mode = _check_render_mode(render_mode)
        path = None if hierarchy is None else os.fspath(hierarchy)
        if isinstance(shield, Mapping):
            shield = dict(shield)
        self._core = _wisemove.HighLevelEnv(
            path, scenario_overrides(scenario, overrides), shield
        )
        self._masked = masked_action
        self._ppm = float(pixels_per_metre)
        self._over = True
        self.observation_space = _observation_space()
        self.action_space = spaces.Discrete(len(OPTION_NAMES))
        self._last_seed: int | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode of the world."""
        super().reset(seed=seed)
        ep = _episode_seed(self, seed, self._last_seed)
        self._last_seed = ep
        obs = self._core.reset(ep)
        self._over = False
        return obs, self._core.info()

    def step(
        self, action: int | np.integer[Any]
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Runs option ``action`` until it terminates."""
        if self._over:
            raise RuntimeError("the episode is over: call reset() before step()")
        try:
            a = int(action)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(
                f"action must be an option index (an int in 0..{len(OPTION_NAMES)}), got {action!r}"
            ) from None
        if a != action:
            raise ValueError(f"action must be an integer option index, got {action!r}")
        if 0 <= a < len(OPTION_NAMES) and self._masked == "terminate":
            mask = self._core.action_mask()
            if not mask[a]:
                self._over = True
                info = self._core.info()
                info["outcome"] = "violation"
                info["reason"] = f"option {OPTION_NAMES[a]} chosen where its precondition is violated"
                info["masked_action"] = True
                info["option"] = OPTION_NAMES[a]
                info["success"] = False
                info["action_mask"] = np.zeros(len(OPTION_NAMES), dtype=np.int8)
                return self._core.observation(), self._core.violation_reward, True, False, info
        obs, reward, terminated, truncated, info = self._core.step(a)
        self._over = terminated or truncated
        return obs, reward, terminated, truncated, info

    def action_masks(self) -> np.ndarray:
        """The available options of the current state (bool, 5)."""
        return self._core.action_mask().astype(bool)

    @property
    def world(self) -> _wisemove.HighLevelEnv:
        """The native high-level environment this environment steps (read-only):
        the world with the hierarchy that runs the options on it, as
        :meth:`wisemove.Hierarchy.act` reads the current state from it; its
        ``seed``, ``violation_reward``, ``observation()``, ``action_mask()`` and
        ``info()``."""
        return self._core

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """An RGB frame (height × width × 3, uint8) with ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        return self._core.render(self._ppm)
