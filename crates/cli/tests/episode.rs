//! `wisemove episode`: the trace's exact shape, determinism, summary mode, bad input.

use std::path::PathBuf;

use serde_json::Value;

mod common;
use common::{fails, ok, refused, wisemove};

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("episode-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn run_trace(driver: &str, seed: &str, name: &str) -> (PathBuf, String) {
    let path = tmp(name);
    let out = wisemove(&[
        "episode",
        "--driver",
        driver,
        "--seed",
        seed,
        "--trace",
        path.to_str().unwrap(),
    ]);
    ok(&out);
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    k.sort_unstable();
    k
}

#[test]
fn the_trace_has_the_documented_shape() {
    let (_, text) = run_trace("programmed", "3", "shape.jsonl");
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() >= 3);

    let header = &lines[0]["header"];
    assert_eq!(header["seed"], 3);
    assert_eq!(header["dt"], 0.1);
    assert_eq!(header["wheelbase"], 1.7);
    let aps: Vec<&str> = header["aps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    for name in [
        "in_stop_region",
        "has_stopped_in_stop_region",
        "highest_priority",
        "goal_reached",
    ] {
        assert!(aps.contains(&name), "{name}");
    }
    let geometry = &header["geometry"];
    let square: Vec<f64> = serde_json::from_value(geometry["intersection"].clone()).unwrap();
    assert_eq!(square, vec![-4.0, 4.0, -4.0, 4.0]);
    let regions: Vec<[f64; 4]> = serde_json::from_value(geometry["stop_regions"].clone()).unwrap();
    assert_eq!(
        regions,
        vec![[-9.0, -4.0, -4.0, 4.0], [-4.0, 4.0, 4.0, 9.0]]
    );
    assert_eq!(geometry["lane_width"], 4.0);
    assert_eq!(header["scenario"]["vehicle"]["speed_limit"], 11.176);

    let steps = &lines[1..lines.len() - 1];
    for (k, line) in steps.iter().enumerate() {
        assert_eq!(line["step"], k as u64);
        assert_eq!(keys(&line["ego"]), vec!["psi", "theta", "v", "x", "y"]);
        assert_eq!(keys(&line["action"]), vec!["acc", "psi_dot"]);
        for v in line["vehicles"].as_array().unwrap() {
            assert_eq!(keys(v), vec!["id", "psi", "theta", "v", "x", "y"]);
        }
        let step_aps = line["aps"].as_object().unwrap();
        assert_eq!(step_aps.len(), aps.len());
        assert!(aps.iter().all(|a| step_aps[*a].is_boolean()));
        let verdicts = line["verdicts"].as_object().unwrap();
        assert!(verdicts.contains_key("stop_in_stop_region"));
        assert!(verdicts
            .values()
            .all(|v| ["true", "false", "undecided"].contains(&v.as_str().unwrap())));
    }
    let last = lines.last().unwrap();
    assert_eq!(keys(last), vec!["outcome", "reason", "steps"]);
    assert!(["success", "collision", "violation", "timeout"]
        .contains(&last["outcome"].as_str().unwrap()));
    assert_eq!(last["steps"], steps.len() as u64 - 1);
}

#[test]
fn same_seed_same_bytes() {
    for driver in ["programmed", "random"] {
        let (_, a) = run_trace(driver, "17", &format!("det-a-{driver}.jsonl"));
        let (_, b) = run_trace(driver, "17", &format!("det-b-{driver}.jsonl"));
        assert_eq!(a, b, "{driver}");
        let (_, c) = run_trace(driver, "18", &format!("det-c-{driver}.jsonl"));
        assert_ne!(a, c, "{driver}");
    }
}

#[test]
fn the_old_name_of_the_programmed_driver_still_works() {
    let (_, new) = run_trace("programmed", "5", "name-new.jsonl");
    let (_, old) = run_trace("aggressive", "5", "name-old.jsonl");
    assert_eq!(new, old);
}

#[test]
fn gif_and_html_are_written_next_to_the_trace() {
    let (gif, html) = (tmp("ep.gif"), tmp("ep.html"));
    let trace = tmp("ep.jsonl");
    let out = wisemove(&[
        "episode",
        "--seed",
        "1",
        "--trace",
        trace.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
    ]);
    ok(&out);
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    assert!(std::fs::read_to_string(&html).unwrap().contains("<html"));
}

#[test]
fn summary_mode_counts_every_episode() {
    let out = wisemove(&["episode", "--episodes", "30", "--seed", "5", "--json"]);
    ok(&out);
    let c: Value = serde_json::from_slice(&out.stdout).unwrap();
    let sum: u64 = ["success", "collision", "violation", "timeout"]
        .iter()
        .map(|k| c[k].as_u64().unwrap())
        .sum();
    assert_eq!(c["episodes"], 30);
    assert_eq!(sum, 30);
    assert_eq!(c["collision"], 0);
    assert_eq!(c["violation"], 0);
}

#[test]
fn a_scenario_file_overrides_the_defaults() {
    let scenario = tmp("short.json");
    std::fs::write(
        &scenario,
        r#"{"max_steps": 7, "ego": {"front_min": -47.0, "front_max": -47.0}}"#,
    )
    .unwrap();
    let out = wisemove(&[
        "episode",
        "--scenario",
        scenario.to_str().unwrap(),
        "--json",
    ]);
    ok(&out);
    let o: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(o["outcome"], "timeout");
    assert_eq!(o["steps"], 7);
}

#[test]
fn a_bad_scenario_file_is_an_error_naming_the_field() {
    let scenario = tmp("bad.json");
    std::fs::write(&scenario, r#"{"road": {"lane_widht": 3.0}}"#).unwrap();
    let trace = tmp("never.jsonl");
    let out = wisemove(&[
        "episode",
        "--scenario",
        scenario.to_str().unwrap(),
        "--trace",
        trace.to_str().unwrap(),
    ]);
    let err = refused(&out);
    assert!(err.contains("lane_widht"), "{err}");
    assert!(out.stdout.is_empty());
    assert!(!trace.exists(), "no output file on error");

    std::fs::write(&scenario, r#"{"traffic": {"max_others": 9}}"#).unwrap();
    let out = wisemove(&["episode", "--scenario", scenario.to_str().unwrap()]);
    fails(&out, "traffic.max_others");

    let out = wisemove(&["episode", "--scenario", "/nonexistent/scenario.json"]);
    assert_eq!(out.status.code(), Some(2));
}
