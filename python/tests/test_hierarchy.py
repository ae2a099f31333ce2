"""Hierarchies: evaluation reports equal the CLI's, MCTS, episodes, and training."""

from __future__ import annotations

import json
import subprocess

import pytest

import wisemove
from conftest import cli_binary

REPORT_KEYS = {"episodes", "seed", "success", "violation", "collision", "timeout", "batch_stats", "batches", "mean_steps", "mean_options", "interaction", "reasons", "costs"}


def test_programmed_evaluation_report(root) -> None:
    h = wisemove.Hierarchy(root / "configs" / "programmed.json")
    r = h.evaluate(episodes=30, seed=0, jobs=2)
    assert set(r) == REPORT_KEYS
    assert r["episodes"] == 30
    assert abs(r["success"] + r["violation"] + r["collision"] + r["timeout"] - 100.0) < 1e-9
    assert r == h.evaluate(episodes=30, seed=0, jobs=1)  # independent of jobs
    assert r == wisemove.Hierarchy().evaluate(episodes=30, seed=0)
    # the violations by property sum to the episodes' costs (every weight 1)
    assert sum(r["costs"]["violations"].values()) == pytest.approx(r["costs"]["per_episode"] * 30)


def test_evaluation_equals_the_cli(root, tmp_path) -> None:
    binary = cli_binary()
    if binary is None:
        pytest.skip("the wisemove binary is not built (cargo build --release)")
    path = root / "configs" / "programmed.json"
    out = tmp_path / "r.json"
    subprocess.run(
        [binary, "evaluate", "--hierarchy", str(path), "--episodes", "20", "--seed", "3", "--json", str(out)],
        check=True,
        capture_output=True,
    )
    assert json.loads(out.read_text()) == wisemove.Hierarchy(path).evaluate(episodes=20, seed=3)
    out2 = tmp_path / "o.json"
    subprocess.run(
        [binary, "evaluate", "--option", "Stop", "--hierarchy", str(path), "--episodes", "20", "--json", str(out2)],
        check=True,
        capture_output=True,
    )
    assert json.loads(out2.read_text()) == wisemove.Hierarchy(path).evaluate_option("Stop", episodes=20)


def test_evaluation_records_every_episode_and_writes_them(root, tmp_path) -> None:
    h = wisemove.Hierarchy(root / "configs" / "learned.json")
    out = tmp_path / "episodes.jsonl"
    r = h.evaluate(episodes=40, seed=960000, mcts_iterations=0, records=True, episodes_out=out)
    records = r.pop("records")
    assert r == h.evaluate(episodes=40, seed=960000, mcts_iterations=0)  # the report keeps its shape
    assert [e["seed"] for e in records] == list(range(960000, 960040))
    assert [json.loads(l) for l in out.read_text().splitlines()] == records
    failed = [e for e in records if e["outcome"] != "success"]
    assert failed, "seeds 960000-960039 hold failures of the shipped hierarchy"
    # the breakdown counts the records
    assert sum(r["reasons"]["collisions"].values()) == sum(e["outcome"] == "collision" for e in records)
    assert sum(r["reasons"]["violations"].values()) == sum(e["outcome"] == "violation" for e in records)
    for e in failed:
        again = h.episode(seed=e["seed"], mcts_iterations=0)
        assert (again["outcome"], again["reason"], again["steps"]) == (e["outcome"], e["reason"], e["steps"])
        if e["outcome"] == "collision":
            assert e["collision"] in r["reasons"]["collisions"] and e["vehicle"] >= 1
        if e["outcome"] == "violation":
            assert e["rule"] in r["reasons"]["violations"] and e["formula"]
    with pytest.raises(ValueError, match="episodes_out"):
        h.evaluate(episodes=2, episodes_out=tmp_path / "missing" / "e.jsonl")


def test_mcts_evaluation_and_episode() -> None:
    h = wisemove.Hierarchy()
    r = h.evaluate(episodes=2, seed=0, mcts_iterations=8, mcts_depth=2)
    assert r["episodes"] == 2
    e = h.episode(seed=3, mcts_iterations=8, mcts_depth=2, trace=True)
    assert e["outcome"] in {"success", "violation", "collision", "timeout"}
    lines = [json.loads(l) for l in e["trace"].splitlines()]
    assert "header" in lines[0] and lines[-1]["outcome"] == e["outcome"]
    assert any(l.get("decision") for l in lines[1:-1])
    env = h.make_env()
    env.reset(seed=1)
    a = h.act(env, mcts_iterations=8, mcts_depth=2)
    assert env.action_masks()[a]


def test_train_low_and_high_write_loadable_runs(tmp_path) -> None:
    low = wisemove.train_low(
        "Stop", tmp_path / "stop", steps=300, seed=0, config={"learning_starts": 100, "batch_size": 16}, checkpoint_every=100
    )
    assert low["steps"] == 300
    for f in ("policy.safetensors", "hierarchy.json", "run.json", "metrics.csv", "metrics.json", "selection.json"):
        assert (tmp_path / "stop" / f).is_file()
    # the kept policy is one of the ten validated ones
    selection = json.loads((tmp_path / "stop" / "selection.json").read_text())
    assert [v["step"] for v in selection["validations"]] == list(range(30, 301, 30))
    assert low["kept"]["step"] in range(30, 301, 30)
    assert low["kept"]["step"] == selection["kept"]["step"]
    assert low["kept"]["success"] == pytest.approx(selection["kept"]["success"], abs=1e-6)
    h = wisemove.Hierarchy(low["hierarchy"])
    assert h.config["options"]["Stop"]["policy"] != "programmed"
    assert h.evaluate_option("Stop", episodes=3)["episodes"] == 3
    resumed = wisemove.train_low(resume=tmp_path / "stop", steps=400)
    assert resumed["steps"] == 400
    last = wisemove.train_low(
        "Stop", tmp_path / "last", steps=100, config={"learning_starts": 50}, validations=0, params={"timeouts": {"stop": 4}}
    )
    assert last["kept"] is None and not (tmp_path / "last" / "selection.json").exists()
    # the options' constants reach the training episodes (Stop's timeout is 200 by default) and the hierarchy
    episodes = json.loads((tmp_path / "last" / "metrics.json").read_text())["episodes"]
    assert len(episodes) >= 25 and all(e["length"] <= 4 for e in episodes)
    assert wisemove.Hierarchy(last["hierarchy"]).config["params"]["timeouts"]["stop"] == 4
    with pytest.raises(ValueError, match="stpo"):
        wisemove.train_low("Stop", tmp_path / "bad", steps=10, params={"timeouts": {"stpo": 4}})
    high = wisemove.train_high(
        low["hierarchy"], tmp_path / "high", steps=30, seed=0, config={"learning_starts": 10, "batch_size": 8}, checkpoint_every=10
    )
    assert high["steps"] == 30
    # the configs given are overrides over each learner's own defaults
    low_run = json.loads((tmp_path / "stop" / "run.json").read_text())
    assert low_run["config"]["batch_size"] == 16
    assert low_run["config"]["actor_adam"]["lr"] == pytest.approx(1e-3)
    high_run = json.loads((tmp_path / "high" / "run.json").read_text())
    assert high_run["config"]["batch_size"] == 8
    assert high_run["config"]["gamma"] == pytest.approx(0.999)
    learned = wisemove.Hierarchy(high["hierarchy"])
    assert learned.evaluate(episodes=2)["episodes"] == 2


def test_the_shield_from_python_equals_the_cli_and_cuts_the_failures(root, tmp_path) -> None:
    path = root / "configs" / "learned.json"
    plain = wisemove.Hierarchy(path).evaluate(episodes=40, seed=960000, mcts_iterations=0)
    shielded = wisemove.Hierarchy(path, shield=True)
    r = shielded.evaluate(episodes=40, seed=960000, mcts_iterations=0, jobs=2)
    assert r["success"] > plain["success"]
    assert r["collision"] + r["violation"] < plain["collision"] + plain["violation"]
    assert r == shielded.evaluate(episodes=40, seed=960000, mcts_iterations=0, jobs=1)
    # a dict is a shield block; False turns it off
    small = wisemove.Hierarchy(path, shield={"kind": "option", "copies": 2, "action": None})
    assert small.evaluate(episodes=3, seed=960000, mcts_iterations=0)["episodes"] == 3
    assert wisemove.Hierarchy(path, shield=False).evaluate(episodes=40, seed=960000, mcts_iterations=0) == plain
    binary = cli_binary()
    if binary is not None:
        out = tmp_path / "r.json"
        subprocess.run(
            [binary, "evaluate", "--hierarchy", str(path), "--mcts-iterations", "0", "--shield",
             "--episodes", "40", "--seed", "960000", "--json", str(out)],
            check=True,
            capture_output=True,
        )
        assert json.loads(out.read_text()) == r
    with pytest.raises(ValueError, match="shield.copies: must be at least 1"):
        wisemove.Hierarchy(path, shield={"kind": "option", "copies": 0})
    with pytest.raises(ValueError, match="shield: .*copiez"):
        wisemove.Hierarchy(path, shield={"kind": "option", "copiez": 3})


def test_compare_from_python_equals_the_cli(root, tmp_path) -> None:
    programmed = root / "configs" / "programmed.json"
    r = wisemove.compare(programmed, episodes=4, seed=7, mcts=[2], jobs=2)
    labels = [row["label"] for row in r["groups"][0]["rows"]]
    assert labels[:4] == ["programmed, high level", "programmed, high level, shield",
                          "programmed + MCTS 2", "programmed + MCTS 2, shield"]
    table = wisemove.compare_table(r)
    assert all(label in table for label in labels)
    binary = cli_binary()
    if binary is not None:
        out = tmp_path / "c.json"
        subprocess.run(
            [binary, "compare", "--hierarchy", str(programmed), "--episodes", "4", "--seed", "7",
             "--mcts", "2", "--jobs", "2", "--json", str(out)],
            check=True,
            capture_output=True,
        )
        cli = json.loads(out.read_text())
        strip = lambda rep: [{k: v for k, v in row.items() if k != "timing"} for g in rep["groups"] for row in g["rows"]]
        assert strip(cli) == strip(r)
    with pytest.raises(ValueError, match="hierarchies"):
        wisemove.compare([])
    with pytest.raises(ValueError, match="mcts"):
        wisemove.compare(programmed, mcts=[0])


def test_the_prediction_model_from_python_equals_the_cli_and_is_checked(root, tmp_path) -> None:
    """``model=`` sets what MCTS and the shield simulate, as ``--model`` does; a shield
    dict may leave ``kind`` out; an unknown model or a believed scenario of another
    world raises ``ValueError`` naming it."""
    path = root / "configs" / "programmed.json"
    believed = wisemove.Hierarchy(path, shield={"model": "believed", "copies": 2}, model="believed")
    oracle = wisemove.Hierarchy(path, shield={"model": "believed", "copies": 2}, model="oracle")
    b = believed.evaluate(episodes=6, seed=960000, mcts_iterations=3)
    o = oracle.evaluate(episodes=6, seed=960000, mcts_iterations=3)
    assert b["episodes"] == o["episodes"] == 6
    binary = cli_binary()
    if binary is not None:
        out = tmp_path / "b.json"
        shielded = tmp_path / "shielded.json"
        config = json.loads(path.read_text())
        config["shield"] = {"kind": "option", "copies": 2, "model": "believed"}
        shielded.write_text(json.dumps(config))
        subprocess.run(
            [binary, "evaluate", "--hierarchy", str(shielded), "--mcts-iterations", "3",
             "--model", "believed", "--episodes", "6", "--seed", "960000", "--json", str(out)],
            check=True,
            capture_output=True,
        )
        assert json.loads(out.read_text()) == b
    with pytest.raises(ValueError, match="model: unknown prediction model `clone`"):
        wisemove.Hierarchy(path, model="clone")
    other = tmp_path / "two-way.json"
    other.write_text('{"world": "two_way_stop"}')
    with pytest.raises(ValueError, match="shield.believed_scenario: the believed scenario is of the two_way_stop"):
        wisemove.Hierarchy(path, shield={"believed_scenario": str(other)})
    env = wisemove.HighLevelEnv(shield={"model": "constant_velocity", "copies": 2})
    env.reset(seed=3)
    assert env.action_masks().any()
