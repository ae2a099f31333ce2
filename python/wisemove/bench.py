"""Speed from Python, one core: ``python -m wisemove.bench`` (``--json`` for JSON).

Prints, each with its target:
- a single environment (``gymnasium.make("WiseMove/Intersection-v0")``, six other
  vehicles, a fixed action, reset on episode end): world steps/s, target ≥ 100,000;
- the vector environment with 64 worlds: world steps/s, target ≥ 1,000,000;
- a verifier monitor step (``Monitor.step`` with an int state): steps/s,
  target ≥ 1,000,000.

Run it pinned to one core (``taskset -c 0 python -m wisemove.bench``); figures are per
CPU second of the process, as ``wisemove bench world`` reports them.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import wisemove  # noqa: F401  (registers the environments)
from wisemove import IntersectionVectorEnv, Monitor

SIX = {"traffic": {"min_others": 6, "max_others": 6}}


def _timed(run, min_seconds: float) -> tuple[float, float]:
    """Calls ``run()`` (which returns its count of steps) until ``min_seconds`` of
    this process's CPU time passed; returns steps per CPU second (the figure, as
    ``wisemove bench world`` reports it: other load on the machine does not count)
    and steps per wall-clock second."""
    steps, cpu0, wall0 = 0, time.process_time(), time.perf_counter()
    while True:
        steps += run()
        cpu = time.process_time() - cpu0
        if cpu >= min_seconds:
            return steps / cpu, steps / (time.perf_counter() - wall0)


def single_env(seconds: float) -> tuple[float, float]:
    env = gym.make("WiseMove/Intersection-v0", **SIX)
    env.reset(seed=0)
    action = np.array([0.5, 0.0], dtype=np.float32)
    step = env.step
    reset = env.reset

    def run() -> int:
        for _ in range(10_000):
            _, _, terminated, truncated, _ = step(action)
            if terminated or truncated:
                reset()
        return 10_000

    return _timed(run, seconds)


def vector_env(seconds: float, n: int = 64) -> tuple[float, float]:
    env = IntersectionVectorEnv(n, **SIX)
    env.reset(seed=0)
    actions = np.tile(np.array([0.5, 0.0], dtype=np.float32), (n, 1))
    step = env.step

    def run() -> int:
        for _ in range(200):
            step(actions)
        return 200 * n

    return _timed(run, seconds)


def monitor(seconds: float) -> tuple[float, float]:
    m = Monitor(
        "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))",
        aps=["in_stop_region", "has_stopped_in_stop_region"],
    )
    states = [0, 1, 1, 3, 2, 0] * 2000
    step = m.step
    reset = m.reset

    def run() -> int:
        reset()
        for s in states:
            step(s)
        return len(states)

    return _timed(run, seconds)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=2.0, help="time per benchmark")
    p.add_argument("--json", action="store_true", help="print JSON")
    a = p.parse_args(argv)
    rows = [
        ("single env world steps/s", single_env(a.seconds), 100_000),
        ("vector env (64 worlds) world steps/s", vector_env(a.seconds), 1_000_000),
        ("verifier monitor steps/s", monitor(a.seconds), 1_000_000),
    ]
    if a.json:
        print(
            json.dumps(
                {n: {"per_cpu_second": v[0], "per_wall_second": v[1], "target": t} for n, v, t in rows}
            )
        )
        return
    print("one thread; figures per CPU second of this process (wall clock in brackets)")
    for name, (cpu, wall), target in rows:
        print(
            f"{name:<38} {cpu:>14,.0f}   target >= {target:>10,}   ({cpu / target:.2f}x)"
            f"   [wall {wall:,.0f}]"
        )


if __name__ == "__main__":
    main()
