"""The same seed gives the same episode in Python as in Rust: the CLI's trace
(`wisemove episode --driver programmed --seed S --trace FILE`, or the same trace from
the Rust helper `episode_trace` when the binary is not built) replayed through the
Gymnasium environment gives the same ego states, APs, verdicts and outcome."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import wisemove
from conftest import cli_binary


def _trace_lines(text: str) -> tuple[dict, list[dict], dict]:
    lines = [json.loads(l) for l in text.splitlines() if l.strip()]
    header = lines[0]["header"]
    steps = [l for l in lines if "step" in l and "ego" in l]
    outcome = lines[-1]
    assert "outcome" in outcome
    return header, steps, outcome


def _replay(text: str, seed: int) -> None:
    header, steps, outcome = _trace_lines(text)
    assert header["seed"] == seed
    env = wisemove.IntersectionEnv()
    obs, info = env.reset(seed=seed)
    for k, line in enumerate(steps):
        e = line["ego"]
        assert env.ego == (e["x"], e["y"], e["theta"], e["v"], e["psi"]), f"step {k}"
        true_aps = {n for n, on in line["aps"].items() if on}
        assert set(info["aps"]) == true_aps, f"step {k}"
        assert info["verdicts"] == line["verdicts"], f"step {k}"
        if k + 1 < len(steps):
            a = line["action"]
            obs, reward, terminated, truncated, info = env.step(
                np.array([a["acc"], a["psi_dot"]], dtype=np.float64)
            )
    assert info["outcome"] == outcome["outcome"]
    assert info["step"] == outcome["steps"]
    assert terminated or truncated


@pytest.mark.parametrize("seed", [0, 7, 23])
def test_python_episode_equals_rust_trace(seed: int) -> None:
    _replay(wisemove.episode_trace("programmed", seed), seed)


@pytest.mark.parametrize("seed", [7, 11])
def test_python_episode_equals_cli_trace(seed: int, tmp_path) -> None:
    binary = cli_binary()
    if binary is None:
        pytest.skip("the wisemove binary is not built (cargo build --release)")
    out = tmp_path / "run.jsonl"
    subprocess.run(
        [binary, "episode", "--driver", "programmed", "--seed", str(seed), "--trace", str(out)],
        check=True,
        capture_output=True,
    )
    text = out.read_text()
    assert text == wisemove.episode_trace("programmed", seed)
    _replay(text, seed)


def test_unseeded_resets_follow_next_seed() -> None:
    env = wisemove.IntersectionEnv()
    env.reset(seed=10)
    env.reset()
    assert env.episode_seed == wisemove.next_seed(10)
    env.reset()
    assert env.episode_seed == wisemove.next_seed(wisemove.next_seed(10))
