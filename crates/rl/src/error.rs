//! The error of training, evaluation and checkpointing.

use crate::checkpoint::CheckpointError;
use crate::env::EnvError;

/// Anything that stops a training or evaluation run.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The environment refused a step or reset.
    #[error("environment error at step {step}: {source}")]
    Env {
        /// Environment step counter when it happened.
        step: usize,
        /// What the environment said.
        source: EnvError,
    },
    /// Reading or writing a checkpoint failed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The configuration does not fit the environment or is out of range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A discrete environment offered no valid action in a non-terminal state.
    #[error("no valid action (empty action mask) at step {step}")]
    NoValidAction {
        /// Environment step counter.
        step: usize,
    },
    /// The learner produced a non-finite loss (diverged).
    #[error("{what} is not finite ({value}) at step {step}; the learner diverged")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Its value.
        value: f32,
        /// Environment step counter.
        step: usize,
    },
}
