"""The options specification from Python: ``wisemove.Spec`` and ``spec=`` on the
option environments."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wisemove

SHIPPED = Path(__file__).resolve().parents[2] / "configs" / "options.json"


def test_the_shipped_spec_reads_and_lists_the_papers_preconditions() -> None:
    spec = wisemove.Spec(SHIPPED)
    formulas = dict(spec.formulas())
    assert formulas["options.Stop.precondition"] == "G(not has_stopped_in_stop_region)"
    assert dict(wisemove.Spec().formulas()) == formulas
    assert json.loads(spec.json())["options"]["Wait"]["success"] == "F in_intersection"


def test_a_bad_spec_raises_naming_the_field_with_a_caret(tmp_path: Path) -> None:
    text = SHIPPED.read_text().replace('"F lane_change_done"', '"F (lane_change_done"')
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    with pytest.raises(ValueError, match=r"options\.ChangeLane\.success") as err:
        wisemove.Spec(bad)
    assert "^" in str(err.value)
    with pytest.raises(ValueError, match=r"options\.ChangeLane\.success"):
        gym.make("WiseMove/KeepLane-v0", spec=str(bad))


def _standing_keep_lane(spec: object) -> str | None:
    """Runs KeepLane, braking, from its first start at a standstill; why it ended."""
    env = gym.make("WiseMove/KeepLane-v0", spec=spec, disable_env_checker=True)
    speed = wisemove.OPTION_OBSERVATION_NAMES.index("ego_speed")
    for seed in range(200):
        obs, _ = env.reset(seed=seed)
        if obs[speed] > 0.0:
            continue
        while True:
            _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
            if terminated or truncated:
                return str(info["termination"])
    return None


def test_dropping_keep_lanes_liveness_from_a_copy_changes_how_a_braking_ego_ends(
    tmp_path: Path,
) -> None:
    assert _standing_keep_lane(None) == "additional_ltl"
    doc = json.loads(SHIPPED.read_text())
    doc["options"]["KeepLane"]["additional"] = [
        p for p in doc["options"]["KeepLane"]["additional"] if p["name"] != "keep_moving"
    ]
    mine = tmp_path / "my-options.json"
    mine.write_text(json.dumps(doc))
    assert _standing_keep_lane(wisemove.Spec(mine)) == "timeout"
    assert _standing_keep_lane(str(mine)) == "timeout"


def test_the_verdict_profile_pays_verdicts_only(tmp_path: Path) -> None:
    def rewards(profile: str) -> list[float]:
        env = gym.make("WiseMove/KeepLane-v0", spec=str(SHIPPED), profile=profile, disable_env_checker=True)
        env.reset(seed=3)
        out = []
        for _ in range(5):
            _, r, terminated, truncated, _ = env.step(np.array([0.3, 0.0], dtype=np.float32))
            if terminated or truncated:
                break
            out.append(float(r))
        return out

    verdict, shaped, generic = rewards("verdict"), rewards("shaped"), rewards("generic")
    assert verdict and all(r == 0.0 for r in verdict), verdict
    assert any(r != 0.0 for r in shaped), shaped
    # accelerating costs effort (and jerk on the first step) under generic alone
    assert generic and all(r < 0.0 for r in generic) and generic != shaped, generic
    with pytest.raises(ValueError, match="profile"):
        gym.make("WiseMove/KeepLane-v0", profile="greedy")
