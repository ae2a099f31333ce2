//! `wisemove evaluate` and `wisemove episode --hierarchy` from the outside.

mod common;
use common::{command, fails, ok, programmed};

fn evaluate(jobs: &str, out: &std::path::Path) -> String {
    let o = command()
        .args(["evaluate", "--hierarchy"])
        .arg(programmed())
        .args(["--episodes", "120", "--seed", "5", "--jobs", jobs, "--json"])
        .arg(out)
        .output()
        .unwrap();
    ok(&o);
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn evaluation_is_deterministic_and_independent_of_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a.json"),
        dir.path().join("b.json"),
        dir.path().join("c.json"),
    );
    let out1 = evaluate("1", &a);
    let out2 = evaluate("2", &b);
    evaluate("1", &c);
    let ja = std::fs::read_to_string(&a).unwrap();
    assert_eq!(ja, std::fs::read_to_string(&b).unwrap());
    assert_eq!(ja, std::fs::read_to_string(&c).unwrap());
    assert_eq!(out1, out2);
    let v: serde_json::Value = serde_json::from_str(&ja).unwrap();
    assert_eq!(v["episodes"], 120);
    assert_eq!(v["batches"].as_array().unwrap().len(), 2);
    for k in ["success", "violation", "collision", "timeout"] {
        assert!(v[k].is_number(), "{k}");
    }
    assert!(
        out1.contains("Success") && out1.contains("LTL violation"),
        "{out1}"
    );
}

#[test]
fn option_evaluation_prints_its_success() {
    let o = command()
        .args([
            "evaluate",
            "--option",
            "Stop",
            "--episodes",
            "50",
            "--jobs",
            "2",
        ])
        .output()
        .unwrap();
    ok(&o);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("Stop") && out.contains("success"), "{out}");
    let o = command()
        .args(["evaluate", "--option", "Park", "--episodes", "5"])
        .output()
        .unwrap();
    fails(&o, "Park");
}

#[test]
fn a_bad_hierarchy_field_exits_2_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let h = dir.path().join("h.json");
    std::fs::write(
        &h,
        r#"{"options": {"KeepLane": {"policy": "programmed"}}, "high_level": {"policy": "programmed"}, "additonal_ltl": true}"#,
    )
    .unwrap();
    let out = dir.path().join("out.json");
    let o = command()
        .args(["evaluate", "--episodes", "5", "--hierarchy"])
        .arg(&h)
        .arg("--json")
        .arg(&out)
        .output()
        .unwrap();
    fails(&o, "additonal_ltl");
    assert!(!out.exists(), "no partial output");
}

#[test]
fn a_hierarchy_episode_trace_names_the_running_option() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.jsonl");
    let o = command()
        .args(["episode", "--hierarchy"])
        .arg(programmed())
        .args(["--seed", "3", "--trace"])
        .arg(&t)
        .output()
        .unwrap();
    ok(&o);
    let text = std::fs::read_to_string(&t).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let steps = &lines[1..lines.len() - 1];
    assert!(steps.iter().all(|s| s["option"].is_string()));
    let names: std::collections::BTreeSet<&str> = steps
        .iter()
        .map(|s| s["option"].as_str().unwrap())
        .collect();
    assert!(
        names.contains("Stop") && names.contains("Wait"),
        "{names:?}"
    );
    assert_eq!(lines.last().unwrap()["outcome"], "success");
}
