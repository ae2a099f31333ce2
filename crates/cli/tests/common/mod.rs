//! What every CLI test file needs: run the binary, check how it ended, find the
//! repository's files. Each test file is its own crate and uses part of this, so
//! the rest would be reported unused there.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `wisemove` binary of this build, to add arguments to.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wisemove"))
}

/// Runs `wisemove ARGS…` to the end.
pub fn wisemove(args: &[&str]) -> Output {
    command().args(args).output().expect("the binary runs")
}

/// The command's stderr, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The command's stdout, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts the command succeeded; its stdout.
pub fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", stderr(o));
    stdout(o)
}

/// Asserts the command was refused as the binary refuses bad input (exit code 2,
/// nothing on stdout, no panic); its stderr.
pub fn refused(o: &Output) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(o.stdout.is_empty(), "stdout: {}", stdout(o));
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// Asserts the command was [`refused`] with `needle` in its message.
pub fn fails(o: &Output, needle: &str) {
    let err = refused(o);
    assert!(err.contains(needle), "{needle:?} not in {err}");
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("test paths are UTF-8")
}

/// A file of the repository, `rel` from its root.
pub fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The shipped programmed hierarchy, `configs/programmed.json`.
pub fn programmed() -> PathBuf {
    repo_file("configs/programmed.json")
}

/// A JSON file's contents.
pub fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).expect("the file exists")).expect("the file is JSON")
}
