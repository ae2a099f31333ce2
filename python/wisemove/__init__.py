"""WiseMove from Python: Gymnasium environments of the worlds (``simple_intersection``,
the all-way stop, and ``two_way_stop``) and their options, a vector environment stepped
in Rust, the LTL verifier, and option hierarchies (act, evaluate with or without MCTS,
train).

Importing the package registers the environments::

    import gymnasium, wisemove
    env = gymnasium.make("WiseMove/Intersection-v0", traffic={"max_others": 3})
    env = gymnasium.make("WiseMove/TwoWayStop-v0")
    env = gymnasium.make("WiseMove/Wait-v0", world="two_way_stop")
    env = gymnasium.make("WiseMove/HighLevel-v0", world="two_way_stop")
    env = gymnasium.make("WiseMove/Stop-v0", additional_ltl=False)
    env = gymnasium.make("WiseMove/HighLevel-v0")
    venv = gymnasium.make_vec("WiseMove/Intersection-v0", num_envs=64,
                              vectorization_mode="vector_entry_point")

Costs for constrained RL: every environment's ``info["cost"]`` (and
``info["costs"]`` by property); ``wisemove.safety.make(id, **kw)`` gives the same
environment with Safety-Gymnasium's six-value ``step``; ``terminate_on="collision"``
ends episodes on collisions only, the cost carrying the other violations.

The verifier::

    m = wisemove.Monitor("G(a => F b)", aps=["a", "b"])
    m.step({"a": True}); m.step(0b10); m.verdict; m.finite_verdict()
"""

from __future__ import annotations

import gymnasium as _gym

from . import _wisemove, safety
from ._wisemove import (
    AP_NAMES,
    DEFAULT_WORLD,
    OBSERVATION_NAMES,
    OPTION_NAMES,
    OPTION_OBSERVATION_NAMES,
    WORLDS,
    FormulaError,
    Monitor,
    Spec,
    check_formula,
    episode_trace,
    next_seed,
    scenario_json,
)
from .envs import HighLevelEnv, IntersectionEnv, OptionEnv
from .hierarchy import Hierarchy, compare, compare_table, train_high, train_low
from .vector import IntersectionVectorEnv

__version__ = "0.1.0"

__all__ = [
    "AP_NAMES",
    "DEFAULT_WORLD",
    "OBSERVATION_NAMES",
    "OPTION_NAMES",
    "OPTION_OBSERVATION_NAMES",
    "ENV_IDS",
    "WORLDS",
    "FormulaError",
    "Hierarchy",
    "HighLevelEnv",
    "IntersectionEnv",
    "IntersectionVectorEnv",
    "Monitor",
    "OptionEnv",
    "Spec",
    "check_formula",
    "compare",
    "compare_table",
    "episode_trace",
    "next_seed",
    "safety",
    "scenario_json",
    "train_high",
    "train_low",
]

#: The registered environment ids: one per world (``WORLDS``, as the Rust worlds define
#: them), one per option, and the high level.
ENV_IDS: tuple[str, ...] = (
    *(gym_id for _, gym_id in WORLDS),
    *(f"WiseMove/{name}-v0" for name in OPTION_NAMES),
    "WiseMove/HighLevel-v0",
)


def _register() -> None:
    reg = _gym.envs.registration.registry
    for world, gym_id in WORLDS:
        if gym_id not in reg:
            # the default world's environment takes the world of the scenario it is
            # given; every other world's sets its own
            _gym.register(
                id=gym_id,
                entry_point="wisemove.envs:IntersectionEnv",
                vector_entry_point="wisemove.vector:IntersectionVectorEnv",
                kwargs={} if world == DEFAULT_WORLD else {"world": world},
            )
    for name in OPTION_NAMES:
        env_id = f"WiseMove/{name}-v0"
        if env_id not in reg:
            _gym.register(id=env_id, entry_point="wisemove.envs:OptionEnv", kwargs={"option": name})
    if "WiseMove/HighLevel-v0" not in reg:
        _gym.register(id="WiseMove/HighLevel-v0", entry_point="wisemove.envs:HighLevelEnv")


_register()
