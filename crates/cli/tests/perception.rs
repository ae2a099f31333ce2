//! Perception from the outside: the shipped stress files load and run, and a bad
//! `perception` block is refused before any work, naming the field.

mod common;
use common::{command, fails, ok, repo_file, s};

#[test]
fn bad_perception_blocks_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let building = serde_json::json!({"x_min": -50, "x_max": -6, "y_min": 6, "y_max": 50});
    let cases = [
        (
            serde_json::json!({"occluders": [building, building,
                {"x_min": -10, "x_max": -5, "y_min": -2, "y_max": 10}]}),
            "perception.occluders[2]",
        ),
        (
            serde_json::json!({"occluders": [{"x_min": -50, "x_max": -50, "y_min": 6, "y_max": 50}]}),
            "perception.occluders[0]`: has no area",
        ),
        (serde_json::json!({"range": -1.0}), "perception.range"),
        (
            serde_json::json!({"miss_probability": 1.5}),
            "perception.miss_probability",
        ),
        (
            serde_json::json!({"noise": {"speed": -0.1}}),
            "perception.noise.speed",
        ),
        (
            serde_json::json!({"sensor_ahead": 3.0}),
            "perception.sensor_ahead",
        ),
        (serde_json::json!({"memroy": 1.0}), "unknown field `memroy`"),
    ];
    for (i, (block, needle)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.json"));
        std::fs::write(
            &path,
            serde_json::json!({ "perception": block }).to_string(),
        )
        .unwrap();
        let out = dir.path().join(format!("t{i}.jsonl"));
        let o = command()
            .args(["episode", "--scenario", s(&path), "--trace", s(&out)])
            .output()
            .unwrap();
        fails(&o, needle);
        assert!(!out.exists(), "nothing written for case {i}");
    }
}

#[test]
fn the_shipped_perception_files_run() {
    for file in [
        "configs/stress/occluded.json",
        "configs/stress/noisy.json",
        "configs/two_way_stop/occluded.json",
    ] {
        let o = command()
            .args(["episode", "--scenario", s(&repo_file(file)), "--seed", "3"])
            .output()
            .unwrap();
        ok(&o);
    }
}

#[test]
fn reproduce_table3_trains_on_the_scenario_file_and_refuses_another_world() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = repo_file("configs/stress/occluded.json");
    let out = dir.path().join("t3");
    let o = command()
        .args([
            "reproduce",
            "table3",
            "--world",
            "two_way_stop",
            "--scenario",
            s(&scenario),
            "--quick",
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    fails(&o, "disagree");
    assert!(!out.exists());
    let o = command()
        .args([
            "reproduce",
            "table3",
            "--scenario",
            s(&scenario),
            "--quick",
            "--steps-low",
            "200",
            "--steps-high",
            "20",
            "--episodes",
            "2",
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    ok(&o);
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("hierarchy.json")).unwrap())
            .unwrap();
    assert_eq!(written["scenario"]["perception"]["range"], 60.0);
    assert_eq!(
        written["scenario"]["perception"]["occluders"]
            .as_array()
            .map(Vec::len),
        Some(4)
    );
}
