"""What the ego perceives, from Python: ``info["perceived"]`` counts the perceived
object list and ``info["true_others"]`` the vehicles present in truth; behind the
occluded stress scenario's buildings the ego sees fewer, by default all."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import wisemove  # noqa: F401  (registers the environments)
from conftest import ROOT

OCCLUDED = ROOT / "configs" / "stress" / "occluded.json"


def counts(env: gym.Env, seed: int, steps: int = 200) -> list[tuple[int, int]]:
    """(perceived, true) vehicle counts per step of a braking ego's episode."""
    _, info = env.reset(seed=seed)
    out = [(info["perceived"], info["true_others"])]
    brake = np.asarray([-1.0, 0.0], dtype=np.float32)
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(brake)
        out.append((info["perceived"], info["true_others"]))
        if terminated or truncated:
            break
    return out


def test_the_occluded_ego_sometimes_perceives_fewer_vehicles() -> None:
    env = gym.make("WiseMove/Intersection-v0", scenario=str(OCCLUDED))
    seen = [c for seed in range(3) for c in counts(env, seed)]
    env.close()
    assert any(p < t for p, t in seen), "no step hid a vehicle behind the buildings"


def test_by_default_the_ego_perceives_every_vehicle() -> None:
    env = gym.make("WiseMove/Intersection-v0")
    seen = [c for seed in range(3) for c in counts(env, seed)]
    env.close()
    assert any(t > 0 for _, t in seen)
    assert all(p == t for p, t in seen)
