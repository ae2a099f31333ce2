//! The run-directory protocol of `train low` (DDPG on one option's environment) and
//! `train high` (double DQN over a hierarchy's options), shared by the CLI and the
//! Python bindings.
//!
//! Output directory `DIR` of either:
//! - `policy.safetensors`: the trained network as a policy file ([`wisemove_options::learned`]),
//!   what a hierarchy file's `{"learned": ...}` names;
//! - `hierarchy.json`: a hierarchy using it (`train low`: every option programmed
//!   except the trained one; `train high`: the given hierarchy with the learned high
//!   level);
//! - `checkpoint/` (weights, optimiser, replay; for resumption), `metrics.csv`,
//!   `metrics.json`, `curve.png`, and `run.json` (the run's settings, read back on
//!   resumption).
//!
//! The run settings (`spec`), the hyperparameters a run takes when given none
//! (`configs`), the run directory (`folder`) and the training (`train`) are
//! modules of their own, re-exported here.

mod configs;
mod folder;
mod spec;
mod train;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use wisemove_host::atomic::WriteError;
use wisemove_options::{HierarchyError, OptionEnvError, OptionKind};
use wisemove_policy::PolicyError;
use wisemove_rl::TrainError;

pub use configs::{
    config_over, high_dqn_config, high_dqn_config_with, option_ddpg_config, option_ddpg_config_with,
};
pub use folder::{
    check_resumable, prepare_plan_dir, read_run, start_or_resume, write_json, PlanDirError,
    HIERARCHY_FILE, POLICY_FILE, RUN_FILE,
};
pub use spec::{HighRun, LowRun, RunFile, Selection, DEFAULT_LOW_STEPS};
pub use train::{
    absolute_policies, last_success, train_high, train_low, validation_points, SelectionRecord,
    Validation, SELECTION_FILE, VALIDATION_SEED,
};

/// Why a run could not be started, trained or written.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Resumption asked for a directory without a checkpoint.
    #[error("--resume {dir}: no checkpoint in {checkpoint}")]
    NoCheckpoint {
        /// The run directory.
        dir: PathBuf,
        /// Where the checkpoint should be.
        checkpoint: PathBuf,
    },
    /// `run.json` (or another file of the run) cannot be read.
    #[error("--resume {dir}: reading {path}: {source}")]
    ReadRun {
        /// The run directory.
        dir: PathBuf,
        /// The run file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// `run.json` (or another file of the run) does not parse.
    #[error("{path}: {source}")]
    ParseRun {
        /// The run file.
        path: PathBuf,
        /// serde's message.
        source: serde_json::Error,
    },
    /// A directory cannot be created.
    #[error("creating {path}: {source}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// An output file cannot be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The error.
        source: WriteError,
    },
    /// The option name is unknown.
    #[error(transparent)]
    Option(#[from] wisemove_options::UnknownOption),
    /// The run's options specification names an AP its world lacks.
    #[error("spec: {}", .0.render())]
    Spec(wisemove_options::SpecError),
    /// The option environment cannot be built.
    #[error("option environment of {kind}: {source}")]
    Env {
        /// The option.
        kind: OptionKind,
        /// Why.
        source: OptionEnvError,
    },
    /// The high-level environment cannot be built.
    #[error(transparent)]
    Hierarchy(#[from] HierarchyError),
    /// Training failed.
    #[error("{what}: {source}")]
    Train {
        /// `training Stop`, `training the high-level policy`.
        what: String,
        /// Why.
        source: TrainError,
    },
    /// The trained policy cannot be exported.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The run's profile and its other settings disagree.
    #[error("profile: {0}")]
    Profile(String),
    /// The policy selection cannot run.
    #[error("{0}")]
    Selection(String),
    /// The learner's settings are out of range or too large for the machine.
    #[error(transparent)]
    Settings(TrainError),
    /// A validation failed.
    #[error("validating {what}: {message}")]
    Validate {
        /// The option validated.
        what: String,
        /// Why.
        message: String,
    },
    /// The metrics cannot be written.
    #[error("writing metrics to {dir}: {source}")]
    Metrics {
        /// The run directory.
        dir: PathBuf,
        /// Why.
        source: crate::plot::MetricsError,
    },
    /// A learned policy path of the hierarchy cannot be made absolute.
    #[error("{what}: {path}: {source}")]
    Canonicalize {
        /// `options.Stop.policy`, `high_level.policy`.
        what: String,
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// What a finished run reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Environment steps done.
    pub steps: usize,
    /// Episodes finished.
    pub episodes: usize,
    /// Success rate over the last episodes that define one (the metrics' rolling
    /// rate), `None` if none did.
    pub last_success: Option<f32>,
    /// The policy file written.
    pub policy: PathBuf,
    /// The hierarchy file written.
    pub hierarchy: PathBuf,
    /// The validation of the kept policy (`None` without validation).
    pub kept: Option<Validation>,
}
