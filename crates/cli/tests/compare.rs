//! `wisemove compare` from the outside: the grid's rows in the table and the JSON,
//! the chart, independence of `--jobs` (but for the timings), bad input refused
//! before any work.

mod common;
use common::{command, fails, json, ok, programmed, s};

/// The rows of a comparison of the programmed hierarchy with `--mcts 2`.
const ROWS: [&str; 8] = [
    "programmed, high level",
    "programmed, high level, shield",
    "programmed + MCTS 2",
    "programmed + MCTS 2, shield",
    "programmed",
    "programmed, shield",
    "random high level",
    "random high level, shield",
];

#[test]
fn a_small_comparison_prints_its_rows_and_writes_json_and_a_chart() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("out/compare.json");
    let chart = dir.path().join("compare.png");
    let o = command()
        .args(["compare", "--hierarchy", s(&programmed())])
        .args(["--episodes", "6", "--seed", "3", "--mcts", "2"])
        .args(["--json", s(&report), "--plot", s(&chart)])
        .output()
        .unwrap();
    let text = ok(&o);
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("6 episodes per row, seeds 3 to 8"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("planner") && lines[1].contains("p99 ms"),
        "{text}"
    );
    for (line, row) in lines[2..10].iter().zip(ROWS) {
        // the label, then the numbers (a shorter label is not a prefix match)
        let rest = line
            .strip_prefix(row)
            .unwrap_or_else(|| panic!("{row}: {line}"));
        let first = rest.split_whitespace().next().unwrap();
        assert!(first.parse::<f64>().is_ok(), "{row}: {line}");
    }
    let v = json(&report);
    assert_eq!(v["episodes"], 6);
    assert_eq!(v["mcts"], serde_json::json!([2]));
    let groups = v["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 1);
    let rows = groups[0]["rows"].as_array().unwrap();
    let labels: Vec<&str> = rows.iter().map(|r| r["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ROWS);
    for r in rows {
        let shield = r["shield"].as_bool().unwrap();
        assert_eq!(r["planning"]["shield"]["kind"] == "option", shield, "{r}");
        let sum: f64 = ["success", "violation", "collision", "timeout"]
            .iter()
            .map(|k| r[k].as_f64().unwrap())
            .sum();
        assert!((sum - 100.0).abs() < 1e-9, "{r}");
        assert!(r["decisions"].as_u64().unwrap() >= 6, "{r}");
        assert!(r["timing"]["p99_ms"].as_f64().unwrap() >= 0.0);
        if !shield {
            assert_eq!(r["shield_vetoes"], 0, "{r}");
        }
    }
    assert_eq!(rows[2]["kind"]["mcts"]["iterations"], 2);
    assert_eq!(rows[2]["planning"]["planner"]["iterations"], 2);
    let png = std::fs::read(&chart).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

/// The report with what may differ between runs (the timings and the thread
/// count) removed.
fn without_timings(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("jobs");
    for g in v["groups"].as_array_mut().unwrap() {
        for r in g["rows"].as_array_mut().unwrap() {
            assert!(r.as_object_mut().unwrap().remove("timing").is_some());
        }
    }
    v
}

#[test]
fn threads_change_nothing_but_the_timings() {
    let run = |jobs: &str| {
        let o = command()
            .args(["compare", "--hierarchy", s(&programmed())])
            .args(["--episodes", "8", "--seed", "11", "--mcts", "3", "--json"])
            .args(["--jobs", jobs])
            .output()
            .unwrap();
        serde_json::from_str::<serde_json::Value>(&ok(&o)).unwrap()
    };
    let (a, b) = (run("1"), run("2"));
    assert_eq!(a["jobs"], 1);
    assert_eq!(b["jobs"], 2);
    assert_eq!(without_timings(a), without_timings(b));
}

#[test]
fn scenarios_replace_the_hierarchies_own_and_shield_rows_can_be_left_out() {
    let o = command()
        .args(["compare", "--hierarchy", s(&programmed())])
        .args([
            "--episodes",
            "2",
            "--mcts",
            "1",
            "--no-shield-rows",
            "--json",
        ])
        .args(["--scenario", "configs/stress/combined.json"])
        .args(["--scenario", "configs/stress/dense-arrivals.json"])
        .current_dir(common::repo_file(""))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&ok(&o)).unwrap();
    let groups = v["groups"].as_array().unwrap();
    let names: Vec<&str> = groups
        .iter()
        .map(|g| g["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "configs/stress/combined.json",
            "configs/stress/dense-arrivals.json"
        ]
    );
    for g in groups {
        let rows = g["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 4, "{g}");
        assert!(rows.iter().all(|r| r["shield"] == false));
    }
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let h = programmed();
    let base = ["compare", "--hierarchy", s(&h), "--episodes", "1"];
    let run = |extra: &[&str]| command().args(base).args(extra).output().unwrap();
    // no hierarchy at all
    let o = command()
        .args(["compare", "--episodes", "1"])
        .output()
        .unwrap();
    fails(&o, "--hierarchy");
    let zero = command()
        .args(["compare", "--hierarchy", s(&h), "--episodes", "0"])
        .output()
        .unwrap();
    fails(&zero, "--episodes must be at least 1");
    fails(&run(&["--jobs", "0"]), "--jobs");
    let missing = dir.path().join("nope.json");
    fails(&run(&["--scenario", s(&missing)]), "nope.json");
    let bad_scenario = dir.path().join("bad.json");
    std::fs::write(&bad_scenario, r#"{"traffic": {"arrival_rat": 0.2}}"#).unwrap();
    fails(&run(&["--scenario", s(&bad_scenario)]), "arrival_rat");
    fails(&run(&["--mcts", "10,x"]), "--mcts");
    fails(&run(&["--mcts", "0"]), "--mcts: 0 iterations");
    fails(&run(&["--mcts", "4,4"]), "--mcts: 4 is listed twice");
    fails(
        &command()
            .args(["compare", "--hierarchy", s(&missing), "--episodes", "1"])
            .output()
            .unwrap(),
        "nope.json",
    );
    // output paths: under a file, a folder
    let file = dir.path().join("plain.txt");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("chart.png");
    fails(&run(&["--plot", s(&under)]), "--plot");
    fails(&run(&["--json", s(dir.path())]), "--json");
    let same = dir.path().join("same.json");
    fails(
        &run(&["--json", s(&same), "--plot", s(&same)]),
        "the same path",
    );
    // nothing was written
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
}
