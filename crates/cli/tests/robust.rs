//! Long runs a person can watch, and input that neither aborts, lies nor leaves
//! debris: progress on stderr, honest messages, sizes refused before work, output
//! paths checked first, nothing left behind by a failed or interrupted command,
//! resumption that refuses contradicting flags.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{ok, programmed, refused, s, stderr, wisemove};

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const TINY_DDPG: &str =
    r#"{"hidden": [16, 16], "batch_size": 16, "learning_starts": 100, "buffer_size": 2000}"#;

// ---------------------------------------------------------------- progress

#[test]
fn long_commands_print_progress_lines_when_stderr_is_not_a_terminal() {
    let o = Command::new(env!("CARGO_BIN_EXE_wisemove"))
        .args(["train", "sanity", "cartpole", "--steps", "600"])
        .env("WISEMOVE_PROGRESS_EVERY", "0")
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("train cartpole seed 0: 600 steps to do"), "{e}");
    let line = e
        .lines()
        .find(|l| l.starts_with("train cartpole seed 0: ") && l.contains("steps/s"))
        .unwrap_or_else(|| panic!("no progress line: {e}"));
    assert!(
        line.contains("/600 steps (") && line.contains("ETA"),
        "{line}"
    );
    assert!(
        e.contains("train cartpole seed 0: done, 600 steps in"),
        "{e}"
    );

    let o = wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&programmed()),
        "--episodes",
        "4",
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("evaluate ") && e.contains("4 episodes to do"),
        "{e}"
    );
}

#[test]
fn help_shows_every_default() {
    // Options that take a path, a name, a formula or a list have no default.
    let no_default = [
        "FILE", "DIR", "NAME", "F>", "A,B", "SEEDS", "OUT.", "FILE.", "N>", "<K>", "<D>", "<C>",
    ];
    for cmd in [
        &["episode"][..],
        &["evaluate"],
        &["render"],
        &["verify"],
        &["train", "sanity"],
        &["train", "low"],
        &["train", "high"],
    ] {
        let mut args = cmd.to_vec();
        args.push("--help");
        let help = ok(&wisemove(&args));
        let mut blocks: Vec<String> = Vec::new();
        for line in help.lines() {
            if line.trim_start().starts_with("--") || line.trim_start().starts_with("-h") {
                blocks.push(line.to_string());
            } else if let Some(b) = blocks.last_mut() {
                b.push_str(line);
            }
        }
        for b in &blocks {
            let first = b.split_whitespace().take(2).collect::<Vec<_>>().join(" ");
            let takes_value = first.contains('<');
            if !takes_value || no_default.iter().any(|n| first.contains(n)) {
                continue;
            }
            assert!(
                b.contains("default"),
                "{cmd:?}: `{first}` shows no default: {b}"
            );
        }
    }
    let h = ok(&wisemove(&["train", "low", "--help"]));
    assert!(h.contains("[default: 100000]"), "{h}");
    let h = ok(&wisemove(&["train", "sanity", "--help"]));
    assert!(
        h.contains("[default: 20000 for pendulum, 50000 for cartpole]"),
        "{h}"
    );
}

// ---------------------------------------------------------------- messages

#[test]
fn messages_say_what_was_done() {
    let out = ok(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&programmed()),
        "--episodes",
        "20",
    ]));
    assert!(
        out.contains("seeds 0 to 19, mean (std) % over 1 batch of 20"),
        "{out}"
    );
    let out = ok(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--episodes",
        "150",
        "--seed",
        "3",
    ]));
    assert!(
        out.contains("seeds 3 to 152") && out.contains("2 batches (1 of 100, 1 of 50)"),
        "{out}"
    );
    let out = ok(&wisemove(&["episode", "--episodes", "10"]));
    assert!(
        out.contains("10 episodes, driver programmed, seeds 0 to 9"),
        "{out}"
    );

    let max = u64::MAX.to_string();
    let e = refused(&wisemove(&["episode", "--episodes", "2", "--seed", &max]));
    assert!(e.contains("past 18446744073709551615"), "{e}");
    let e = refused(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--episodes",
        "2",
        "--seed",
        &max,
    ]));
    assert!(e.contains("the last seed would be past"), "{e}");
    // The last seed itself is fine.
    ok(&wisemove(&["episode", "--episodes", "1", "--seed", &max]));
}

// ---------------------------------------------------------------- sizes

#[test]
fn sizes_the_machine_cannot_hold_are_refused_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let e = refused(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&programmed()),
        "--episodes",
        "2",
        "--mcts-iterations",
        "4000000000",
    ]));
    assert!(
        e.contains("--mcts-iterations: 4000000000 iterations need"),
        "{e}"
    );
    let e = refused(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--episodes",
        "1000000000000000",
        "--jobs",
        "2",
    ]));
    assert!(
        e.contains("--episodes: 1000000000000000 needs about"),
        "{e}"
    );
    let h = tmp.path().join("h.json");
    std::fs::write(
        &h,
        r#"{"options": {"KeepLane": {"policy": "programmed"}, "Stop": {"policy": "programmed"},
            "Wait": {"policy": "programmed"}, "Follow": {"policy": "programmed"},
            "ChangeLane": {"policy": "programmed"}},
            "high_level": {"policy": "programmed"},
            "planner": {"kind": "mcts", "iterations": 4000000000}}"#,
    )
    .unwrap();
    let e = refused(&wisemove(&["episode", "--hierarchy", s(&h)]));
    assert!(
        e.contains("planner.iterations") && e.contains("h.json"),
        "{e}"
    );

    for (config, field) in [
        (r#"{"hidden": [100000, 100000]}"#, "ddpg.hidden"),
        (r#"{"batch_size": 1000000000}"#, "ddpg.batch_size"),
        (r#"{"buffer_size": 100000000000}"#, "ddpg.buffer_size"),
        (
            r#"{"noise": {"kind": "gaussian", "sigma": -1}}"#,
            "ddpg.noise.sigma",
        ),
        (r#"{"actor_adam": {"beta1": 1.5}}"#, "ddpg.actor_adam.beta1"),
        (r#"{"gradient_steps": 0}"#, "ddpg.gradient_steps"),
    ] {
        let c = tmp.path().join("c.json");
        std::fs::write(&c, config).unwrap();
        let out = tmp.path().join("never");
        let e = refused(&wisemove(&[
            "train",
            "sanity",
            "pendulum",
            "--config",
            s(&c),
            "--out",
            s(&out),
        ]));
        assert!(e.contains(field) && e.contains("c.json"), "{config}: {e}");
        let e = refused(&wisemove(&[
            "train",
            "low",
            "--option",
            "Stop",
            "--config",
            s(&c),
            "--out",
            s(&out),
        ]));
        assert!(e.contains(field), "{config}: {e}");
        assert!(!out.exists(), "nothing written before the refusal");
    }
    let c = tmp.path().join("dqn.json");
    std::fs::write(&c, r#"{"adam": {"beta1": 1.5}}"#).unwrap();
    let e = refused(&wisemove(&[
        "train",
        "sanity",
        "cartpole",
        "--config",
        s(&c),
    ]));
    assert!(e.contains("dqn.adam.beta1"), "{e}");
    let e = refused(&wisemove(&[
        "train",
        "high",
        "--hierarchy",
        s(&programmed()),
        "--config",
        s(&c),
        "--out",
        s(&tmp.path().join("never")),
    ]));
    assert!(e.contains("dqn.adam.beta1"), "{e}");
}

#[test]
fn a_partial_adam_object_takes_the_defaults() {
    let tmp = tempfile::tempdir().unwrap();
    let c = tmp.path().join("c.json");
    std::fs::write(
        &c,
        r#"{"actor_adam": {"lr": 0.002}, "learning_starts": 50}"#,
    )
    .unwrap();
    ok(&wisemove(&[
        "train",
        "sanity",
        "pendulum",
        "--steps",
        "200",
        "--config",
        s(&c),
    ]));
}

// ---------------------------------------------------------------- outputs

#[test]
fn output_paths_are_checked_before_any_work() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = tmp.path().join("plain.txt");
    std::fs::write(&plain, "x").unwrap();
    let e = refused(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&programmed()),
        "--episodes",
        "3",
        "--json",
        s(tmp.path()),
    ]));
    assert!(e.contains("is a folder"), "{e}");
    let e = refused(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--episodes",
        "3",
        "--json",
        s(&plain.join("r.json")),
    ]));
    assert!(e.contains("is not a folder"), "{e}");
    // Training does not start: its output folder is never created.
    let out = tmp.path().join("run");
    let e = refused(&wisemove(&[
        "train",
        "sanity",
        "pendulum",
        "--json",
        "/proc/wisemove.json",
        "--out",
        s(&out),
    ]));
    assert!(e.contains("--json /proc/wisemove.json"), "{e}");
    assert!(!out.exists());
    let e = refused(&wisemove(&[
        "train",
        "sanity",
        "pendulum",
        "--out",
        s(&plain),
    ]));
    assert!(e.contains("--out") && e.contains("not a folder"), "{e}");

    // A trace next to an unwritable GIF: neither is left.
    let trace = tmp.path().join("ok.jsonl");
    let e = refused(&wisemove(&[
        "episode",
        "--trace",
        s(&trace),
        "--gif",
        s(&plain.join("x.gif")),
    ]));
    assert!(e.contains("--gif"), "{e}");
    let e = refused(&wisemove(&[
        "episode",
        "--trace",
        s(&trace),
        "--gif",
        s(tmp.path()),
    ]));
    assert!(e.contains("--gif") && e.contains("folder"), "{e}");
    let e = refused(&wisemove(&[
        "episode",
        "--hierarchy",
        s(&programmed()),
        "--trace",
        s(&trace),
        "--html",
        s(&trace),
    ]));
    assert!(e.contains("two outputs"), "{e}");
    assert_eq!(files_in(tmp.path()), vec!["plain.txt"]);

    // All outputs of a successful run are there.
    let (gif, html) = (tmp.path().join("a/r.gif"), tmp.path().join("r.html"));
    ok(&wisemove(&[
        "episode",
        "--seed",
        "2",
        "--trace",
        s(&trace),
        "--gif",
        s(&gif),
        "--html",
        s(&html),
    ]));
    assert!(trace.exists() && gif.exists() && html.exists());
    assert_eq!(
        files_in(tmp.path()),
        vec!["a", "ok.jsonl", "plain.txt", "r.html"]
    );
    let e = refused(&wisemove(&[
        "render",
        "--trace",
        s(&trace),
        "--png-dir",
        s(&plain),
    ]));
    assert!(e.contains("--png-dir"), "{e}");
}

#[test]
fn a_signal_during_render_leaves_no_temporary_or_partial_file() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = tmp.path().join("t.jsonl");
    // A whole episode of the programmed driver: a few hundred frames to render.
    ok(&wisemove(&["episode", "--seed", "1", "--trace", s(&trace)]));
    for signal in ["-INT", "-TERM"] {
        let out = tmp.path().join("out");
        std::fs::create_dir_all(&out).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_wisemove"))
            .args(["render", "--trace", s(&trace), "--pixels-per-metre", "14"])
            .arg("--gif")
            .arg(out.join("r.gif"))
            .arg("--png-dir")
            .arg(out.join("frames"))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until it is writing (a staged file exists), then interrupt it.
        let start = Instant::now();
        while files_in(&out).is_empty() && start.elapsed() < Duration::from_secs(30) {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(50));
        let st = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let o = child.wait_with_output().unwrap();
        assert!(!o.status.success(), "the render finished before the signal");
        assert_eq!(files_in(&out), Vec::<String>::new(), "{signal}");
        std::fs::remove_dir(&out).unwrap();
    }
    assert_eq!(files_in(tmp.path()), vec!["t.jsonl"]);
}

// ---------------------------------------------------------------- bad input

/// Overwrites the first weight of `tensor` in a safetensors file with NaN.
fn poison(path: &Path, tensor: &str) {
    let mut bytes = std::fs::read(path).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let start = header[tensor]["data_offsets"][0].as_u64().unwrap() as usize + 8 + n;
    bytes[start..start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn non_finite_weights_are_refused_at_load_naming_file_and_entry() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("ddpg.json");
    std::fs::write(&cfg, TINY_DDPG).unwrap();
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
        "--out",
        s(&out),
    ]));
    let policy = out.join("policy.safetensors");
    poison(&policy, "net.0.weight");
    let h = out.join("hierarchy.json");
    let e = refused(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--hierarchy",
        s(&h),
    ]));
    assert!(
        e.contains("options.Stop.policy")
            && e.contains("policy.safetensors")
            && e.contains("non-finite"),
        "{e}"
    );
    let e = refused(&wisemove(&["episode", "--hierarchy", s(&h)]));
    assert!(
        e.contains("options.Stop.policy") && e.contains("non-finite"),
        "{e}"
    );

    // A NaN high-level policy is refused too (it used to drive on garbage).
    let dqn = tmp.path().join("dqn.json");
    std::fs::write(
        &dqn,
        r#"{"hidden": [16], "batch_size": 16, "learning_starts": 20, "buffer_size": 500}"#,
    )
    .unwrap();
    let high = tmp.path().join("high");
    ok(&wisemove(&[
        "train",
        "high",
        "--hierarchy",
        s(&programmed()),
        "--steps",
        "30",
        "--config",
        s(&dqn),
        "--out",
        s(&high),
    ]));
    poison(&high.join("policy.safetensors"), "net.1.bias");
    let e = refused(&wisemove(&[
        "episode",
        "--hierarchy",
        s(&high.join("hierarchy.json")),
    ]));
    assert!(
        e.contains("high_level.policy") && e.contains("non-finite"),
        "{e}"
    );
}

#[test]
fn counts_that_cannot_work_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let e = refused(&wisemove(&[
        "train", "sanity", "cartpole", "--seeds", "1,2", "--jobs", "0",
    ]));
    assert!(e.contains("--jobs 0"), "{e}");
    let e = refused(&wisemove(&[
        "train",
        "sanity",
        "cartpole",
        "--checkpoint-every",
        "0",
    ]));
    assert!(e.contains("--checkpoint-every 0"), "{e}");
    let e = refused(&wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--checkpoint-every",
        "0",
        "--out",
        s(&tmp.path().join("x")),
    ]));
    assert!(e.contains("--checkpoint-every 0"), "{e}");
    let e = refused(&wisemove(&[
        "train", "sanity", "cartpole", "--seeds", "1,1",
    ]));
    assert!(e.contains("seed 1 is given twice"), "{e}");
    // More jobs than episodes: only the episodes' worth of threads start.
    let out = ok(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--episodes",
        "10",
        "--jobs",
        "10000",
    ]));
    assert!(out.contains("10 option episodes"), "{out}");
}

#[test]
fn a_json_array_is_no_scenario_config_or_hierarchy() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a.json");
    std::fs::write(&a, "[0.5, 7]").unwrap();
    let e = refused(&wisemove(&["episode", "--scenario", s(&a)]));
    assert!(e.contains("JSON object"), "{e}");
    let e = refused(&wisemove(&[
        "evaluate",
        "--option",
        "Stop",
        "--scenario",
        s(&a),
    ]));
    assert!(e.contains("JSON object"), "{e}");
    let e = refused(&wisemove(&[
        "train",
        "sanity",
        "cartpole",
        "--config",
        s(&a),
    ]));
    assert!(e.contains("JSON object"), "{e}");
    let e = refused(&wisemove(&["evaluate", "--hierarchy", s(&a)]));
    assert!(e.contains("JSON object"), "{e}");
}

#[test]
fn verify_takes_a_final_blank_line_and_refuses_duplicate_keys() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path().join("t.jsonl");
    std::fs::write(&t, "{\"a\": true}\n{\"a\": false}\n\n").unwrap();
    let out = ok(&wisemove(&["verify", "--trace", s(&t), "--formula", "G a"]));
    assert!(out.contains("\"verdict\":\"false\""), "{out}");
    std::fs::write(&t, "{\"a\": true}\n\n{\"a\": false}\n").unwrap();
    let e = refused(&wisemove(&["verify", "--trace", s(&t), "--formula", "G a"]));
    assert!(e.contains("line 2") && e.contains("blank line"), "{e}");
    std::fs::write(&t, "{\"a\": true, \"a\": false}\n").unwrap();
    let e = refused(&wisemove(&["verify", "--trace", s(&t), "--formula", "G a"]));
    assert!(
        e.contains("line 1") && e.contains("\"a\" appears twice"),
        "{e}"
    );
    std::fs::write(&t, "{\"step\": 0, \"aps\": {\"b\": true, \"b\": true}}\n").unwrap();
    let e = refused(&wisemove(&["verify", "--trace", s(&t), "--formula", "G b"]));
    assert!(e.contains("\"b\" appears twice"), "{e}");
    let e = refused(&wisemove(&["verify", "--check", "a && b"]));
    assert!(
        e.contains("write `and`") && e.contains("expected `and`, `or`, `=>`, `U` or the end"),
        "{e}"
    );
}

#[test]
fn a_hierarchy_without_some_options_is_run_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let h = tmp.path().join("h.json");
    std::fs::write(
        &h,
        r#"{"options": {"KeepLane": {"policy": "programmed"}, "Stop": {"policy": "programmed"},
            "Wait": {"policy": "programmed"}}, "high_level": {"policy": "programmed"}}"#,
    )
    .unwrap();
    let o = wisemove(&["evaluate", "--hierarchy", s(&h), "--episodes", "2"]);
    ok(&o);
    let e = stderr(&o);
    assert!(
        e.contains("warning: hierarchy file") && e.contains("leaves out Follow, ChangeLane"),
        "{e}"
    );
}

#[test]
fn one_json_convention_for_every_command() {
    let tmp = tempfile::tempdir().unwrap();
    // `--json -` (or a bare --json): the document alone on stdout.
    for args in [
        &["episode", "--seed", "1", "--json", "-"][..],
        &["episode", "--seed", "1", "--json"],
        &["episode", "--episodes", "3", "--json"],
        &[
            "evaluate",
            "--option",
            "Stop",
            "--episodes",
            "3",
            "--json",
            "-",
        ],
        &["train", "sanity", "cartpole", "--steps", "300", "--json"],
    ] {
        let o = wisemove(args);
        let out = ok(&o);
        let v: serde_json::Value = serde_json::from_str(&out)
            .unwrap_or_else(|e| panic!("{args:?}: stdout is not one JSON document ({e}): {out}"));
        assert!(v.is_object(), "{args:?}");
    }
    // `--json FILE`: the file, and the human-readable summary on stdout.
    let f = tmp.path().join("o.json");
    let out = ok(&wisemove(&["episode", "--seed", "1", "--json", s(&f)]));
    assert!(out.starts_with("seed 1: "), "{out}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&f).unwrap()).unwrap();
    assert!(v["outcome"].is_string(), "{v}");
}

#[test]
fn flags_that_do_not_apply_are_errors_naming_the_right_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = tmp.path().join("s.json");
    std::fs::write(&sc, "{}").unwrap();
    let h = programmed();
    let e = refused(&wisemove(&[
        "episode",
        "--driver",
        "random",
        "--hierarchy",
        s(&h),
    ]));
    assert!(e.contains("--driver") && e.contains("--hierarchy"), "{e}");
    let e = refused(&wisemove(&[
        "evaluate",
        "--hierarchy",
        s(&h),
        "--scenario",
        s(&sc),
    ]));
    assert!(e.starts_with("error: --scenario: hierarchy file"), "{e}");
    let e = refused(&wisemove(&[
        "episode",
        "--hierarchy",
        s(&h),
        "--scenario",
        s(&sc),
    ]));
    assert!(
        e.starts_with("error: --scenario: a hierarchy file names its own scenario"),
        "{e}"
    );
    let trace = tmp.path().join("t.jsonl");
    ok(&wisemove(&["episode", "--trace", s(&trace)]));
    let gif = tmp.path().join("x.gif");
    let e = refused(&wisemove(&[
        "render",
        "--trace",
        s(&trace),
        "--gif",
        s(&gif),
        "--stride",
        "0",
    ]));
    assert!(e.contains("--stride 0: must be at least 1"), "{e}");
    let e = refused(&wisemove(&[
        "render",
        "--trace",
        s(&trace),
        "--gif",
        s(&gif),
        "--pixels-per-metre",
        "-1",
    ]));
    assert!(
        e.contains("--pixels-per-metre -1: must be a positive number"),
        "{e}"
    );
    let e = refused(&wisemove(&[
        "render",
        "--trace",
        s(&trace),
        "--gif",
        s(&gif),
        "--pixels-per-metre",
        "1000",
    ]));
    assert!(e.contains("--pixels-per-metre 1000"), "{e}");
    assert!(!gif.exists());
}

// ---------------------------------------------------------------- resume

#[test]
fn resuming_a_sanity_run_refuses_contradicting_flags_and_honours_the_step_total() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    ok(&wisemove(&[
        "train",
        "sanity",
        "cartpole",
        "--steps",
        "400",
        "--checkpoint-every",
        "200",
        "--out",
        s(&out),
    ]));
    let resume = |extra: &[&str]| {
        let mut a = vec!["train", "sanity", "cartpole", "--resume", s(&out)];
        a.extend_from_slice(extra);
        wisemove(&a)
    };
    let e = refused(&resume(&["--seed", "5"]));
    assert!(
        e.contains("--seed 5: conflicts with the run being resumed") && e.contains("seed 0"),
        "{e}"
    );
    let c = tmp.path().join("c.json");
    std::fs::write(&c, r#"{"gamma": 0.9}"#).unwrap();
    let e = refused(&resume(&["--config", s(&c)]));
    assert!(e.contains("--config") && e.contains("conflicts"), "{e}");
    let e = refused(&resume(&["--steps", "100"]));
    assert!(e.contains("has done 400 steps already"), "{e}");
    let e = refused(&wisemove(&[
        "train",
        "sanity",
        "pendulum",
        "--resume",
        s(&out),
    ]));
    assert!(e.contains("a cartpole run"), "{e}");
    // The run's own seed is accepted; the new total and interval are honoured.
    let json = ok(&resume(&[
        "--seed",
        "0",
        "--steps",
        "600",
        "--checkpoint-every",
        "100",
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        (v["seed"].as_u64(), v["steps"].as_u64()),
        (Some(0), Some(600))
    );
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["steps"], 600);
    assert_eq!(run["checkpoint_every"], 100);

    // A hand-edited state.json (here a field no version writes) is refused: its
    // checksum no longer matches.
    let state = out.join("checkpoint/state.json");
    let mut st: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&state).unwrap()).unwrap();
    st["state"]["run"]["note"] = serde_json::json!("edited");
    std::fs::write(&state, serde_json::to_vec(&st).unwrap()).unwrap();
    let e = refused(&resume(&["--steps", "800"]));
    assert!(e.contains("checksum") && e.contains("state.json"), "{e}");
}

#[test]
fn resuming_a_driving_run_refuses_another_seed_and_a_total_below_the_steps_done() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("ddpg.json");
    std::fs::write(&cfg, TINY_DDPG).unwrap();
    let out = tmp.path().join("stop");
    ok(&wisemove(&[
        "train",
        "low",
        "--option",
        "Stop",
        "--steps",
        "200",
        "--seed",
        "2",
        "--config",
        s(&cfg),
        "--checkpoint-every",
        "100",
        "--out",
        s(&out),
    ]));
    let e = refused(&wisemove(&[
        "train",
        "low",
        "--resume",
        s(&out),
        "--seed",
        "3",
    ]));
    assert!(
        e.contains("--seed 3: conflicts") && e.contains("seed 2"),
        "{e}"
    );
    let e = refused(&wisemove(&[
        "train",
        "low",
        "--resume",
        s(&out),
        "--steps",
        "100",
    ]));
    assert!(e.contains("has done 200 steps already"), "{e}");
    // The run's own seed is accepted; the new total and interval are honoured.
    let stdout = ok(&wisemove(&[
        "train",
        "low",
        "--resume",
        s(&out),
        "--seed",
        "2",
        "--steps",
        "300",
        "--checkpoint-every",
        "50",
    ]));
    assert!(stdout.contains("seed 2: 300 steps"), "{stdout}");
    let e = refused(&wisemove(&[
        "train",
        "low",
        "--resume",
        s(&out),
        "--checkpoint-every",
        "0",
    ]));
    assert!(e.contains("--checkpoint-every 0"), "{e}");
}
