"""The environments with Safety-Gymnasium's interface, without depending on it.

Safety-Gymnasium's ``step`` returns six values, ``obs, reward, cost, terminated,
truncated, info``; :func:`make` returns any registered WiseMove environment
(``wisemove.ENV_IDS``) with that ``step``, its cost the environment's own
``info["cost"]``: the weighted count of the traffic rules, the option's
additional properties and a collision violated on the step (weights in the
scenario, ``rules.properties[i].cost`` and ``costs.collision``, and in the options
specification, ``additional[i].cost``; default 1). ``info`` is left as it is, so
``info["costs"]`` still gives the cost by property.

With ``terminate_on="collision"`` only a collision ends an episode and the cost
carries every other violation, the constrained-MDP setting::

    env = wisemove.safety.make("WiseMove/Stop-v0", terminate_on="collision")
    obs, info = env.reset(seed=0)
    obs, reward, cost, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym

__all__ = ["SafetyEnv", "make"]


class SafetyEnv(gym.Wrapper[Any, Any, Any, Any]):
    """``env`` with a six-value ``step``: ``obs, reward, cost, terminated,
    truncated, info`` (the cost a float, ``info["cost"]``)."""

    def step(  # type: ignore[override]
        self, action: Any
    ) -> tuple[Any, SupportsFloat, float, bool, bool, dict[str, Any]]:
        """One step of the wrapped environment, its cost split out of ``info``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, float(info["cost"]), terminated, truncated, info


def make(env_id: str, **kwargs: Any) -> SafetyEnv:
    """``gymnasium.make(env_id, **kwargs)`` with Safety-Gymnasium's ``step``."""
    return SafetyEnv(gym.make(env_id, **kwargs))
