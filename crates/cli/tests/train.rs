//! `wisemove train sanity`: a tiny run writes the result JSON, metrics, curve and a
//! checkpoint it can resume from; a bad config field is exit 2 naming the field.

mod common;
use common::{command, fails, ok, refused};

#[test]
fn tiny_run_writes_result_metrics_and_resumable_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let (json, out) = (tmp.path().join("r.json"), tmp.path().join("run"));
    let st = command()
        .args([
            "train",
            "sanity",
            "cartpole",
            "--seed",
            "3",
            "--steps",
            "600",
            "--checkpoint-every",
            "200",
        ])
        .arg("--json")
        .arg(&json)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    ok(&st);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["task"], "cartpole");
    assert_eq!(v["seed"], 3);
    assert_eq!(v["steps"], 600);
    assert!(v["mean_return"].as_f64().unwrap() >= 8.0);
    for f in [
        "metrics.csv",
        "metrics.json",
        "curve.png",
        "checkpoint/state.json",
        "checkpoint/weights.safetensors",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // Resuming a finished run with a larger budget continues from its checkpoint.
    let st = command()
        .args(["train", "sanity", "cartpole", "--steps", "800"])
        .arg("--resume")
        .arg(&out)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    ok(&st);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["steps"], 800);
}

#[test]
fn unknown_config_field_is_exit_2_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("c.json");
    std::fs::write(&cfg, r#"{"gamma": 0.9, "learning_rat": 0.1}"#).unwrap();
    let json = tmp.path().join("r.json");
    let st = command()
        .args(["train", "sanity", "pendulum", "--config"])
        .arg(&cfg)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let err = refused(&st);
    assert!(
        err.contains("learning_rat") && err.contains("c.json"),
        "{err}"
    );
    assert!(!json.exists(), "no partial output");

    let st = command()
        .args(["train", "sanity", "cartpole", "--resume"])
        .arg(tmp.path().join("nope"))
        .output()
        .unwrap();
    fails(&st, "no checkpoint");
}

#[test]
fn former_setting_names_still_read_with_a_warning_and_the_run_file_has_the_new_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let (cfg, out) = (tmp.path().join("c.json"), tmp.path().join("run"));
    std::fs::write(&cfg, r#"{"train_every": 2, "epsilon_start": 0.9}"#).unwrap();
    let st = command()
        .args([
            "train", "sanity", "cartpole", "--seed", "1", "--steps", "300",
        ])
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    ok(&st);
    let err = common::stderr(&st);
    for (old, new) in [
        ("train_every", "train_freq"),
        ("epsilon_start", "exploration_initial_eps"),
    ] {
        assert!(
            err.contains(&format!(
                "warning: config {}: `{old}` is deprecated, read as `{new}`",
                cfg.display()
            )),
            "{err}"
        );
    }
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["config"]["train_freq"], 2);
    assert!((run["config"]["exploration_initial_eps"].as_f64().unwrap() - 0.9).abs() < 1e-6);
    assert!(run["config"].get("train_every").is_none(), "{run}");
    // the same settings under their new names: no warning
    std::fs::write(&cfg, r#"{"train_freq": 2, "exploration_initial_eps": 0.9}"#).unwrap();
    let st = command()
        .args([
            "train", "sanity", "cartpole", "--seed", "1", "--steps", "300",
        ])
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    ok(&st);
    assert!(!common::stderr(&st).contains("deprecated"));
    // both names of one setting: refused
    std::fs::write(&cfg, r#"{"train_freq": 2, "train_every": 3}"#).unwrap();
    let st = command()
        .args(["train", "sanity", "cartpole", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    fails(&st, "duplicate field `train_freq`");
}
