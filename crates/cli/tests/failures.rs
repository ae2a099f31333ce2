//! `wisemove evaluate --episodes-out / --render-failures`: every episode recorded,
//! every recorded failure replayed by `wisemove episode`, bad arguments refused.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn wisemove() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wisemove"))
}

/// Programmed options under a random high level: it fails often, in every way.
fn random_high_level(dir: &Path) -> PathBuf {
    let path = dir.join("random-high.json");
    std::fs::write(
        &path,
        r#"{"options": {"KeepLane": {"policy": "programmed"}, "Stop": {"policy": "programmed"},
            "Wait": {"policy": "programmed"}, "Follow": {"policy": "programmed"},
            "ChangeLane": {"policy": "programmed"}},
            "high_level": {"policy": "random"}}"#,
    )
    .unwrap();
    path
}

fn records(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Evaluates with `planner` flags, records and renders at most 2 failures; checks
/// that every recorded failure replays through `episode` to the same end.
fn failures_replay(planner: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let h = random_high_level(dir.path());
    let (episodes, report, render) = (
        dir.path().join("e.jsonl"),
        dir.path().join("r.json"),
        dir.path().join("failures"),
    );
    let o = wisemove()
        .args(["evaluate", "--episodes", "8", "--seed", "40", "--jobs", "2"])
        .arg("--hierarchy")
        .arg(&h)
        .args(planner)
        .arg("--episodes-out")
        .arg(&episodes)
        .arg("--json")
        .arg(&report)
        .arg("--render-failures")
        .arg(&render)
        .args(["--max", "2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = String::from_utf8(o.stdout).unwrap();
    let recs = records(&episodes);
    assert_eq!(recs.len(), 8);
    let seeds: Vec<u64> = recs.iter().map(|r| r["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, (40..48).collect::<Vec<_>>());
    let failed: Vec<&Value> = recs.iter().filter(|r| r["outcome"] != "success").collect();
    assert!(!failed.is_empty(), "a random high level fails: {recs:?}");
    // the summary ends with the breakdown and the first failing seed
    assert!(summary.contains("failures by reason"), "{summary}");
    let first = failed[0]["seed"].as_u64().unwrap().to_string();
    assert!(summary.contains(&first), "{summary}");
    // the report's breakdown counts the records
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    for (outcome, key) in [("collision", "collisions"), ("violation", "violations")] {
        let counted: u64 = r["reasons"][key]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        let recorded = recs.iter().filter(|e| e["outcome"] == outcome).count() as u64;
        assert_eq!(counted, recorded, "{outcome}: {}", r["reasons"]);
    }
    for rec in &recs {
        let options = rec["options"].as_array().unwrap();
        assert!(!options.is_empty());
        match rec.get("simulations") {
            // MCTS records one budget per decision
            Some(s) => assert_eq!(s.as_array().unwrap().len(), options.len(), "{rec}"),
            None => assert!(planner.is_empty(), "{rec}"),
        }
        match rec["outcome"].as_str().unwrap() {
            "collision" => {
                assert!(rec["vehicle"].as_u64().unwrap() >= 1 && rec["collision"].is_string())
            }
            "violation" => assert!(rec["rule"].is_string()),
            _ => {}
        }
    }
    for rec in &failed {
        let seed = rec["seed"].as_u64().unwrap().to_string();
        let o = wisemove()
            .args(["episode", "--hierarchy"])
            .arg(&h)
            .args(planner)
            .args(["--seed", &seed, "--json", "-"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let again: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(again["outcome"], rec["outcome"], "seed {seed}");
        assert_eq!(again["reason"], rec["reason"], "seed {seed}");
        assert_eq!(again["steps"], rec["steps"], "seed {seed}");
    }
    // the first two failures are rendered and listed
    let index = std::fs::read_to_string(render.join("index.html")).unwrap();
    for rec in failed.iter().take(2) {
        let name = format!("seed-{}-{}", rec["seed"], rec["outcome"].as_str().unwrap());
        assert!(render.join(format!("{name}.gif")).is_file(), "{name}");
        assert!(render.join(format!("{name}.html")).is_file(), "{name}");
        assert!(index.contains(&format!("{name}.html")), "{index}");
    }
    let files = std::fs::read_dir(&render).unwrap().count();
    assert_eq!(files, 1 + 2 * failed.len().min(2));
}

#[test]
fn recorded_failures_replay_through_episode_without_a_planner() {
    failures_replay(&[]);
}

#[test]
fn recorded_failures_replay_through_episode_with_mcts() {
    failures_replay(&["--mcts-iterations", "4", "--mcts-depth", "2"]);
}

#[test]
fn only_the_chosen_outcome_is_rendered() {
    let dir = tempfile::tempdir().unwrap();
    let h = random_high_level(dir.path());
    let render = dir.path().join("out");
    std::fs::create_dir(&render).unwrap(); // an empty folder is accepted
    let o = wisemove()
        .args(["evaluate", "--episodes", "10", "--seed", "0", "--hierarchy"])
        .arg(&h)
        .arg("--render-failures")
        .arg(&render)
        .args(["--outcome", "violation", "--max", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<String> = std::fs::read_dir(&render)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.contains(&"index.html".to_string()), "{names:?}");
    let replays: Vec<&String> = names
        .iter()
        .filter(|n| n.ends_with(".html") && *n != "index.html")
        .collect();
    assert_eq!(replays.len(), 1, "seeds 0-9 hold violations: {names:?}");
    assert!(
        replays.iter().all(|n| n.ends_with("-violation.html")),
        "{names:?}"
    );
}

#[test]
fn bad_failure_arguments_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let h = random_high_level(dir.path());
    let full = dir.path().join("full");
    std::fs::create_dir(&full).unwrap();
    std::fs::write(full.join("old.txt"), "x").unwrap();
    let file = dir.path().join("plain.txt");
    std::fs::write(&file, "x").unwrap();
    let episodes = dir.path().join("e.jsonl");
    let fresh = dir.path().join("fresh");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--render-failures".into(), full.display().to_string()],
            "not empty",
        ),
        (
            vec![
                "--render-failures".into(),
                file.join("out").display().to_string(),
            ],
            "plain.txt",
        ),
        (
            vec!["--render-failures".into(), file.display().to_string()],
            "plain.txt",
        ),
        (
            vec![
                "--render-failures".into(),
                fresh.display().to_string(),
                "--max".into(),
                "0".into(),
            ],
            "--max 0",
        ),
        (
            vec![
                "--render-failures".into(),
                fresh.display().to_string(),
                "--outcome".into(),
                "crash".into(),
            ],
            "crash",
        ),
        (vec!["--max".into(), "3".into()], "--render-failures"),
        (
            vec![
                "--episodes-out".into(),
                file.join("e.jsonl").display().to_string(),
            ],
            "plain.txt",
        ),
    ];
    for (extra, says) in cases {
        let mut cmd = wisemove();
        cmd.args(["evaluate", "--episodes", "3", "--hierarchy"])
            .arg(&h);
        if !extra.contains(&"--episodes-out".to_string()) {
            cmd.arg("--episodes-out").arg(&episodes);
        }
        let o = cmd.args(&extra).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(o.stdout.is_empty(), "{extra:?}");
        assert!(err.contains(says), "{extra:?}: {err}");
        assert!(
            !episodes.exists() && !fresh.exists(),
            "{extra:?}: nothing written"
        );
    }
    let o = wisemove()
        .args([
            "evaluate",
            "--option",
            "Stop",
            "--episodes",
            "3",
            "--render-failures",
        ])
        .arg(&fresh)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty() && !fresh.exists());
    assert_eq!(std::fs::read_dir(&full).unwrap().count(), 1);
    let left = std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(left, 3, "random-high.json, full/, plain.txt");
}

#[test]
fn option_evaluations_record_their_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let episodes = dir.path().join("stop.jsonl");
    let o = wisemove()
        .args([
            "evaluate",
            "--option",
            "Stop",
            "--episodes",
            "20",
            "--seed",
            "7",
            "--jobs",
            "2",
        ])
        .arg("--episodes-out")
        .arg(&episodes)
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    let recs = records(&episodes);
    assert_eq!(recs.len(), 20);
    assert_eq!(recs[0]["seed"], 7);
    let successes = recs.iter().filter(|r| r["outcome"] == "success").count() as f64;
    assert_eq!(
        report["success"].as_f64().unwrap(),
        100.0 * successes / 20.0
    );
    for (why, n) in report["terminations"].as_object().unwrap() {
        let recorded = recs.iter().filter(|r| r["termination"] == *why).count() as u64;
        assert_eq!(n.as_u64().unwrap(), recorded, "{why}");
    }
}
