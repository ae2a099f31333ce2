"""A third-party learner on WiseMove's costs: Stable-Baselines3's SAC on an option
environment where only collisions end an episode (``terminate_on="collision"``)
and every other violation is a cost, kept under a limit by a reward − λ·cost
wrapper (dual ascent on λ after each episode, as ``train low --cost-limit`` does).

    python examples/sb3_lagrangian.py --option Stop --steps 20000 --cost-limit 0.2

Prints each few episodes' mean cost and λ, then the trained policy's cost and
success over evaluation episodes. Needs ``pip install stable-baselines3``; the
wrapper itself (:class:`LagrangianReward`) needs only gymnasium and wisemove.
"""

from __future__ import annotations

import argparse
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

import wisemove


class LagrangianReward(gym.Wrapper[Any, Any, Any, Any]):
    """Rewards ``reward − λ·info["cost"]``; after each episode
    ``λ ← max(0, λ + lambda_lr · (episode cost − cost_limit))``."""

    def __init__(
        self, env: gym.Env[Any, Any], cost_limit: float, lambda_lr: float = 0.05
    ) -> None:
        if not (np.isfinite(cost_limit) and cost_limit >= 0):
            raise ValueError(f"cost_limit must be a non-negative finite number, got {cost_limit}")
        if not (np.isfinite(lambda_lr) and lambda_lr > 0):
            raise ValueError(f"lambda_lr must be a positive finite number, got {lambda_lr}")
        super().__init__(env)
        self.cost_limit = float(cost_limit)
        self.lambda_lr = float(lambda_lr)
        self.lam = 0.0
        self.episode_cost = 0.0
        self.episode_costs: list[float] = []

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self.episode_cost = 0.0
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        cost = float(info["cost"])
        self.episode_cost += cost
        shaped = float(reward) - self.lam * cost
        if terminated or truncated:
            self.episode_costs.append(self.episode_cost)
            self.lam = max(0.0, self.lam + self.lambda_lr * (self.episode_cost - self.cost_limit))
        info["lambda"] = self.lam
        return obs, shaped, terminated, truncated, info


def evaluate(policy: Any, option: str, episodes: int, seed: int) -> tuple[float, float]:
    """Mean episode cost and success rate of ``policy(obs) -> action``."""
    env = wisemove.safety.make(f"WiseMove/{option}-v0", terminate_on="collision")
    costs, successes = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        total, done, info = 0.0, False, {}
        while not done:
            obs, _, cost, terminated, truncated, info = env.step(policy(obs))
            total += cost
            done = terminated or truncated
        costs.append(total)
        successes.append(bool(info["success"]))
    return float(np.mean(costs)), float(np.mean(successes))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--option", default="Stop")
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--cost-limit", type=float, default=0.2)
    p.add_argument("--lambda-lr", type=float, default=0.05)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    from stable_baselines3 import SAC

    env = LagrangianReward(
        gym.make(f"WiseMove/{a.option}-v0", terminate_on="collision"), a.cost_limit, a.lambda_lr
    )
    model = SAC("MlpPolicy", env, seed=a.seed, verbose=0).learn(a.steps)
    recent = env.episode_costs[-20:]
    print(
        f"training: {len(env.episode_costs)} episodes, last {len(recent)} mean cost "
        f"{np.mean(recent) if recent else float('nan'):.3f}, λ {env.lam:.3f}"
    )
    cost, success = evaluate(lambda o: model.predict(o, deterministic=True)[0], a.option, a.episodes, 10_000)
    print(f"evaluation ({a.episodes} episodes): cost per episode {cost:.3f}, success {100 * success:.1f} %")


if __name__ == "__main__":
    main()
