//! The second world from the command line: a scenario file picks it, every command
//! runs on it through the same world interface, and what belongs to another world
//! is refused before any work.

mod common;
use common::{fails, json, ok, repo_file, s, wisemove};

#[test]
fn the_shipped_programmed_hierarchy_runs_on_the_two_way_stop() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("r.json");
    let h = repo_file("configs/two_way_stop/programmed.json");
    let text = ok(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&h),
        "--episodes",
        "60",
        "--jobs",
        "2",
        "--json",
        s(&report),
    ]));
    assert!(text.contains("Success"), "{text}");
    let r = json(&report);
    assert!(r["success"].as_f64().unwrap() >= 95.0, "{r}");
    assert_eq!(r["collision"].as_f64(), Some(0.0), "{r}");
    assert!(
        r["interaction"]["gaps_rejected"].as_u64().unwrap() > 0,
        "{r}"
    );
    assert_eq!(r["reasons"]["violations"]["yield_to_major_road"], 0, "{r}");

    // a trace records the world, its one stop region and its own AP
    let trace = dir.path().join("t.jsonl");
    ok(&wisemove(&[
        "episode",
        "--hierarchy",
        s(&h),
        "--seed",
        "4",
        "--trace",
        s(&trace),
    ]));
    let header: serde_json::Value = serde_json::from_str(
        std::fs::read_to_string(&trace)
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    let header = &header["header"];
    assert_eq!(header["scenario"]["world"], "two_way_stop");
    assert_eq!(
        header["geometry"]["stop_regions"].as_array().unwrap().len(),
        1
    );
    assert!(header["aps"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == "gap_is_safe"));
}

#[test]
fn another_worlds_field_an_unknown_world_or_ap_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let episode = |scenario: &std::path::Path| {
        wisemove(&[
            "episode",
            "--driver",
            "programmed",
            "--scenario",
            s(scenario),
        ])
    };
    fails(
        &episode(&write("unknown.json", r#"{"world": "roundabout"}"#)),
        "`world`",
    );
    fails(
        &episode(&write("foreign.json", r#"{"gap": {"time_margin": 2}}"#)),
        "`gap`: belongs to the two_way_stop world",
    );
    // the two-way stop's specification on the all-way stop names an AP it lacks
    let spec = repo_file("configs/two_way_stop/options.json");
    let h = write(
        "h.json",
        &format!(
            r#"{{"spec": {:?}, "options": {{"KeepLane": {{"policy": "programmed"}}}}, "high_level": {{"policy": "programmed"}}}}"#,
            s(&spec)
        ),
    );
    fails(
        &wisemove(&["evaluate", "--hierarchy", s(&h), "--episodes", "2"]),
        "options.Wait.precondition",
    );
    let out = dir.path().join("t3");
    fails(
        &wisemove(&[
            "reproduce",
            "table3",
            "--quick",
            "--world",
            "roundabout",
            "--out",
            s(&out),
        ]),
        "unknown world `roundabout`",
    );
    assert!(!out.exists());
}
