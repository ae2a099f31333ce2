"""The Ray task of a sweep: one Table 2 trial (train, then evaluate) in its run
directory. It lives in its own module so that Ray's workers import it by name
(the package must be installed on every node)."""

from __future__ import annotations

import json
import os
import time
from typing import Any

from . import _wisemove
from ._sweep_plan import ATTEMPTS_FILE


def run_trial(
    run_dir: str,
    option: str,
    additional_ltl: bool,
    steps: int,
    seed: int,
    episodes: int,
    eval_seed: int,
    config: dict[str, Any],
    checkpoint_every: int,
    profile: str = "verdict",
) -> dict[str, Any]:
    """Trains and evaluates one trial in ``run_dir`` under the training
    ``profile`` (resuming from its checkpoint
    after a lost worker, skipping what is done); records the attempt in
    ``run_dir/sweep-attempts.jsonl``. Returns the success (%), the task's wall and
    CPU seconds and the node it ran on."""
    node = ""
    try:
        import ray

        node = ray.get_runtime_context().get_node_id()
    except Exception:  # outside Ray (a direct call): no node id
        node = ""
    os.makedirs(run_dir, exist_ok=True)
    with open(os.path.join(run_dir, ATTEMPTS_FILE), "a", encoding="utf-8") as f:
        f.write(json.dumps({"node": node, "pid": os.getpid(), "time": time.time()}) + "\n")
        f.flush()
        os.fsync(f.fileno())
    wall0, cpu0 = time.perf_counter(), time.process_time()
    success = _wisemove.table2_trial(
        run_dir,
        option,
        additional_ltl,
        steps,
        seed,
        episodes,
        eval_seed,
        config,
        checkpoint_every,
        profile,
    )
    return {
        "success": success,
        "wall_seconds": time.perf_counter() - wall0,
        "cpu_seconds": time.process_time() - cpu0,
        "node": node,
    }


def attempts(run_dir: str) -> int:
    """How many times a task started the run in ``run_dir`` (0: not yet)."""
    try:
        with open(os.path.join(run_dir, ATTEMPTS_FILE), encoding="utf-8") as f:
            return sum(1 for line in f if line.strip())
    except OSError:
        return 0
