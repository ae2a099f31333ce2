//! The runtime shield from the outside: `--shield`/`--no-shield` on `evaluate` and
//! `episode`, a hierarchy file's `shield` block, and what is refused.

mod common;
use common::{command, fails, ok, programmed, refused, s};

/// The programmed hierarchy with `shield` as its shield block, in `dir`.
fn with_shield(dir: &std::path::Path, shield: serde_json::Value) -> std::path::PathBuf {
    let mut config = common::json(&programmed());
    config["shield"] = shield;
    let path = dir.join("shielded.json");
    std::fs::write(&path, config.to_string()).unwrap();
    path
}

#[test]
fn evaluate_with_the_shield_says_so_and_the_flags_switch_the_files_shield() {
    let dir = tempfile::tempdir().unwrap();
    let shielded = with_shield(
        dir.path(),
        serde_json::json!({"kind": "option", "copies": 2, "horizon_steps": 20}),
    );
    let run = |extra: &[&str]| {
        let o = command()
            .args(["evaluate", "--hierarchy", s(&shielded), "--episodes", "4"])
            .args(["--seed", "40"])
            .args(extra)
            .output()
            .unwrap();
        ok(&o)
    };
    let on = run(&[]);
    assert!(
        on.contains(
            "shielded (2 copies, 20 steps, veto above 0 unsafe, fallback Stop, believed model)"
        ),
        "{on}"
    );
    let off = run(&["--no-shield"]);
    assert!(!off.contains("shielded ("), "{off}");
    let o = command()
        .args([
            "evaluate",
            "--hierarchy",
            s(&programmed()),
            "--episodes",
            "2",
        ])
        .arg("--shield")
        .output()
        .unwrap();
    assert!(ok(&o).contains("shielded (8 copies, 30 steps"));
    let o = command()
        .args([
            "evaluate",
            "--hierarchy",
            s(&programmed()),
            "--episodes",
            "2",
        ])
        .args(["--shield", "--no-shield"])
        .output()
        .unwrap();
    refused(&o);
}

#[test]
fn a_shielded_episode_records_its_vetoes_and_brakes_in_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let mut acted = 0;
    for seed in 40..46 {
        let trace = dir.path().join(format!("{seed}.jsonl"));
        let o = command()
            .args(["episode", "--hierarchy", s(&programmed()), "--shield"])
            .args(["--seed", &seed.to_string(), "--trace", s(&trace)])
            .output()
            .unwrap();
        ok(&o);
        for line in std::fs::read_to_string(&trace).unwrap().lines() {
            let v: serde_json::Value = serde_json::from_str(line).unwrap();
            if let Some(shield) = v.get("decision").and_then(|d| d.get("shield")) {
                let chosen = v["decision"]["chosen"].as_str().unwrap();
                let vetoed: Vec<&str> = shield["vetoed"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_str().unwrap())
                    .collect();
                assert!(!vetoed.is_empty());
                assert!(shield["fallback"].as_bool().unwrap() || !vetoed.contains(&chosen));
                acted += 1;
            }
            acted += usize::from(v.get("shield_brake") == Some(&serde_json::json!(true)));
        }
    }
    assert!(acted > 0, "the shield never acted in these episodes");
}

#[test]
fn a_bad_shield_block_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (block, field) in [
        (
            serde_json::json!({"kind": "option", "copies": 0}),
            "shield.copies",
        ),
        (
            serde_json::json!({"kind": "option", "horizon_steps": 0}),
            "shield.horizon_steps",
        ),
        (
            serde_json::json!({"kind": "option", "copies": 100000, "horizon_steps": 1000}),
            "shield.copies",
        ),
        (
            serde_json::json!({"kind": "option", "max_unsafe_fraction": 1.5}),
            "shield.max_unsafe_fraction",
        ),
        (
            serde_json::json!({"kind": "option", "action": {"copies": 0}}),
            "shield.action.copies",
        ),
        (
            serde_json::json!({"kind": "option", "fallback": "Park"}),
            "unknown option `Park`",
        ),
        (serde_json::json!({"kind": "option", "copiez": 3}), "copiez"),
    ] {
        let path = with_shield(dir.path(), block);
        let o = command()
            .args(["evaluate", "--hierarchy", s(&path), "--episodes", "2"])
            .output()
            .unwrap();
        fails(&o, field);
    }
    // a fallback the hierarchy lacks
    let mut config = common::json(&programmed());
    config["options"].as_object_mut().unwrap().remove("Stop");
    config["shield"] = serde_json::json!({"kind": "option"});
    let path = dir.path().join("stopless.json");
    std::fs::write(&path, config.to_string()).unwrap();
    let o = command()
        .args(["evaluate", "--hierarchy", s(&path), "--episodes", "2"])
        .output()
        .unwrap();
    fails(
        &o,
        "shield.fallback: Stop is not an option of this hierarchy",
    );
}
