//! Algorithm sanity tasks with public solved scores: Pendulum-v1 for DDPG and
//! CartPole-v1 for DQN, and the train-then-evaluate protocol of
//! `wisemove train sanity`.

pub mod cartpole;
pub mod pendulum;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use cartpole::CartPole;
pub use pendulum::Pendulum;

use crate::ddpg::{train_ddpg, DdpgConfig};
use crate::dqn::{train_dqn, DqnConfig};
use crate::error::TrainError;
use crate::greedy::{evaluate_ddpg, evaluate_dqn, EvalSummary};
use crate::metrics::Metrics;
use crate::offpolicy::{RunEnd, TrainSettings};
use crate::progress::Progress;
use crate::renamed::{self, Renamed};

/// A sanity task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SanityTask {
    /// Pendulum-v1, trained with DDPG.
    Pendulum,
    /// CartPole-v1, trained with DQN.
    Cartpole,
}

impl SanityTask {
    /// Every task.
    pub const ALL: [SanityTask; 2] = [SanityTask::Pendulum, SanityTask::Cartpole];

    /// The task called `name` (as [`SanityTask::name`] gives it).
    pub fn from_name(name: &str) -> Option<SanityTask> {
        SanityTask::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The task's name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SanityTask::Pendulum => "pendulum",
            SanityTask::Cartpole => "cartpole",
        }
    }
    /// The training budget of the protocol: 20,000 (Pendulum) / 50,000 (CartPole) steps.
    pub fn default_steps(self) -> usize {
        match self {
            SanityTask::Pendulum => 20_000,
            SanityTask::Cartpole => 50_000,
        }
    }
    /// The solved mean return: -200 (Pendulum) / 475 (CartPole).
    pub fn solved_return(self) -> f32 {
        match self {
            SanityTask::Pendulum => -200.0,
            SanityTask::Cartpole => 475.0,
        }
    }
}

/// The algorithm's hyperparameters for a sanity run.
#[derive(Debug, Clone, PartialEq)]
pub enum SanityConfig {
    /// For Pendulum.
    Ddpg(DdpgConfig),
    /// For CartPole.
    Dqn(DqnConfig),
}

impl SanityConfig {
    /// The default hyperparameters of the task's algorithm.
    pub fn default_for(task: SanityTask) -> Self {
        match task {
            SanityTask::Pendulum => SanityConfig::Ddpg(DdpgConfig::default()),
            SanityTask::Cartpole => SanityConfig::Dqn(DqnConfig::default()),
        }
    }
    /// Parse the task's algorithm config from JSON (unknown fields are errors that
    /// name the field; missing fields take their defaults), with the former names
    /// it used ([`crate::renamed`]).
    pub fn from_json(
        task: SanityTask,
        json: &str,
    ) -> Result<(Self, Vec<Renamed>), serde_json::Error> {
        Ok(match task {
            SanityTask::Pendulum => {
                let (c, renamed) = renamed::from_json(json)?;
                (SanityConfig::Ddpg(c), renamed)
            }
            SanityTask::Cartpole => {
                let (c, renamed) = renamed::from_json(json)?;
                (SanityConfig::Dqn(c), renamed)
            }
        })
    }
}

/// Number of deterministic evaluation episodes after training.
pub const EVAL_EPISODES: usize = 20;
/// Offset between the training seed and the evaluation seed, so evaluation episodes
/// are not the training episodes.
pub const EVAL_SEED_OFFSET: u64 = 1_000_003;

/// The result line of a sanity run, as written by `--json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SanityResult {
    /// Task name.
    pub task: String,
    /// Training seed.
    pub seed: u64,
    /// Environment steps trained.
    pub steps: usize,
    /// Mean return of the deterministic policy over [`EVAL_EPISODES`] episodes.
    pub mean_return: f32,
}

/// Everything a sanity run produced.
#[derive(Debug, Clone)]
pub struct SanityOutcome {
    /// The result line.
    pub result: SanityResult,
    /// Evaluation details.
    pub eval: EvalSummary,
    /// Training metrics.
    pub metrics: Metrics,
    /// Whether the run completed or halted.
    pub end: RunEnd,
}

/// Options of a sanity run.
#[derive(Debug, Clone)]
pub struct SanityRun {
    /// The task.
    pub task: SanityTask,
    /// Training seed.
    pub seed: u64,
    /// Training steps.
    pub steps: usize,
    /// Hyperparameters (must match the task's algorithm).
    pub config: SanityConfig,
    /// Checkpoint directory, if any.
    pub checkpoint_dir: Option<PathBuf>,
    /// Checkpoint interval \[steps\].
    pub checkpoint_every: usize,
    /// Continue from the checkpoint.
    pub resume: bool,
}

/// Train on the task, then evaluate the deterministic policy.
pub fn run_sanity(run: &SanityRun, progress: &dyn Progress) -> Result<SanityOutcome, TrainError> {
    let opts = TrainSettings {
        total_steps: run.steps,
        seed: run.seed,
        checkpoint_dir: run.checkpoint_dir.clone(),
        checkpoint_every: run.checkpoint_every,
        halt_after_checkpoint_at: None,
        schedule_steps: None,
    };
    let eval_seed = run.seed.wrapping_add(EVAL_SEED_OFFSET);
    let (steps, eval, metrics, end) = match (&run.task, &run.config) {
        (SanityTask::Pendulum, SanityConfig::Ddpg(c)) => {
            let mut env = Pendulum::new();
            let t = train_ddpg(&mut env, c, &opts, run.resume, progress)?;
            (
                t.steps,
                evaluate_ddpg(&t.agent, &mut env, EVAL_EPISODES, eval_seed)?,
                t.metrics,
                t.end,
            )
        }
        (SanityTask::Cartpole, SanityConfig::Dqn(c)) => {
            let mut env = CartPole::new();
            let t = train_dqn(&mut env, c, &opts, run.resume, progress)?;
            (
                t.steps,
                evaluate_dqn(&t.agent, &mut env, EVAL_EPISODES, eval_seed)?,
                t.metrics,
                t.end,
            )
        }
        _ => {
            return Err(TrainError::Config(format!(
                "the config does not fit task {}",
                run.task.name()
            )))
        }
    };
    Ok(SanityOutcome {
        result: SanityResult {
            task: run.task.name().into(),
            seed: run.seed,
            steps,
            mean_return: eval.mean_return,
        },
        eval,
        metrics,
        end,
    })
}
