//! The environment interfaces the learners train on.
//!
//! Both are Gym-like and minimal so that the sanity tasks here, the options crate's
//! option-level environments and the high-level option environment can implement
//! them. An environment writes observations into a caller-owned buffer (no
//! allocation per step) and reports a failed step (for example a NaN action) as an
//! [`EnvError`], never a panic.
//!
//! Episodes are reset with an explicit seed; an environment must be deterministic
//! given that seed and the actions. The trainers rely on this for reproducible runs
//! and take checkpoints only at episode boundaries, so environments need no state
//! serialisation.

pub use wisemove_policy::Mask;
use wisemove_policy::MAX_CHOICES;

/// The outcome of one environment step (the observation goes into the caller's buffer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvStep {
    /// Reward for this step.
    pub reward: f32,
    /// The episode reached a terminal state: the learner does not bootstrap from it.
    pub terminated: bool,
    /// The episode was cut off (time limit) in a non-terminal state: the learner
    /// still bootstraps from it.
    pub truncated: bool,
    /// Whether the episode was a success, when the task defines one and the episode
    /// ended on this step; `None` otherwise.
    pub success: Option<bool>,
    /// The constraint cost of this step (≥ 0; 0 for a task without one): what a
    /// learner under a cost limit keeps the episode's sum of below the limit.
    pub cost: f32,
}

impl EnvStep {
    /// The episode ended on this step (terminated or truncated).
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A step or reset the environment could not perform.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The action vector has the wrong number of components.
    #[error("action has {got} components, the environment expects {expected}")]
    ActionLength {
        /// Components the environment expects.
        expected: usize,
        /// Components given.
        got: usize,
    },
    /// An action component is NaN or infinite.
    #[error("action component {index} is {value}, not a finite number")]
    NonFiniteAction {
        /// Index of the offending component.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A discrete action index is out of range.
    #[error("action {action} is out of range: the environment has {num_actions} actions")]
    ActionOutOfRange {
        /// The action given.
        action: usize,
        /// Number of actions of the environment.
        num_actions: usize,
    },
    /// A discrete action was chosen although the action mask forbids it.
    #[error("action {action} is not available in the current state (masked out)")]
    MaskedAction {
        /// The action given.
        action: usize,
    },
    /// `step` was called after the episode ended, without `reset`.
    #[error("step called after the episode ended; call reset first")]
    EpisodeOver,
    /// The observation buffer has the wrong length.
    #[error("observation buffer has {got} entries, the environment writes {expected}")]
    ObsLength {
        /// Entries the environment writes.
        expected: usize,
        /// Length of the buffer given.
        got: usize,
    },
    /// Any other failure of an environment implemented elsewhere.
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

/// An environment with a continuous, bounded action vector (DDPG's interface).
pub trait ContinuousEnv {
    /// Length of the observation vector.
    fn obs_dim(&self) -> usize;
    /// Length of the action vector.
    fn act_dim(&self) -> usize;
    /// Per-component lower and upper action bounds (each of length `act_dim`, lo < hi).
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>);
    /// Start a new episode from the seed; write the first observation into `obs`.
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError>;
    /// Apply `action` (within the bounds) for one step; write the next observation
    /// into `obs`.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<EnvStep, EnvError>;
}

/// Largest number of actions a [`DiscreteEnv`] may have (the width of a [`Mask`]).
pub const MAX_DISCRETE_ACTIONS: usize = MAX_CHOICES;

/// An environment with a finite action set and a state-dependent mask of valid
/// actions (DQN's interface; one step of the high-level option environment is one
/// whole option execution).
pub trait DiscreteEnv {
    /// Length of the observation vector.
    fn obs_dim(&self) -> usize;
    /// Number of actions (at most [`MAX_DISCRETE_ACTIONS`]).
    fn num_actions(&self) -> usize;
    /// The actions that are valid in the current state (for options: those whose
    /// precondition is not violated), by index. Called after `reset` and after
    /// each `step`.
    fn action_mask(&self) -> Mask;
    /// Start a new episode from the seed; write the first observation into `obs`.
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError>;
    /// Apply `action` for one step; write the next observation into `obs`.
    fn step(&mut self, action: usize, obs: &mut [f32]) -> Result<EnvStep, EnvError>;
}

/// Checks an observation buffer's length (`EnvError::ObsLength` otherwise).
pub fn check_obs(obs: &[f32], expected: usize) -> Result<(), EnvError> {
    if obs.len() == expected {
        Ok(())
    } else {
        Err(EnvError::ObsLength {
            expected,
            got: obs.len(),
        })
    }
}
