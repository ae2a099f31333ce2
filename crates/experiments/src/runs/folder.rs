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

/// Why a folder cannot hold a planned run ([`prepare_plan_dir`]); the message says
/// what is wrong with it, the caller names the folder.
#[derive(Debug, thiserror::Error)]
pub enum PlanDirError {
    /// A file is in the way.
    #[error("exists and is not a directory")]
    NotADirectory,
    /// The folder cannot be created.
    #[error("cannot create it: {0}")]
    Create(std::io::Error),
    /// The folder cannot be listed.
    #[error("cannot list it: {0}")]
    List(std::io::Error),
    /// Its plan file cannot be read.
    #[error("cannot read {plan}: {why}")]
    Unreadable {
        /// The plan file.
        plan: PathBuf,
        /// Why.
        why: String,
    },
    /// Its plan file records another plan.
    #[error(
        "made by another {what} ({field} is {found} there, {wanted_here} here; {plan})",
        found = wisemove_host::json::value_at(.recorded, .field),
        wanted_here = wisemove_host::json::value_at(.wanted, .field),
        plan = .plan.display()
    )]
    Mismatch {
        /// What the plan is of (`sweep`, `table2 run`).
        what: String,
        /// The plan file.
        plan: PathBuf,
        /// The dotted path of the first field that differs.
        field: String,
        /// The folder's plan as compared (`former` under it).
        recorded: Box<serde_json::Value>,
        /// This plan.
        wanted: Box<serde_json::Value>,
    },
    /// It holds something else.
    #[error(
        "is not empty and holds no {what} (no {plan}); give an empty or new directory",
        plan = .plan.display()
    )]
    NotEmpty {
        /// What the plan is of.
        what: String,
        /// The plan file it lacks.
        plan: PathBuf,
    },
    /// Nothing can be written in it.
    #[error("cannot write in it: {0}")]
    Unwritable(String),
}

/// Makes `dir` ready for the planned run `wanted` (of `what`: `sweep`, `table2
/// run`), whose plan is recorded in `dir/plan_file`: creates it; if it holds
/// that file, checks that it records the same plan (with `former`, what an
/// older plan file without a field meant, merged under it); otherwise refuses a
/// non-empty folder and records the plan. Refuses a folder nothing can be
/// written in. Whether it held the plan already (the run resumes). The one
/// check of `reproduce`'s folders and the Python sweep's.
pub fn prepare_plan_dir(
    dir: &Path,
    what: &str,
    plan_file: &str,
    wanted: &serde_json::Value,
    former: Option<&serde_json::Value>,
) -> Result<bool, PlanDirError> {
    if dir.exists() && !dir.is_dir() {
        return Err(PlanDirError::NotADirectory);
    }
    std::fs::create_dir_all(dir).map_err(PlanDirError::Create)?;
    let plan = dir.join(plan_file);
    let held = plan.is_file();
    if held {
        let recorded: serde_json::Value =
            wisemove_host::json::read(&plan).map_err(|e| PlanDirError::Unreadable {
                plan: plan.clone(),
                why: e.to_string(),
            })?;
        let found = match former {
            Some(former) => {
                let mut base = former.clone();
                wisemove_host::json::merge(&mut base, recorded);
                base
            }
            None => recorded,
        };
        if let Some(field) = wisemove_host::json::first_difference(&found, wanted) {
            return Err(PlanDirError::Mismatch {
                what: what.into(),
                field,
                plan,
                recorded: Box::new(found),
                wanted: Box::new(wanted.clone()),
            });
        }
    } else {
        let entries = std::fs::read_dir(dir).map_err(PlanDirError::List)?.count();
        if entries > 0 {
            return Err(PlanDirError::NotEmpty {
                what: what.into(),
                plan,
            });
        }
    }
    let probe = dir.join(format!(".write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"x")
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| PlanDirError::Unwritable(e.to_string()))?;
    if !held {
        wisemove_host::json::write_pretty(&plan, wanted)
            .map_err(|e| PlanDirError::Unwritable(e.to_string()))?;
    }
    Ok(held)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_folder_is_recorded_then_resumed_and_another_plan_is_refused_by_field() {
        let tmp = std::env::temp_dir().join(format!("wm-plan-dir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        let dir = tmp.join("out");
        let plan = serde_json::json!({"seed": 0, "train": {"steps": 300, "profile": "shaped"}});
        assert!(!prepare_plan_dir(&dir, "sweep", "sweep.json", &plan, None).unwrap());
        assert!(prepare_plan_dir(&dir, "sweep", "sweep.json", &plan, None).unwrap());
        let mut other = plan.clone();
        other["train"]["steps"] = 400.into();
        let err = prepare_plan_dir(&dir, "sweep", "sweep.json", &other, None).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("made by another sweep (train.steps is 300 there, 400 here;"),
            "{err}"
        );
        // an older plan file without a field: `former` says what it meant
        let old = serde_json::json!({"seed": 0, "train": {"steps": 300}});
        wisemove_host::json::write_pretty(&dir.join("sweep.json"), &old).unwrap();
        assert!(prepare_plan_dir(&dir, "sweep", "sweep.json", &plan, None).is_err());
        let former = serde_json::json!({"train": {"profile": "shaped"}});
        assert!(prepare_plan_dir(&dir, "sweep", "sweep.json", &plan, Some(&former)).unwrap());
        // a folder of something else, and a file in the way
        let busy = tmp.join("busy");
        std::fs::create_dir_all(&busy).unwrap();
        std::fs::write(busy.join("notes.txt"), "x").unwrap();
        let err = prepare_plan_dir(&busy, "sweep", "sweep.json", &plan, None).unwrap_err();
        assert!(matches!(err, PlanDirError::NotEmpty { .. }), "{err}");
        assert!(!busy.join("sweep.json").exists());
        let err = prepare_plan_dir(&busy.join("notes.txt"), "sweep", "sweep.json", &plan, None)
            .unwrap_err();
        assert!(matches!(err, PlanDirError::NotADirectory), "{err}");
        std::fs::remove_dir_all(&tmp).unwrap();
    }
}
