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
