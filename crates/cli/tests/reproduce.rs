//! `wisemove reproduce table2|table3 --quick`: the pipeline and the output shape (not
//! the numbers), resumption by stage, independence of --jobs, and bad input.

use serde_json::Value;

mod common;
use common::{fails, json, ok, repo_file, s, wisemove};

/// The table's numbers (everything but the wall time).
fn numbers(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("wall_seconds");
    v
}

#[test]
fn table2_quick_has_the_papers_shape_and_resumes_by_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t2");
    let stdout = ok(&wisemove(&[
        "reproduce",
        "table2",
        "--quick",
        "--jobs",
        "2",
        "--out",
        s(&out),
    ]));
    assert!(stdout.contains("Add'l LTL"), "{stdout}");
    assert!(
        stdout.contains("78.1 (29.4)") && stdout.contains("7.7 (21.4)"),
        "{stdout}"
    );
    assert!(stdout.contains("20 stages run, 0 already done"), "{stdout}");
    let t = json(&out.join("table2.json"));
    assert_eq!(t["table"], 2);
    assert_eq!(
        (t["steps"].as_u64(), t["episodes"].as_u64()),
        (Some(2000), Some(20))
    );
    for row in ["with", "without"] {
        let cells = t[row].as_object().unwrap();
        let names: Vec<&str> = cells.keys().map(String::as_str).collect();
        assert_eq!(names.len(), 5, "{names:?}");
        for c in cells.values() {
            assert_eq!(c["trials"], 2);
            let values = c["values"].as_array().unwrap();
            assert_eq!(values.len(), 2);
            let mean = values.iter().map(|v| v.as_f64().unwrap()).sum::<f64>() / 2.0;
            assert!((mean - c["mean"].as_f64().unwrap()).abs() < 1e-9);
            assert!(c["std"].as_f64().unwrap() >= 0.0);
        }
    }
    let png = std::fs::read(out.join("table2.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let trial = out.join("table2/with/Stop/trial-1");
    for f in [
        "policy.safetensors",
        "hierarchy.json",
        "run.json",
        "evaluation.json",
        "episodes.jsonl",
        "curve.png",
    ] {
        assert!(trial.join(f).is_file(), "{f} missing");
    }
    assert!(
        !trial.join("checkpoint").exists(),
        "a finished run keeps no checkpoint"
    );

    // a complete directory: nothing is trained again, the same numbers
    let again = ok(&wisemove(&[
        "reproduce",
        "table2",
        "--quick",
        "--out",
        s(&out),
    ]));
    assert!(again.contains("0 stages run, 20 already done"), "{again}");
    assert_eq!(numbers(json(&out.join("table2.json"))), numbers(t.clone()));

    // one trial's outputs lost: only it is redone, with the same result
    std::fs::remove_dir_all(&trial).unwrap();
    let redo = ok(&wisemove(&[
        "reproduce",
        "table2",
        "--quick",
        "--out",
        s(&out),
    ]));
    assert!(redo.contains("1 stages run, 19 already done"), "{redo}");
    assert_eq!(numbers(json(&out.join("table2.json"))), numbers(t));

    // other settings on the same directory are refused before any work
    fails(
        &wisemove(&[
            "reproduce",
            "table2",
            "--quick",
            "--steps",
            "500",
            "--out",
            s(&out),
        ]),
        "--steps 2000, not 500",
    );
}

#[test]
fn table2_results_do_not_depend_on_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |jobs: &str| {
        let out = tmp.path().join(format!("jobs-{jobs}"));
        ok(&wisemove(&[
            "reproduce",
            "table2",
            "--options",
            "Stop,Follow",
            "--trials",
            "2",
            "--steps",
            "1200",
            "--episodes",
            "10",
            "--seed",
            "5",
            "--jobs",
            jobs,
            "--out",
            s(&out),
        ]));
        let t = json(&out.join("table2.json"));
        assert_eq!(t["with"].as_object().unwrap().len(), 2);
        numbers(t)
    };
    assert_eq!(run("1"), run("2"));
}

#[test]
fn table3_quick_writes_its_tables_and_a_loadable_hierarchy() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t3");
    let stdout = ok(&wisemove(&[
        "reproduce",
        "table3",
        "--quick",
        "--episodes",
        "10",
        "--mcts-iterations",
        "10",
        "--jobs",
        "2",
        "--out",
        s(&out),
    ]));
    assert!(
        stdout.contains("Without MCTS") && stdout.contains("With MCTS"),
        "{stdout}"
    );
    assert!(
        stdout.contains("92.0 (2.0)") && stdout.contains("98.5 (1.5)"),
        "{stdout}"
    );
    let t = json(&out.join("table3.json"));
    assert_eq!(t["table"], 3);
    for row in ["without_mcts", "with_mcts"] {
        let mut total = 0.0;
        for outcome in ["success", "violation", "collision", "timeout"] {
            let m = &t[row][outcome];
            assert!(m["std"].as_f64().unwrap() >= 0.0, "{row}.{outcome}");
            total += m["mean"].as_f64().unwrap();
        }
        assert!((total - 100.0).abs() < 1e-6, "{row}: {total}");
    }
    // one learned option at a time: an object keyed by option (serde_json's Value
    // sorts the keys)
    let one: Vec<&String> = t["one_learned"].as_object().unwrap().keys().collect();
    assert_eq!(one, ["ChangeLane", "Follow", "KeepLane", "Stop", "Wait"]);
    for (name, stats) in t["one_learned"].as_object().unwrap() {
        let total: f64 = ["success", "violation", "collision", "timeout"]
            .iter()
            .map(|o| stats[o]["mean"].as_f64().unwrap())
            .sum();
        assert!((total - 100.0).abs() < 1e-6, "{name}: {total}");
        let c = json(&out.join(format!("table3/one-learned/{name}.json")));
        assert_eq!(
            c["options"][name]["policy"]["learned"],
            format!("../low/{name}/policy.safetensors")
        );
        assert_eq!(c["high_level"]["policy"], "programmed");
    }
    assert!(stdout.contains("One learned option at a time"), "{stdout}");
    // each evaluation's episodes are recorded beside its report, one line each
    for name in ["without-mcts", "with-mcts"] {
        let text = std::fs::read_to_string(out.join(format!("table3/eval-{name}-episodes.jsonl")))
            .unwrap();
        let records: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let seeds: Vec<u64> = records
            .iter()
            .map(|r| r["seed"].as_u64().unwrap())
            .collect();
        assert_eq!(seeds, (0..10).collect::<Vec<_>>(), "{name}");
        let report = json(&out.join(format!("table3/eval-{name}.json")));
        let successes = records.iter().filter(|r| r["outcome"] == "success").count() as f64;
        assert_eq!(
            report["success"].as_f64().unwrap(),
            10.0 * successes,
            "{name}"
        );
        assert_eq!(records[0].get("simulations").is_some(), name == "with-mcts");
    }
    let h = json(&out.join("hierarchy.json"));
    assert_eq!(
        h["high_level"]["policy"]["learned"],
        "table3/high/policy.safetensors"
    );
    assert_eq!(
        h["options"]["Wait"]["policy"]["learned"],
        "table3/low/Wait/policy.safetensors"
    );
    let e = ok(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&out.join("hierarchy.json")),
        "--episodes",
        "3",
    ]));
    assert!(e.contains("Success"), "{e}");
    let again = ok(&wisemove(&[
        "reproduce",
        "table3",
        "--quick",
        "--episodes",
        "10",
        "--mcts-iterations",
        "10",
        "--out",
        s(&out),
    ]));
    assert!(again.contains("0 stages run, 13 already done"), "{again}");
    assert_eq!(numbers(json(&out.join("table3.json"))), numbers(t));
}

#[test]
fn bad_input_names_the_flag_and_prints_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    fails(
        &wisemove(&["reproduce", "table2", "--trials", "0", "--out", s(&out)]),
        "--trials",
    );
    fails(
        &wisemove(&["reproduce", "table2", "--options", "Park", "--out", s(&out)]),
        "--options",
    );
    fails(
        &wisemove(&["reproduce", "table3", "--steps-high", "0", "--out", s(&out)]),
        "--steps-high",
    );
    fails(
        &wisemove(&[
            "reproduce",
            "table2",
            "--quick",
            "--jobs",
            "0",
            "--out",
            s(&out),
        ]),
        "--jobs",
    );
    assert!(!out.exists(), "nothing is created for bad flags");
    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    fails(
        &wisemove(&["reproduce", "table2", "--quick", "--out", s(&file)]),
        "not a directory",
    );
    fails(
        &wisemove(&["reproduce", "table3", "--quick", "--out", s(tmp.path())]),
        "not empty",
    );
}

#[test]
fn an_ablation_trains_each_variant_and_scores_every_property_in_each() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("abl");
    let text = ok(&wisemove(&[
        "reproduce",
        "ablation",
        "--option",
        "Stop",
        "--quick",
        "--out",
        s(&out),
    ]));
    assert!(
        text.contains("Ablation of Stop's additional LTL (verdict profile)"),
        "{text}"
    );
    let doc = json(&out.join("ablation.json"));
    let names: Vec<&str> = doc["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "all",
            "without keep_distance",
            "without stay_in_lane",
            "without stay_out_of_intersection",
            "none"
        ]
    );
    // the bar chart beside it: a PNG (its IHDR chunk first) of five variants' width
    let png = std::fs::read(out.join("ablation.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&png[12..16], b"IHDR");
    let dim = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap());
    // the width of five variants; the legend (with the failure classes) sets the height
    assert_eq!(dim(16), 1110);
    assert!(dim(20) > 720, "{}", dim(20));
    for v in doc["variants"].as_array().unwrap() {
        // every property is monitored in every variant, removed or not
        let props: Vec<&String> = v["violations"].as_object().unwrap().keys().collect();
        assert_eq!(props.len(), 3, "{v}");
    }
    // the variant's run trained without the removed property, under the verdict profile
    let run = json(&out.join("ablation/Stop/without-keep_distance/trial-0/run.json"));
    assert_eq!(run["profile"], "verdict");
    let trained: Vec<&str> = run["spec"]["options"]["Stop"]["additional"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(trained, ["stay_in_lane", "stay_out_of_intersection"]);
    // a second run resumes everything
    let again = ok(&wisemove(&[
        "reproduce",
        "ablation",
        "--option",
        "Stop",
        "--quick",
        "--out",
        s(&out),
    ]));
    assert!(again.contains("(0 stages run, 5 already done)"), "{again}");
    // an unknown option is refused before any folder is made
    let bad = tmp.path().join("bad");
    fails(
        &wisemove(&[
            "reproduce",
            "ablation",
            "--option",
            "Stopp",
            "--quick",
            "--out",
            s(&bad),
        ]),
        "unknown option `Stopp`",
    );
    assert!(!bad.exists());
}

#[test]
fn constraints_train_three_arms_on_table2_seeds_and_cost_only_the_additional_properties() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("con");
    let args = |dir: &std::path::Path| {
        vec![
            "reproduce".to_string(),
            "constraints".into(),
            "--option".into(),
            "Stop".into(),
            "--quick".into(),
            "--cost-limit".into(),
            "0.2".into(),
            "--out".into(),
            s(dir).to_string(),
        ]
    };
    let argv = args(&out);
    let argv: Vec<&str> = argv.iter().map(String::as_str).collect();
    let text = ok(&wisemove(&argv));
    assert!(
        text.contains("Constraints on Stop (verdict profile)"),
        "{text}"
    );
    assert!(text.contains("limit 0.2 per episode"), "{text}");
    let doc = json(&out.join("constraints.json"));
    let arms: Vec<&str> = doc["arms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["arm"].as_str().unwrap())
        .collect();
    assert_eq!(arms, ["with", "without", "lagrangian"]);
    let png = std::fs::read(out.join("constraints.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    for a in doc["arms"].as_array().unwrap() {
        // the constraint's cost is the additional properties' violations, each
        // counted once per episode, measured alike in every arm
        let per_property: f64 = a["violations"]
            .as_object()
            .unwrap()
            .values()
            .map(|c| c["values"][0].as_f64().unwrap())
            .sum();
        let cost = a["additional_cost"]["values"][0].as_f64().unwrap();
        assert!((cost - per_property / 100.0).abs() < 1e-9, "{a}");
        assert_eq!(a["violations"].as_object().unwrap().len(), 3, "{a}");
        assert_eq!(a["lambda"].is_null(), a["arm"] != "lagrangian", "{a}");
        // every episode succeeds or fails in exactly one class
        let failures = a["failures"].as_object().unwrap();
        assert_eq!(failures.len(), 7, "{a}");
        let failed: f64 = failures
            .values()
            .map(|c| c["values"][0].as_f64().unwrap())
            .sum();
        let success = a["success"]["values"][0].as_f64().unwrap();
        assert!((failed + success - 100.0).abs() < 1e-9, "{a}");
    }
    let run = |arm: &str| json(&out.join(format!("constraints/Stop/{arm}/trial-0/run.json")));
    let (with, without, lagrangian) = (run("with"), run("without"), run("lagrangian"));
    // Table 2's seeds: its two rows differ; the Lagrangian arm is paired with "with"
    assert_eq!(lagrangian["seed"], with["seed"]);
    assert_ne!(without["seed"], with["seed"]);
    assert_eq!(with["additional_ltl"], true);
    assert_eq!(without["additional_ltl"], false);
    assert!(with["config"]["lagrangian"].is_null());
    assert_eq!(lagrangian["config"]["lagrangian"]["cost_limit"], 0.2);
    // its additional properties neither end the option nor reward; they cost
    for p in lagrangian["spec"]["options"]["Stop"]["additional"]
        .as_array()
        .unwrap()
    {
        assert_eq!(p["terminates"], false, "{p}");
        assert_eq!(p["reward"], 0.0, "{p}");
    }
    // the rules and a collision cost nothing there
    let scenario = &lagrangian["scenario"];
    assert_eq!(scenario["costs"]["collision"], 0.0);
    for r in scenario["rules"]["properties"].as_array().unwrap() {
        assert_eq!(r["cost"], 0.0, "{r}");
    }
    // only the Lagrangian arm trained with λ
    let last_lambda = |arm: &str| {
        let m = json(&out.join(format!("constraints/Stop/{arm}/trial-0/metrics.json")));
        m["episodes"].as_array().unwrap().last().unwrap()["lambda"].clone()
    };
    assert!(last_lambda("lagrangian").is_number());
    assert!(last_lambda("with").is_null());
    // a second run resumes everything
    let again = ok(&wisemove(&argv));
    assert!(again.contains("(0 stages run, 3 already done)"), "{again}");
    // a bad limit is refused before any folder is made
    let bad = tmp.path().join("bad");
    for (flag, value, why) in [
        (
            "--cost-limit",
            "-1",
            "--cost-limit -1: must be a non-negative finite number",
        ),
        (
            "--cost-limit",
            "NaN",
            "--cost-limit NaN: must be a non-negative finite number",
        ),
        (
            "--lambda-lr",
            "0",
            "--lambda-lr 0: must be a positive finite number",
        ),
    ] {
        let arg = format!("{flag}={value}");
        fails(
            &wisemove(&[
                "reproduce",
                "constraints",
                "--option",
                "Stop",
                "--quick",
                &arg,
                "--out",
                s(&bad),
            ]),
            why,
        );
        assert!(!bad.exists());
    }
}

#[test]
fn table2_and_ablation_train_under_the_profile_spec_and_params_given() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = repo_file("configs/paper/options.json");
    let params = repo_file("configs/paper/params.json");
    let out = tmp.path().join("t2");
    let text = ok(&wisemove(&[
        "reproduce",
        "table2",
        "--quick",
        "--options",
        "KeepLane",
        "--profile",
        "generic",
        "--spec",
        s(&spec),
        "--params",
        s(&params),
        "--out",
        s(&out),
    ]));
    assert!(text.starts_with("Table 2 (generic profile)"), "{text}");
    assert!(text.contains("  waited %"), "{text}");
    for row in ["with", "without"] {
        let run = json(&out.join(format!("table2/{row}/KeepLane/trial-0/run.json")));
        assert_eq!(run["profile"], "generic");
        assert_eq!(run["selection"]["validations"], 0);
        assert_eq!(run["params"]["timeouts"]["keep_lane"], 100);
        assert_eq!(run["params"]["starts"]["keep_lane_goal_room"], 25.0);
        assert_eq!(run["params"]["rewards"]["generic"]["jerk"], 0.01);
        assert_eq!(
            run["spec"]["options"]["KeepLane"]["success_at_timeout"],
            "false"
        );
        let h = json(&out.join(format!("table2/{row}/KeepLane/trial-0/hierarchy.json")));
        assert_eq!(h["profile"], "generic");
    }
    let doc = json(&out.join("table2.json"));
    assert_eq!(doc["profile"], "generic");
    // every trial's evaluation has failure classes: the cell has the waited share
    assert!(doc["without"]["KeepLane"]["waited"].is_number(), "{doc}");
    let out = tmp.path().join("abl");
    let text = ok(&wisemove(&[
        "reproduce",
        "ablation",
        "--option",
        "KeepLane",
        "--quick",
        "--profile",
        "generic",
        "--params",
        s(&params),
        "--out",
        s(&out),
    ]));
    assert!(text.contains("(generic profile)"), "{text}");
    let run = json(&out.join("ablation/KeepLane/none/trial-0/run.json"));
    assert_eq!(run["profile"], "generic");
    assert_eq!(run["params"]["timeouts"]["keep_lane"], 100);
}

#[test]
fn a_bad_profile_params_or_spec_is_refused_before_any_folder_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    let t2 = |extra: &[&str]| {
        let mut args = vec!["reproduce", "table2", "--quick", "--out", s(&out)];
        args.extend_from_slice(extra);
        wisemove(&args)
    };
    fails(&t2(&["--profile", "costs"]), "costs");
    let bad_weight = tmp.path().join("params.json");
    for (text, field) in [
        (
            r#"{"rewards": {"generic": {"effort": -1}}}"#,
            "rewards.generic.effort",
        ),
        (r#"{"rewards": {"generic": {"speed": 1}}}"#, "speed"),
        (
            r#"{"starts": {"keep_lane_goal_room": -5}}"#,
            "starts.keep_lane_goal_room",
        ),
    ] {
        std::fs::write(&bad_weight, text).unwrap();
        fails(&t2(&["--params", s(&bad_weight)]), field);
        fails(
            &wisemove(&[
                "reproduce",
                "ablation",
                "--option",
                "KeepLane",
                "--quick",
                "--params",
                s(&bad_weight),
                "--out",
                s(&out),
            ]),
            field,
        );
    }
    let mut spec: Value = serde_json::from_str(
        &std::fs::read_to_string(repo_file("configs/paper/options.json")).unwrap(),
    )
    .unwrap();
    spec["options"]["KeepLane"]["succes"] = Value::String("true".into());
    let bad_spec = tmp.path().join("spec.json");
    std::fs::write(&bad_spec, spec.to_string()).unwrap();
    fails(&t2(&["--spec", s(&bad_spec)]), "succes");
    // an AP of the other world only
    spec["options"]["KeepLane"]
        .as_object_mut()
        .unwrap()
        .remove("succes");
    spec["options"]["KeepLane"]["success"] = Value::String("F gap_is_safe".into());
    std::fs::write(&bad_spec, spec.to_string()).unwrap();
    fails(&t2(&["--spec", s(&bad_spec)]), "gap_is_safe");
    assert!(!out.exists(), "nothing is created for bad input");
}
