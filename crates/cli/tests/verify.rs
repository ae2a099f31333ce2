//! `wisemove verify`: the exact command-line interface users and tools rely on.

use std::io::Write;
use std::path::Path;
use std::process::Output;

use serde_json::{json, Value};

mod common;
use common::{refused, wisemove};

const RULE: &str = "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))";

fn trace_file(lines: &[&str]) -> tempfile::NamedTempFile {
    let mut f = tempfile::NamedTempFile::new().unwrap();
    for l in lines {
        writeln!(f, "{l}").unwrap();
    }
    f
}

fn json_lines(out: &Output) -> Vec<Value> {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone())
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Bad input: exit code 2, nothing on stdout, a message on stderr containing `needle`.
fn assert_bad(args: &[&str], needle: &str) {
    let err = refused(&wisemove(args));
    assert!(
        err.contains(needle),
        "{args:?}: stderr `{err}` lacks `{needle}`"
    );
}

#[test]
fn per_step_and_final_verdicts() {
    let t = trace_file(&[
        r#"{"in_stop_region": true, "has_stopped_in_stop_region": false}"#,
        r#"{"in_stop_region": false, "has_stopped_in_stop_region": false}"#,
    ]);
    let path = t.path().to_str().unwrap();
    let out = wisemove(&[
        "verify",
        "--trace",
        path,
        "--formula",
        RULE,
        "--formula",
        "F in_stop_region",
        "--per-step",
    ]);
    let lines = json_lines(&out);
    assert_eq!(
        lines,
        vec![
            json!({"step": 0, "verdicts": ["undecided", "true"]}),
            json!({"step": 1, "verdicts": ["false", "true"]}),
            json!({"formula": RULE, "verdict": "false", "decided_at": 1, "finite": "false"}),
            json!({"formula": "F in_stop_region", "verdict": "true", "decided_at": 0, "finite": "true"}),
        ]
    );
    // Without --per-step only the final objects.
    let lines = json_lines(&wisemove(&[
        "verify",
        "--trace",
        path,
        "--formula",
        "X X in_stop_region",
    ]));
    assert_eq!(
        lines,
        vec![
            json!({"formula": "X X in_stop_region", "verdict": "undecided", "decided_at": null, "finite": "false"})
        ]
    );
}

#[test]
fn the_shipped_example_trace() {
    let example =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/traces/stop_region.jsonl");
    let path = example.to_str().unwrap();
    let lines = json_lines(&wisemove(&[
        "verify",
        "--trace",
        path,
        "--formula",
        RULE,
        "--formula",
        "G not stopped_now",
    ]));
    assert_eq!(lines[0]["verdict"], "undecided");
    assert_eq!(lines[0]["finite"], "true");
    assert_eq!(lines[1]["verdict"], "false");
    assert_eq!(lines[1]["decided_at"], 3);
}

#[test]
fn world_traces_are_read_from_their_aps_objects() {
    let t = trace_file(&[
        r#"{"header": {"seed": 1, "aps": ["a", "b"]}}"#,
        r#"{"step": 0, "ego": {"x": 0}, "aps": {"a": true, "b": false}, "verdicts": {}}"#,
        r#"{"step": 1, "ego": {"x": 1}, "aps": {"a": false, "b": true}, "verdicts": {}}"#,
        r#"{"outcome": "success", "steps": 2, "reason": "goal"}"#,
    ]);
    let lines = json_lines(&wisemove(&[
        "verify",
        "--trace",
        t.path().to_str().unwrap(),
        "--formula",
        "a U b",
        "--per-step",
    ]));
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[1], json!({"step": 1, "verdicts": ["true"]}));
    assert_eq!(lines[2]["decided_at"], 1);
}

#[test]
fn ap_traces_may_name_aps_like_world_trace_keys() {
    let t = trace_file(&[r#"{"header": true, "outcome": false, "aps": true}"#]);
    let lines = json_lines(&wisemove(&[
        "verify",
        "--trace",
        t.path().to_str().unwrap(),
        "--formula",
        "header and aps and not outcome",
    ]));
    assert_eq!(lines[0]["verdict"], "true");
}

#[test]
fn check_prints_the_fully_parenthesised_formula() {
    let out = wisemove(&["verify", "--check", "G a => b"]);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), "(G (a => b))\n");
    let out = wisemove(&["verify", "--check", "a U b => c", "--aps", "a,b,c"]);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), "(a U (b => c))\n");
    assert_bad(
        &["verify", "--check", "G a => bb", "--aps", "a,b"],
        "did you mean `b`",
    );
}

#[test]
fn bad_input_is_exit_2_with_nothing_on_stdout() {
    let good = trace_file(&[r#"{"a": true, "b": false}"#, r#"{"a": false, "b": false}"#]);
    let good = good.path().to_str().unwrap();
    // A parse error shows the formula and a caret under the span.
    assert_bad(
        &["verify", "--trace", good, "--formula", "a and (b or"],
        "a and (b or\n           ^",
    );
    assert_bad(
        &[
            "verify",
            "--trace",
            good,
            "--formula",
            "a",
            "--formula",
            "G c",
        ],
        "unknown atomic proposition `c`",
    );
    assert_bad(
        &[
            "verify",
            "--trace",
            "/nonexistent/trace.jsonl",
            "--formula",
            "a",
        ],
        "reading trace",
    );
    assert_bad(&["verify", "--formula", "a"], "--trace");
    assert_bad(&["verify", "--check", "a and"], "expected");

    let cases: [(&[&str], &str); 7] = [
        (
            &[r#"{"a": true}"#, r#"{"a": 1}"#],
            "line 2: key \"a\": expected a boolean",
        ),
        (&[r#"{"a": true}"#, r#"{"b": true}"#], "line 2: key \"b\""),
        (
            &[r#"{"a": true, "b": true}"#, r#"{"a": true}"#],
            "line 2: key \"b\" is missing",
        ),
        (&[r#"{"a": true}"#, "not json"], "line 2: not valid JSON"),
        (
            &[r#"{"a": true}"#, "[1, 2]"],
            "line 2: expected a JSON object",
        ),
        (&[r#"{"and": true}"#], "line 1"),
        (&[], "no states"),
    ];
    for (lines, needle) in cases {
        let t = trace_file(lines);
        assert_bad(
            &[
                "verify",
                "--trace",
                t.path().to_str().unwrap(),
                "--formula",
                "true",
                "--per-step",
            ],
            needle,
        );
    }
    // A bad line late in the trace still leaves stdout empty with --per-step.
    let t = trace_file(&[r#"{"a": true}"#, r#"{"a": true}"#, r#"{"a": "yes"}"#]);
    assert_bad(
        &[
            "verify",
            "--trace",
            t.path().to_str().unwrap(),
            "--formula",
            "a",
            "--per-step",
        ],
        "line 3",
    );
}
