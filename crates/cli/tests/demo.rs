//! `wisemove demo`: the shipped learned hierarchy runs one episode from the repo's
//! files alone, prints its outcome and options, writes the replay; bad input leaves
//! nothing behind.

use std::path::Path;

mod common;
use common::{fails, ok, repo_file, s, wisemove};

/// Runs the demo of `hierarchy` into a new folder; checks what it printed against
/// the trace it wrote, and the replay files.
fn demo_runs(hierarchy: &Path, extra: &[&str]) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let mut args = vec!["demo", "--hierarchy", s(hierarchy), "--out", s(&out)];
    args.extend_from_slice(extra);
    let o = wisemove(&args);
    ok(&o);
    let stdout = String::from_utf8(o.stdout).unwrap();
    let gif = std::fs::read(out.join("demo.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"), "not a GIF");
    let html = std::fs::read_to_string(out.join("demo.html")).unwrap();
    assert!(html.contains("<html"), "not an HTML page");
    let trace = std::fs::read_to_string(out.join("demo.jsonl")).unwrap();
    let last: serde_json::Value = serde_json::from_str(trace.lines().last().unwrap()).unwrap();
    let outcome = last["outcome"].as_str().unwrap();
    let first = stdout.lines().next().unwrap();
    assert!(first.contains(&format!(": {outcome} after ")), "{first}");
    // One printed line per run of consecutive steps with the same option.
    let mut runs: Vec<String> = Vec::new();
    for line in trace.lines().skip(1) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        if let Some(option) = v["option"].as_str() {
            if runs.last().map(String::as_str) != Some(option) {
                runs.push(option.to_owned());
            }
        }
    }
    let printed: Vec<&str> = stdout
        .lines()
        .skip(1)
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(printed, runs);
    assert!(!runs.is_empty());
    stdout
}

#[test]
fn the_shipped_learned_hierarchy_runs_from_the_repository() {
    let stdout = demo_runs(&repo_file("configs/learned.json"), &[]);
    assert!(stdout.contains("(seed 6)"), "{stdout}");
}

#[test]
fn a_programmed_hierarchy_and_planner_overrides_work_too() {
    let stdout = demo_runs(
        &repo_file("configs/programmed.json"),
        &["--seed", "3", "--mcts-iterations", "10"],
    );
    assert!(stdout.contains("(seed 3)"), "{stdout}");
    // MCTS records its decisions.
    assert!(stdout.contains("decision"), "{stdout}");
}

#[test]
fn bad_input_is_refused_and_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let missing = tmp.path().join("missing.json");
    let o = wisemove(&["demo", "--hierarchy", s(&missing), "--out", s(&out)]);
    fails(&o, "missing.json");
    assert!(!out.exists(), "a failed demo left its folder");

    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = wisemove(&[
        "demo",
        "--hierarchy",
        s(&repo_file("configs/programmed.json")),
        "--out",
        s(&file),
    ]);
    fails(&o, "not a folder");
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}
