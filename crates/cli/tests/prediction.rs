//! The planners' prediction model from the outside: `--model` on `evaluate`,
//! `episode` and `compare`, the `model` and `believed_scenario` of a hierarchy
//! file's planner and shield blocks, the decision records that name the model, and
//! what is refused.

mod common;
use common::{command, fails, ok, programmed, s};

/// The programmed hierarchy with `planner` and `shield` blocks, in `dir`.
fn with_planning(
    dir: &std::path::Path,
    planner: serde_json::Value,
    shield: serde_json::Value,
) -> std::path::PathBuf {
    let mut config = common::json(&programmed());
    config["planner"] = planner;
    config["shield"] = shield;
    let path = dir.join("planned.json");
    std::fs::write(&path, config.to_string()).unwrap();
    path
}

#[test]
fn evaluate_names_the_model_and_the_flag_replaces_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = with_planning(
        dir.path(),
        serde_json::json!({"kind": "mcts", "iterations": 4, "model": "oracle"}),
        serde_json::json!({"kind": "option", "copies": 2, "horizon_steps": 10}),
    );
    let run = |extra: &[&str]| {
        let mut args = vec!["evaluate", "--hierarchy", s(&path), "--episodes", "2"];
        args.extend_from_slice(extra);
        let o = command().args(&args).output().unwrap();
        ok(&o);
        String::from_utf8_lossy(&o.stderr).to_string() + &String::from_utf8_lossy(&o.stdout)
    };
    let file = run(&[]);
    assert!(file.contains("c 1.4, oracle model)"), "{file}");
    assert!(file.contains("fallback Stop, believed model)"), "{file}");
    let cv = run(&["--model", "constant_velocity"]);
    assert!(cv.contains("c 1.4, constant_velocity model)"), "{cv}");
    assert!(
        cv.contains("fallback Stop, constant_velocity model)"),
        "{cv}"
    );
}

#[test]
fn a_planned_episodes_decisions_record_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("t.jsonl");
    let o = command()
        .args([
            "episode",
            "--hierarchy",
            s(&programmed()),
            "--mcts-iterations",
            "5",
            "--model",
            "believed",
            "--seed",
            "3",
            "--trace",
            s(&trace),
        ])
        .output()
        .unwrap();
    ok(&o);
    let text = std::fs::read_to_string(&trace).unwrap();
    let decisions: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter_map(|v| v.get("decision").cloned())
        .filter(|d| !d["visits"].as_object().unwrap().is_empty())
        .collect();
    assert!(!decisions.is_empty());
    assert!(
        decisions.iter().all(|d| d["model"] == "believed"),
        "{decisions:?}"
    );
}

#[test]
fn bad_models_and_believed_scenarios_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    // an unknown model on the command line
    let o = command()
        .args([
            "evaluate",
            "--hierarchy",
            s(&programmed()),
            "--model",
            "clone",
        ])
        .output()
        .unwrap();
    fails(&o, "--model");
    fails(
        &o,
        "oracle, believed, believed_seen_only, constant_velocity",
    );
    let o = command()
        .args([
            "compare",
            "--hierarchy",
            s(&programmed()),
            "--model",
            "oracle,oracle",
        ])
        .output()
        .unwrap();
    fails(&o, "--model");
    // in the file: an unknown model, a believed scenario that does not load, one of
    // another world, one given to the oracle
    let two_way = dir.path().join("two-way.json");
    std::fs::write(&two_way, r#"{"world": "two_way_stop"}"#).unwrap();
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, r#"{"traffic": {"arrival_rate": -1}}"#).unwrap();
    let mcts = |extra: serde_json::Value| {
        let mut p = serde_json::json!({"kind": "mcts", "iterations": 2});
        p.as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        p
    };
    for (planner, shield, needle) in [
        (
            mcts(serde_json::json!({"model": "clone"})),
            serde_json::json!({"kind": "none"}),
            "unknown variant `clone`",
        ),
        (
            mcts(serde_json::json!({"believed_scenario": "missing.json"})),
            serde_json::json!({"kind": "none"}),
            "planner.believed_scenario: reading",
        ),
        (
            mcts(serde_json::json!({"believed_scenario": s(&broken)})),
            serde_json::json!({"kind": "none"}),
            "planner.believed_scenario",
        ),
        (
            serde_json::json!({"kind": "none"}),
            serde_json::json!({"kind": "option", "believed_scenario": s(&two_way)}),
            "shield.believed_scenario: the believed scenario is of the two_way_stop world",
        ),
        (
            mcts(serde_json::json!({"model": "oracle", "believed_scenario": s(&two_way)})),
            serde_json::json!({"kind": "none"}),
            "planner.believed_scenario: the oracle model simulates the true world",
        ),
    ] {
        let path = with_planning(dir.path(), planner, shield);
        let o = command()
            .args(["evaluate", "--hierarchy", s(&path), "--episodes", "2"])
            .output()
            .unwrap();
        fails(&o, needle);
    }
}

#[test]
fn a_believed_scenario_file_is_read_relative_to_the_hierarchy() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("belief.json"),
        r#"{"drivers": {"uncertainty": {"priority_jump_probability": 0.5}}}"#,
    )
    .unwrap();
    let path = with_planning(
        dir.path(),
        serde_json::json!({"kind": "mcts", "iterations": 3, "believed_scenario": "belief.json"}),
        serde_json::json!({"kind": "option", "copies": 2, "horizon_steps": 10,
            "model": "constant_velocity", "believed_scenario": "belief.json"}),
    );
    let o = command()
        .args(["evaluate", "--hierarchy", s(&path), "--episodes", "2"])
        .output()
        .unwrap();
    ok(&o);
}
