//! `--mcts-iterations` on `wisemove evaluate` and `wisemove episode --hierarchy`,
//! and the planner in a hierarchy file, from the outside.

mod common;
use common::{command, fails, ok, programmed, refused};

#[test]
fn a_planned_episode_records_its_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("run.jsonl");
    let o = command()
        .args(["episode", "--hierarchy"])
        .arg(programmed())
        .args([
            "--mcts-iterations",
            "10",
            "--mcts-depth",
            "3",
            "--seed",
            "2",
        ])
        .arg("--trace")
        .arg(&trace)
        .output()
        .unwrap();
    ok(&o);
    let text = std::fs::read_to_string(&trace).unwrap();
    let decisions: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|v| v.get("decision").filter(|d| !d.is_null()).cloned())
        .collect();
    assert!(!decisions.is_empty());
    let first = &decisions[0];
    let visits: u64 = first["visits"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert!(visits == 10 || visits == 0, "{first}");
    assert!(first["chosen"].is_string());
}

#[test]
fn the_planner_in_a_hierarchy_file_is_used_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("h.json");
    let write = |planner: &str| {
        let text = std::fs::read_to_string(programmed())
            .unwrap()
            .replace(r#"{"kind": "none"}"#, planner);
        std::fs::write(&file, text).unwrap();
    };
    write(r#"{"kind": "mcts", "iterations": 5, "max_depth": 2}"#);
    let o = command()
        .args(["evaluate", "--hierarchy"])
        .arg(&file)
        .args(["--episodes", "3", "--seed", "1"])
        .output()
        .unwrap();
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("with MCTS (5 iterations, depth 2"), "{out}");
    // the flags override the file; 0 iterations is the high-level policy's choice
    let o = command()
        .args(["evaluate", "--hierarchy"])
        .arg(&file)
        .args(["--episodes", "3", "--seed", "1", "--mcts-iterations", "0"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("with MCTS at 0 iterations (no search: the high-level policy's choices)"),
        "{out}"
    );
    write(r#"{"kind": "mcts", "max_depth": 0}"#);
    let o = command()
        .args(["episode", "--hierarchy"])
        .arg(&file)
        .output()
        .unwrap();
    let err = refused(&o);
    assert!(err.contains("planner.max_depth"), "{err}");
    assert!(o.stdout.is_empty());
    write(r#"{"kind": "mcts", "gamma": 1.5}"#);
    let o = command()
        .args(["evaluate", "--hierarchy"])
        .arg(&file)
        .args(["--episodes", "3"])
        .output()
        .unwrap();
    fails(&o, "planner.gamma");
}

#[test]
fn planner_flags_need_a_hierarchy() {
    let o = command()
        .args(["evaluate", "--option", "Stop", "--mcts-iterations", "5"])
        .output()
        .unwrap();
    fails(&o, "--hierarchy");
    let o = command()
        .args([
            "episode",
            "--driver",
            "programmed",
            "--mcts-iterations",
            "5",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    assert!(String::from_utf8_lossy(&o.stderr).contains("give --hierarchy FILE"));
    let o = command()
        .args(["episode", "--hierarchy"])
        .arg(programmed())
        .args(["--mcts-depth", "3"])
        .output()
        .unwrap();
    fails(&o, "--mcts-iterations");
}
