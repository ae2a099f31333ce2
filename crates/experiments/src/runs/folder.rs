//! A run directory: the names of its files, reading and writing them, and
//! starting a run in it or resuming the one it holds.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{RunError, RunFile};

/// Name of the run-settings file in an output directory.
pub const RUN_FILE: &str = "run.json";
/// Name of the hierarchy snippet in an output directory.
pub const HIERARCHY_FILE: &str = "hierarchy.json";
/// The trained network in a run directory: a policy file
/// (`wisemove_options::learned`), what its hierarchy file's `{"learned": ...}` names.
pub const POLICY_FILE: &str = "policy.safetensors";

/// Writes `value` as pretty JSON and a newline to `path`, atomically
/// ([`wisemove_host::json::write_pretty`]), creating its folder if needed.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), RunError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| RunError::CreateDir {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    wisemove_host::json::write_pretty(path, value).map_err(|source| RunError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads the settings of the run in `dir`.
pub fn read_run<T: serde::de::DeserializeOwned>(dir: &Path) -> Result<T, RunError> {
    read_json(dir, RUN_FILE)
}

/// Reads the JSON file `name` of the run directory `dir` being resumed.
pub(super) fn read_json<T: serde::de::DeserializeOwned>(
    dir: &Path,
    name: &str,
) -> Result<T, RunError> {
    use wisemove_host::json::ReadError;
    wisemove_host::json::read(&dir.join(name)).map_err(|e| match e {
        ReadError::Io { path, source } => RunError::ReadRun {
            dir: dir.to_path_buf(),
            path,
            source,
        },
        ReadError::Parse { path, source } => RunError::ParseRun { path, source },
    })
}

/// Errors unless `dir` holds a checkpoint to resume from.
pub fn check_resumable(dir: &Path) -> Result<(), RunError> {
    let ckpt = dir.join("checkpoint");
    if !wisemove_rl::checkpoint::exists(&ckpt) {
        return Err(RunError::NoCheckpoint {
            dir: dir.to_path_buf(),
            checkpoint: ckpt,
        });
    }
    Ok(())
}

/// The run's directory, its settings and whether it resumes: from `resume` (its
/// `run.json`, with a new step total if given), or a fresh run whose settings
/// `fresh` builds and which is recorded in `out/run.json` before training starts.
pub fn start_or_resume<R: RunFile, E: From<RunError>>(
    resume: Option<&Path>,
    steps: Option<usize>,
    fresh: impl FnOnce() -> Result<(PathBuf, R), E>,
) -> Result<(PathBuf, R, bool), E> {
    if let Some(dir) = resume {
        check_resumable(dir)?;
        let mut run: R = read_run(dir)?;
        if let Some(s) = steps {
            run.set_steps(s);
        }
        return Ok((dir.to_path_buf(), run, true));
    }
    let (out, run) = fresh()?;
    std::fs::create_dir_all(&out).map_err(|source| RunError::CreateDir {
        path: out.clone(),
        source,
    })?;
    write_json(&out.join(RUN_FILE), &run)?;
    Ok((out, run, false))
}
