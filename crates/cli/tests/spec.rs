//! `wisemove spec check` and `train low --spec`: the options specification from the
//! command line.

mod common;

use common::{ok, refused, repo_file, wisemove};

fn shipped() -> String {
    repo_file("configs/options.json").display().to_string()
}

/// Bad input: refused (exit code 2, nothing on stdout), with every needle in the
/// message.
fn assert_bad(args: &[&str], needles: &[&str]) {
    let err = refused(&wisemove(args));
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}: {err}");
    }
}

#[test]
fn the_shipped_spec_checks_and_prints_every_options_formulas() {
    let text = ok(&wisemove(&["spec", "check", &shipped()]));
    for needle in [
        "KeepLane",
        "ChangeLane",
        "G((has_stopped_in_stop_region and in_stop_region) U highest_priority)",
        "keep_moving: X G(not stopped_now)",
        "every formula compiles",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
}

#[test]
fn a_bad_spec_names_the_option_the_field_and_the_caret() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped()).unwrap();
    let write = |name: &str, text: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let bad_formula = write(
        "bad.json",
        text.replace("\"F lane_change_done\"", "\"F (lane_change_done\""),
    );
    assert_bad(
        &["spec", "check", &bad_formula],
        &["options.ChangeLane.success", "^"],
    );
    let unknown_ap = write(
        "ap.json",
        text.replace("G(not veh_ahead_too_close)", "G(not veh_ahead_to_close)"),
    );
    assert_bad(
        &["spec", "check", &unknown_ap],
        &[
            "options.KeepLane.additional[1].formula",
            "veh_ahead_too_close",
        ],
    );
    let duplicate = write(
        "dup.json",
        text.replacen("\"stay_in_lane\"", "\"keep_distance\"", 1),
    );
    assert_bad(
        &["spec", "check", &duplicate],
        &["keep_distance", "used twice"],
    );
    let missing = write(
        "missing.json",
        text.replacen("\"success_at_goal\": \"true\",", "", 1),
    );
    assert_bad(
        &["spec", "check", &missing],
        &["missing field `success_at_goal`"],
    );
    assert_bad(
        &["spec", "check", "/nonexistent/options.json"],
        &["/nonexistent/options.json"],
    );
    // train low refuses it before any folder is made
    let out = dir.path().join("run");
    assert_bad(
        &[
            "train",
            "low",
            "--option",
            "Stop",
            "--steps",
            "10",
            "--spec",
            &bad_formula,
            "--out",
            out.to_str().unwrap(),
        ],
        &["options.ChangeLane.success"],
    );
    assert!(!out.exists());
}

#[test]
fn a_run_trained_with_a_spec_carries_it_in_run_json_and_hierarchy_json() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped()).unwrap();
    // Stop without its additional properties
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["options"]["Stop"]["additional"] = serde_json::json!([]);
    let spec = dir.path().join("mine.json");
    std::fs::write(&spec, v.to_string()).unwrap();
    let out = dir.path().join("run");
    let o = wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--steps",
        "50",
        "--validations",
        "0",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in ["run.json", "hierarchy.json"] {
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(file)).unwrap()).unwrap();
        assert_eq!(
            doc["spec"]["options"]["Stop"]["additional"],
            serde_json::json!([]),
            "{file}"
        );
        assert_eq!(
            doc["spec"]["options"]["Wait"]["precondition"],
            "G((has_stopped_in_stop_region and in_stop_region) U highest_priority)",
            "{file}"
        );
    }
    // the hierarchy file it wrote loads and evaluates with that spec
    let o = wisemove(&[
        "evaluate",
        "--hierarchy",
        out.join("hierarchy.json").to_str().unwrap(),
        "--option",
        "Stop",
        "--episodes",
        "3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_verdict_run_keeps_its_last_policy_and_records_its_profile() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    // selection contradicts the verdict profile: refused before any folder
    assert_bad(
        &[
            "train",
            "low",
            "--option",
            "KeepLane",
            "--steps",
            "40",
            "--profile",
            "verdict",
            "--validations",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
        &["verdict profile keeps the run's last policy"],
    );
    assert!(!out.exists());
    let o = wisemove(&[
        "train",
        "low",
        "--option",
        "KeepLane",
        "--steps",
        "40",
        "--profile",
        "verdict",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("profile verdict"), "{text}");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["profile"], "verdict");
    assert_eq!(run["selection"]["validations"], 0);
    let h: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("hierarchy.json")).unwrap())
            .unwrap();
    assert_eq!(h["profile"], "verdict");
}

/// A spec that names an AP of the other world only is refused by every command
/// that takes `--spec` on the default world, before any work.
#[test]
fn every_spec_flag_checks_the_worlds_aps() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(shipped()).unwrap()).unwrap();
    v["options"]["Stop"]["success"] = serde_json::json!("F gap_is_safe");
    let spec = dir.path().join("two_way_only.json");
    std::fs::write(&spec, v.to_string()).unwrap();
    let spec = spec.to_str().unwrap();
    assert_bad(
        &[
            "evaluate",
            "--option",
            "Stop",
            "--episodes",
            "2",
            "--spec",
            spec,
        ],
        &["options.Stop.success", "gap_is_safe"],
    );
    let out = dir.path().join("run");
    assert_bad(
        &[
            "train",
            "low",
            "--option",
            "Stop",
            "--steps",
            "10",
            "--validations",
            "0",
            "--spec",
            spec,
            "--out",
            out.to_str().unwrap(),
        ],
        &["options.Stop.success", "gap_is_safe"],
    );
    assert!(!out.exists());
}
