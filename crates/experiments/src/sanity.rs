//! The run-directory protocol of `train sanity`: DDPG on Pendulum, DQN on CartPole
//! ([`wisemove_rl::sanity`] is the train-then-evaluate protocol itself), with the
//! same run file and resumption as the driving runs ([`crate::runs`]).
//!
//! Output directory `DIR` of a run: `run.json` ([`RUN_FILE`]: the run's settings,
//! a [`SanityRun`], read back on resumption), `checkpoint/` (weights, optimiser,
//! replay), `metrics.csv`, `metrics.json`, `curve.png` and `eval.json`
//! ([`EVAL_FILE`]: the evaluation of the deterministic policy). Several seeds of
//! one command each have their own directory, [`seed_dir`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use wisemove_host::json::ObjectError;
use wisemove_rl::sanity::{self as protocol, SanityConfig, SanityOutcome, SanityTask};
use wisemove_rl::{Progress, TrainError};

use crate::runs::{check_resumable, write_json, RunError, RUN_FILE};

/// Checkpoint interval of a sanity run given none \[environment steps\].
pub const CHECKPOINT_EVERY: usize = 5_000;

/// Name of the evaluation file in a sanity run's directory.
pub const EVAL_FILE: &str = "eval.json";

/// The settings of a `train sanity` run, kept in `DIR/run.json` so a resumption
/// continues the same run (and refuses settings that contradict it).
///
/// The file holds `task`, `seed`, `steps`, `config` (every field of the task's
/// [`wisemove_rl::DdpgConfig`] or [`wisemove_rl::DqnConfig`]) and
/// `checkpoint_every`; a recorded config under a former setting name
/// ([`wisemove_rl::renamed`]) reads as the current one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SanityRunFile", into = "SanityRunFile")]
pub struct SanityRun {
    /// The task.
    pub task: SanityTask,
    /// Training seed.
    pub seed: u64,
    /// Training steps (environment steps).
    pub steps: usize,
    /// The task's algorithm's hyperparameters.
    pub config: SanityConfig,
    /// Checkpoint interval \[environment steps\].
    pub checkpoint_every: usize,
}

/// `run.json` as written: the hyperparameters as the JSON of the task's config.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SanityRunFile {
    task: SanityTask,
    seed: u64,
    steps: usize,
    config: serde_json::Value,
    checkpoint_every: usize,
}

/// The JSON of `config`, every field.
fn config_value(config: &SanityConfig) -> serde_json::Value {
    match config {
        SanityConfig::Ddpg(c) => serde_json::to_value(c),
        SanityConfig::Dqn(c) => serde_json::to_value(c),
    }
    .expect("a config serialises")
}

impl From<SanityRun> for SanityRunFile {
    fn from(run: SanityRun) -> Self {
        SanityRunFile {
            task: run.task,
            seed: run.seed,
            steps: run.steps,
            config: config_value(&run.config),
            checkpoint_every: run.checkpoint_every,
        }
    }
}

impl TryFrom<SanityRunFile> for SanityRun {
    type Error = serde_json::Error;

    fn try_from(file: SanityRunFile) -> Result<Self, Self::Error> {
        let (config, _renamed) = SanityConfig::from_json(file.task, &file.config.to_string())?;
        Ok(SanityRun {
            task: file.task,
            seed: file.seed,
            steps: file.steps,
            config,
            checkpoint_every: file.checkpoint_every,
        })
    }
}

/// The settings a command asks for, each `None` where it gives none: a fresh run
/// takes the defaults for those ([`SanityRequest::fresh`]), a resumed one the
/// recorded ones ([`resume_sanity`]).
#[derive(Clone, Debug, Default)]
pub struct SanityRequest {
    /// Training seed.
    pub seed: Option<u64>,
    /// Training steps; on resumption the new total.
    pub steps: Option<usize>,
    /// Hyperparameters (of the task's algorithm).
    pub config: Option<SanityConfig>,
    /// The file `config` was read from, as a conflict names it.
    pub config_file: Option<PathBuf>,
    /// Checkpoint interval \[environment steps\].
    pub checkpoint_every: Option<usize>,
}

impl SanityRequest {
    /// A fresh run of `task` with `seed` (a command with several seeds asks for
    /// each): the settings asked for, the task's defaults for the others
    /// ([`SanityTask::default_steps`], [`SanityConfig::default_for`],
    /// [`CHECKPOINT_EVERY`]).
    pub fn fresh(&self, task: SanityTask, seed: u64) -> SanityRun {
        SanityRun {
            task,
            seed,
            steps: self.steps.unwrap_or_else(|| task.default_steps()),
            config: self
                .config
                .clone()
                .unwrap_or_else(|| SanityConfig::default_for(task)),
            checkpoint_every: self.checkpoint_every.unwrap_or(CHECKPOINT_EVERY),
        }
    }
}

/// Why a sanity run could not be resumed or trained.
#[derive(Debug, thiserror::Error)]
pub enum SanityError {
    /// A run-directory error: no checkpoint to resume, a run file that does not
    /// parse, a file that cannot be written.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The run file of the run being resumed cannot be read.
    #[error("reading --resume: run file {path}: {source}")]
    ReadRun {
        /// The run file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The run file is not a JSON object (an array would be read positionally,
    /// past the unknown-field check).
    #[error("--resume: run file {path}: expected a JSON object of named fields")]
    NotAnObject {
        /// The run file.
        path: PathBuf,
    },
    /// The task asked for is not the run's.
    #[error(
        "task {}: conflicts with the run being resumed ({}), a {} run",
        .task.name(), .path.display(), .recorded.name()
    )]
    Task {
        /// The task asked for.
        task: SanityTask,
        /// The run's.
        recorded: SanityTask,
        /// The run file.
        path: PathBuf,
    },
    /// The seed asked for is not the run's.
    #[error(
        "--seed {seed}: conflicts with the run being resumed ({}), which has seed {recorded}; \
         drop --seed",
        .path.display()
    )]
    Seed {
        /// The seed asked for.
        seed: u64,
        /// The run's.
        recorded: u64,
        /// The run file.
        path: PathBuf,
    },
    /// The hyperparameters asked for are not the run's.
    #[error(
        "--config {}: conflicts with the hyperparameters of the run being resumed ({}); drop \
         --config",
        .file.display(), .path.display()
    )]
    Config {
        /// The config file given.
        file: PathBuf,
        /// The run file.
        path: PathBuf,
    },
    /// The new step total is below the steps the run has done.
    #[error(
        "--steps {steps}: the run being resumed has done {done} steps already; give --steps \
         {done} or more"
    )]
    Steps {
        /// The total asked for.
        steps: usize,
        /// The steps the checkpoint has done.
        done: usize,
    },
    /// Training or evaluation failed.
    #[error("{} seed {seed}: {source}", .task.name())]
    Train {
        /// The task.
        task: SanityTask,
        /// The seed.
        seed: u64,
        /// Why.
        source: TrainError,
    },
}

/// The directory of seed `seed` in `base` when one command trains several:
/// `base/seed-S`.
pub fn seed_dir(base: &Path, seed: u64) -> PathBuf {
    base.join(format!("seed-{seed}"))
}

/// Reads the run file of the run directory `dir`.
fn read_run(dir: &Path) -> Result<SanityRun, SanityError> {
    let path = dir.join(RUN_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| SanityError::ReadRun {
        path: path.clone(),
        source,
    })?;
    wisemove_host::json::from_object_str(&text).map_err(|e| match e {
        ObjectError::NotAnObject => SanityError::NotAnObject { path },
        ObjectError::Parse(source) => RunError::ParseRun { path, source }.into(),
    })
}

/// The settings of the run of `task` in `dir` to resume, with `request` checked
/// against them: a task, seed or config other than the run's is an error; the
/// step total (not below the steps the checkpoint has done,
/// [`wisemove_rl::checkpoint::steps_done`]) and the checkpoint interval asked for
/// replace the run's.
pub fn resume_sanity(
    dir: &Path,
    task: SanityTask,
    request: &SanityRequest,
) -> Result<SanityRun, SanityError> {
    check_resumable(dir)?;
    let mut run = read_run(dir)?;
    let path = || dir.join(RUN_FILE);
    if run.task != task {
        return Err(SanityError::Task {
            task,
            recorded: run.task,
            path: path(),
        });
    }
    if let Some(seed) = request.seed.filter(|s| *s != run.seed) {
        return Err(SanityError::Seed {
            seed,
            recorded: run.seed,
            path: path(),
        });
    }
    if let Some(c) = &request.config {
        if config_value(c) != config_value(&run.config) {
            return Err(SanityError::Config {
                file: request.config_file.clone().unwrap_or_default(),
                path: path(),
            });
        }
    }
    if let Some(steps) = request.steps {
        // a checkpoint whose state cannot be read counts none here: training
        // reports what is wrong with it
        let done = wisemove_rl::checkpoint::steps_done(&dir.join("checkpoint")).unwrap_or(0);
        if steps < done {
            return Err(SanityError::Steps { steps, done });
        }
        run.steps = steps;
    }
    if let Some(every) = request.checkpoint_every {
        run.checkpoint_every = every;
    }
    Ok(run)
}

/// Trains `run` and evaluates its deterministic policy
/// ([`wisemove_rl::sanity::run_sanity`]). With a directory `dir`, the run's
/// settings are written to its `run.json` first, the run checkpoints into
/// `dir/checkpoint` (resuming from it if `resume`), and its metrics and
/// `eval.json` are written at the end.
pub fn train_sanity(
    run: &SanityRun,
    dir: Option<&Path>,
    resume: bool,
    progress: &dyn Progress,
) -> Result<SanityOutcome, SanityError> {
    if let Some(dir) = dir {
        write_json(&dir.join(RUN_FILE), run)?;
    }
    let settings = protocol::SanityRun {
        task: run.task,
        seed: run.seed,
        steps: run.steps,
        config: run.config.clone(),
        checkpoint_dir: dir.map(|d| d.join("checkpoint")),
        checkpoint_every: run.checkpoint_every,
        resume,
    };
    let outcome =
        protocol::run_sanity(&settings, progress).map_err(|source| SanityError::Train {
            task: run.task,
            seed: run.seed,
            source,
        })?;
    if let Some(dir) = dir {
        crate::plot::write_metrics(&outcome.metrics, dir).map_err(|source| RunError::Metrics {
            dir: dir.to_path_buf(),
            source,
        })?;
        write_json(&dir.join(EVAL_FILE), &outcome.eval)?;
    }
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wisemove_rl::{DqnConfig, OffPolicyConfig};

    fn tiny_cartpole() -> SanityRun {
        SanityRun {
            task: SanityTask::Cartpole,
            seed: 4,
            steps: 300,
            config: SanityConfig::Dqn(DqnConfig {
                hidden: vec![8],
                off_policy: OffPolicyConfig {
                    batch_size: 8,
                    learning_starts: 50,
                    buffer_size: 200,
                    ..DqnConfig::default().off_policy
                },
                ..DqnConfig::default()
            }),
            checkpoint_every: 100,
        }
    }

    #[test]
    fn the_run_file_keeps_its_fields_and_reads_former_names() {
        let run = tiny_cartpole();
        let v = serde_json::to_value(&run).unwrap();
        assert_eq!(v["task"], "cartpole");
        assert_eq!(v["config"]["batch_size"], 8);
        let text = serde_json::to_string(&run).unwrap();
        assert!(
            text.starts_with(r#"{"task":"cartpole","seed":4,"steps":300,"config":{"#),
            "{text}"
        );
        assert!(text.ends_with(r#","checkpoint_every":100}"#), "{text}");
        let back: SanityRun = serde_json::from_str(&text).unwrap();
        assert_eq!(back, run);
        // a config recorded under a former name reads as the current one
        let mut old = v.clone();
        let config = old["config"].as_object_mut().unwrap();
        let every = config.remove("train_freq").unwrap();
        config.insert("train_every".into(), every);
        let back: SanityRun = serde_json::from_value(old).unwrap();
        assert_eq!(back, run);
        let mut extra = v;
        extra["note"] = "x".into();
        let e = serde_json::from_value::<SanityRun>(extra).unwrap_err();
        assert!(e.to_string().contains("unknown field `note`"), "{e}");
    }

    #[test]
    fn a_resumption_is_checked_against_the_run_and_continues_it() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let run = tiny_cartpole();
        let request = SanityRequest::default();
        let e = resume_sanity(&dir, SanityTask::Cartpole, &request).unwrap_err();
        assert!(e.to_string().contains("no checkpoint in"), "{e}");
        let first = train_sanity(&run, Some(&dir), false, &wisemove_rl::NoProgress).unwrap();
        assert_eq!(first.result.steps, 300);
        for file in [
            RUN_FILE,
            EVAL_FILE,
            "metrics.csv",
            "metrics.json",
            "curve.png",
        ] {
            assert!(dir.join(file).is_file(), "{file}");
        }
        assert_eq!(
            resume_sanity(&dir, SanityTask::Cartpole, &request).unwrap(),
            run
        );
        let e = resume_sanity(&dir, SanityTask::Pendulum, &request).unwrap_err();
        assert!(matches!(e, SanityError::Task { .. }), "{e}");
        assert!(e.to_string().contains("a cartpole run"), "{e}");
        let ask = |r: SanityRequest| resume_sanity(&dir, SanityTask::Cartpole, &r);
        let e = ask(SanityRequest {
            seed: Some(5),
            ..SanityRequest::default()
        })
        .unwrap_err();
        assert!(e.to_string().starts_with("--seed 5: conflicts"), "{e}");
        let e = ask(SanityRequest {
            config: Some(SanityConfig::default_for(SanityTask::Cartpole)),
            config_file: Some("c.json".into()),
            ..SanityRequest::default()
        })
        .unwrap_err();
        assert!(
            e.to_string().starts_with("--config c.json: conflicts"),
            "{e}"
        );
        let e = ask(SanityRequest {
            steps: Some(299),
            ..SanityRequest::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("has done 300 steps already"), "{e}");
        let more = ask(SanityRequest {
            seed: Some(4),
            steps: Some(400),
            config: Some(run.config.clone()),
            checkpoint_every: Some(50),
            ..SanityRequest::default()
        })
        .unwrap();
        assert_eq!((more.steps, more.checkpoint_every), (400, 50));
        let second = train_sanity(&more, Some(&dir), true, &wisemove_rl::NoProgress).unwrap();
        assert_eq!(second.result.steps, 400);
        assert_eq!(
            resume_sanity(&dir, SanityTask::Cartpole, &request).unwrap(),
            more
        );
        std::fs::write(dir.join(RUN_FILE), "[]").unwrap();
        let e = ask(SanityRequest::default()).unwrap_err();
        assert!(matches!(e, SanityError::NotAnObject { .. }), "{e}");
    }
}
