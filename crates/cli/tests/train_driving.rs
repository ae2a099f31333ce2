//! `wisemove train low` / `train high` on tiny budgets: the output files, the
//! hierarchy snippet loads into `evaluate` and `episode --hierarchy`, resumption,
//! and bad input.

use std::path::Path;

mod common;
use common::{fails, json, ok, refused, s, wisemove};

const TINY_DDPG: &str =
    r#"{"hidden": [16, 16], "batch_size": 16, "learning_starts": 100, "buffer_size": 2000}"#;
const TINY_DQN: &str = r#"{"hidden": [16], "batch_size": 16, "learning_starts": 20, "buffer_size": 500, "exploration_decay_steps": 50}"#;

#[test]
fn train_low_writes_its_files_and_a_loadable_hierarchy_then_train_high_uses_it() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("ddpg.json");
    std::fs::write(&cfg, TINY_DDPG).unwrap();
    let out = tmp.path().join("stop");
    let stdout = ok(&wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--steps",
        "300",
        "--without-additional-ltl",
        "--seed",
        "2",
        "--checkpoint-every",
        "100",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
    ]));
    assert!(
        stdout.contains("Stop (additional LTL off, profile shaped) seed 2: 300 steps"),
        "{stdout}"
    );
    for f in [
        "policy.safetensors",
        "hierarchy.json",
        "metrics.csv",
        "metrics.json",
        "curve.png",
        "run.json",
        "checkpoint/state.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let h: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("hierarchy.json")).unwrap()).unwrap();
    assert_eq!(
        h["options"]["Stop"]["policy"]["learned"],
        "policy.safetensors"
    );
    assert_eq!(h["options"]["Wait"]["policy"], "programmed");
    assert_eq!(h["additional_ltl"], false);

    // the learned Stop on its own environment, and in whole episodes
    let hier = out.join("hierarchy.json");
    let e = ok(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--hierarchy",
        s(&hier),
        "--episodes",
        "20",
    ]));
    assert!(
        e.contains("learned") && e.contains("additional LTL off"),
        "{e}"
    );
    let e = ok(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&hier),
        "--episodes",
        "5",
    ]));
    assert!(e.contains("Success"), "{e}");
    let e = ok(&wisemove(&[
        "episode",
        "--hierarchy",
        s(&hier),
        "--seed",
        "1",
    ]));
    assert!(e.contains("seed 1:"), "{e}");

    // resume to a longer budget
    let r = ok(&wisemove(&[
        "train",
        "low",
        "--resume",
        s(&out),
        "--steps",
        "400",
    ]));
    assert!(r.contains("400 steps"), "{r}");

    // train high over that hierarchy (learned Stop inside), then evaluate it
    let dqn = tmp.path().join("dqn.json");
    std::fs::write(&dqn, TINY_DQN).unwrap();
    let high = tmp.path().join("high");
    let stdout = ok(&wisemove(&[
        "train",
        "high",
        "--hierarchy",
        s(&hier),
        "--steps",
        "60",
        "--config",
        s(&dqn),
        "--out",
        s(&high),
    ]));
    assert!(stdout.contains("60 steps"), "{stdout}");
    // the file's fields over the high level's defaults: its discount stays
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(high.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["config"]["hidden"], serde_json::json!([16]));
    assert!((run["config"]["gamma"].as_f64().unwrap() - 0.999).abs() < 1e-6);
    let h: serde_json::Value =
        serde_json::from_slice(&std::fs::read(high.join("hierarchy.json")).unwrap()).unwrap();
    assert_eq!(h["high_level"]["policy"]["learned"], "policy.safetensors");
    let stop = h["options"]["Stop"]["policy"]["learned"].as_str().unwrap();
    assert!(Path::new(stop).is_absolute(), "{stop}");
    let e = ok(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&high.join("hierarchy.json")),
        "--episodes",
        "5",
    ]));
    assert!(e.contains("Success"), "{e}");

    // a run file of before the shared names resumes, with a note per former name
    let mut old = run.clone();
    let config = old["config"].as_object_mut().unwrap();
    let decay = config.remove("exploration_decay_steps").unwrap();
    config.insert("epsilon_decay_steps".into(), decay);
    assert_eq!(config.remove("lr_end_fraction").unwrap(), 0.0);
    config.insert("lr_end".into(), 0.0.into());
    std::fs::write(high.join("run.json"), old.to_string()).unwrap();
    let o = wisemove(&["train", "high", "--resume", s(&high), "--steps", "80"]);
    assert!(ok(&o).contains("80 steps"));
    let err = common::stderr(&o);
    for (old, new) in [
        ("epsilon_decay_steps", "exploration_decay_steps"),
        ("lr_end", "lr_end_fraction"),
    ] {
        assert!(
            err.contains(&format!("config: `{old}` is deprecated, read as `{new}`")),
            "{err}"
        );
    }
}

#[test]
fn train_low_params_reach_the_training_environment_and_the_hierarchy() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("ddpg.json");
    std::fs::write(&cfg, TINY_DDPG).unwrap();
    let params = tmp.path().join("params.json");
    std::fs::write(&params, r#"{"timeouts": {"stop": 4}}"#).unwrap();
    let out = tmp.path().join("stop");
    ok(&wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--steps",
        "200",
        "--config",
        s(&cfg),
        "--params",
        s(&params),
        "--validations",
        "0",
        "--out",
        s(&out),
    ]));
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name)).unwrap()).unwrap()
    };
    // Stop's own timeout is 200 steps: every episode of this run ended by the 4th
    let metrics = read("metrics.json");
    let episodes = metrics["episodes"].as_array().unwrap();
    assert!(episodes.len() >= 50, "{} episodes", episodes.len());
    assert!(episodes.iter().all(|e| e["length"].as_u64().unwrap() <= 4));
    assert_eq!(read("run.json")["params"]["timeouts"]["stop"], 4);
    // the hierarchy file evaluates the option with the run's constants
    assert_eq!(read("hierarchy.json")["params"]["timeouts"]["stop"], 4);
    assert_eq!(read("hierarchy.json")["params"]["timeouts"]["wait"], 150);

    for (text, needle) in [
        (r#"{"timeouts": {"stpo": 4}}"#, "stpo"),
        (r#"{"timeouts": {"stop": 0}}"#, "timeouts.stop"),
    ] {
        std::fs::write(&params, text).unwrap();
        let refused = tmp.path().join("refused");
        let o = wisemove(&[
            "train",
            "low",
            "--option",
            "Stop",
            "--params",
            s(&params),
            "--out",
            s(&refused),
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert!(o.stdout.is_empty());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle) && err.contains("params.json"), "{err}");
        assert!(!refused.exists(), "a refused run left its folder");
    }
}

#[test]
fn bad_input_is_exit_2_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let o = wisemove(&[
        "train",
        "low",
        "--option",
        "Stopp",
        "--steps",
        "10",
        "--out",
        s(&tmp.path().join("x")),
    ]);
    fails(&o, "unknown option `Stopp`");

    let cfg = tmp.path().join("bad.json");
    std::fs::write(&cfg, r#"{"hiden": [8]}"#).unwrap();
    let o = wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--config",
        s(&cfg),
        "--out",
        s(&tmp.path().join("y")),
    ]);
    fails(&o, "hiden");

    // a hierarchy whose learned file is corrupt: the error names entry and file
    std::fs::write(tmp.path().join("w.safetensors"), b"garbage").unwrap();
    let h = tmp.path().join("h.json");
    std::fs::write(
        &h,
        r#"{"options": {"Stop": {"policy": {"learned": "w.safetensors"}}},
            "high_level": {"policy": "programmed"}}"#,
    )
    .unwrap();
    let o = wisemove(&["evaluate", "--hierarchy", s(&h), "--episodes", "3"]);
    let err = refused(&o);
    assert!(
        err.contains("options.Stop.policy") && err.contains("w.safetensors"),
        "{err}"
    );

    // train high over that hierarchy: refused before its output folder is made
    let out = tmp.path().join("high");
    let o = wisemove(&["train", "high", "--hierarchy", s(&h), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("w.safetensors"), "{err}");
    assert!(!out.exists(), "a refused run left {}", out.display());

    let o = wisemove(&["train", "high", "--resume", s(&tmp.path().join("none"))]);
    fails(&o, "no checkpoint");
}

#[test]
fn the_former_no_additional_ltl_flag_still_reads_with_a_note() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("ddpg.json");
    std::fs::write(&cfg, TINY_DDPG).unwrap();
    let out = tmp.path().join("stop");
    let o = wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--steps",
        "200",
        "--no-additional-ltl",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
    ]);
    let stdout = ok(&o);
    assert!(stdout.contains("additional LTL off"), "{stdout}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--no-additional-ltl is the former name of --without-additional-ltl"),
        "{err}"
    );
    let run = json(&out.join("run.json"));
    assert_eq!(run["additional_ltl"], false);
}
