//! The off-policy training loop shared by DDPG and DQN (as Stable-Baselines3's
//! off-policy base class): episodes, step counting, learning after each environment
//! step, metrics, progress (an [`Event`] to the run's [`Progress`] after every
//! step, episode and checkpoint), checkpoints and resumption. The algorithms plug in through
//! `OffPolicy` and differ only in how they act, store and learn.
//!
//! One RNG (ChaCha8, seeded from [`TrainSettings::seed`]) drives everything after
//! initialisation: episode reset seeds, exploration, minibatch sampling. Checkpoints
//! are taken at episode boundaries, so the environment needs no saved state: a
//! resumed run draws the next reset seed from the restored RNG and continues exactly
//! as an uninterrupted run would.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{self, Checkpoint};
use crate::env::EnvStep;
use crate::error::TrainError;
use crate::lagrangian::Lagrangian;
use crate::metrics::{Metrics, TrainingEpisode};
// the learners name the observer through the loop they hand it to
pub(crate) use crate::progress::Progress;
use crate::progress::{Event, Unit};

/// The settings DDPG and DQN share, declared once: [`crate::DdpgConfig`] and
/// [`crate::DqnConfig`] flatten them in (`#[serde(flatten)]`), so a JSON file
/// writes them beside the learner's own settings, under Stable-Baselines3's
/// names where the meaning is the same. Each learner has its own defaults
/// (`DdpgConfig::default()`, `DqnConfig::default()`); a field's doc says both.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffPolicyConfig {
    /// Discount factor per step (DQN's high level: per decision, one option
    /// execution). Range [0, 1]. Default 0.99 for both.
    pub gamma: f32,
    /// Target update rate τ: each target network moves this fraction of the way
    /// to its online network (1 copies it). DDPG updates its targets after every
    /// actor step, DQN every `target_update_interval` environment steps. Range
    /// (0, 1]. Default 0.005 for both.
    pub tau: f32,
    /// Minibatch size \[transitions\]. Default 64 for both.
    pub batch_size: usize,
    /// Replay buffer capacity \[transitions\]. Default 100,000 for DDPG, 50,000
    /// for DQN.
    pub buffer_size: usize,
    /// Environment steps before learning starts; meanwhile DDPG acts uniformly
    /// at random, DQN ε-greedily. Default 1,000 for both.
    pub learning_starts: usize,
    /// Gradient steps each time the learner learns: every environment step for
    /// DDPG, every `train_freq` steps for DQN. At least 1. Default 1 for both.
    pub gradient_steps: usize,
    /// Every learning rate falls linearly, from its optimiser's `lr` at
    /// `learning_starts` to this fraction of it at the run's last step; `null`
    /// keeps them constant. A fraction, not an end rate, so that it means the
    /// same for DDPG's two optimisers and DQN's one (Stable-Baselines3 takes a
    /// schedule function instead, so there is no name to share). Range [0, 1].
    /// Default none for DDPG, 0 for DQN (docs/learners.md, "Convergence").
    pub lr_end_fraction: Option<f32>,
}

impl OffPolicyConfig {
    /// Check ranges; the error names the field under `prefix` (`ddpg`, `dqn`).
    pub fn validate(&self, prefix: &str) -> Result<(), TrainError> {
        let bad = |f: &str, why: &str| Err(TrainError::Config(format!("{prefix}.{f}: {why}")));
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad("gamma", "must be in [0, 1]");
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return bad("tau", "must be in (0, 1]");
        }
        if self.batch_size == 0 {
            return bad("batch_size", "must be positive");
        }
        if self.buffer_size == 0 {
            return bad("buffer_size", "must be positive");
        }
        if self
            .lr_end_fraction
            .is_some_and(|f| !(0.0..=1.0).contains(&f))
        {
            return bad("lr_end_fraction", "must be in [0, 1]");
        }
        Ok(())
    }

    /// The learning rate at environment step `step` of a run planned for `total`
    /// steps, for an optimiser whose rate is `lr` ([`OffPolicyConfig::lr_end_fraction`]).
    pub(crate) fn lr_at(&self, lr: f32, step: usize, total: usize) -> f32 {
        let end = self.lr_end_fraction.map(|f| f * lr);
        linear_schedule(lr, end, step, (self.learning_starts, total))
    }
}

/// How long to train and where to checkpoint (not hyperparameters of the algorithm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSettings {
    /// Environment steps to train for.
    pub total_steps: usize,
    /// Seed of the run (initial weights and the run's RNG).
    pub seed: u64,
    /// Directory of the checkpoint (see [`crate::checkpoint`]); `None` for no checkpoints.
    pub checkpoint_dir: Option<PathBuf>,
    /// Take a checkpoint at the first episode end at least this many steps after the
    /// previous one, and at the end of the run. Default 10,000.
    pub checkpoint_every: usize,
    /// Stop right after the first checkpoint at or after this step, as if the
    /// process were killed there (to test resumption). Default `None`.
    pub halt_after_checkpoint_at: Option<usize>,
    /// The run's planned length, over which learning-rate schedules are laid;
    /// `None`: `total_steps`. A run trained in stages (each stage resuming the
    /// previous one with a larger `total_steps`) gives its final total here, so the
    /// schedules do not depend on the stages. Default `None`.
    pub schedule_steps: Option<usize>,
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            total_steps: 10_000,
            seed: 0,
            checkpoint_dir: None,
            checkpoint_every: 10_000,
            halt_after_checkpoint_at: None,
            schedule_steps: None,
        }
    }
}

/// The loop's own state, saved in every checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopState {
    /// Environment steps done.
    pub step: usize,
    /// Episodes finished.
    pub episode: usize,
    /// Step of the last checkpoint.
    pub last_checkpoint: usize,
    /// The run's RNG.
    pub rng: ChaCha8Rng,
    /// The Lagrange multiplier of a run under a cost limit ([`crate::lagrangian`]);
    /// `None` without one (and not written then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f32>,
    /// Metric history (not in the checkpoint's state: it is appended to the
    /// history file beside it, see [`crate::checkpoint::append_history`]).
    #[serde(skip)]
    pub metrics: Metrics,
    /// Episode records already in the history file.
    #[serde(skip)]
    pub(crate) history_saved: usize,
}

impl LoopState {
    /// The state of a fresh run: nothing done, the RNG seeded with `seed` (the
    /// agent's initialisation draws from it first).
    pub fn new(seed: u64) -> LoopState {
        LoopState {
            step: 0,
            episode: 0,
            last_checkpoint: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            lambda: None,
            metrics: Metrics::default(),
            history_saved: 0,
        }
    }

    /// Reads the metric history of the checkpoint `dir` back (the first
    /// `self.episode` records) after the rest of the state was restored.
    pub(crate) fn restore_history(&mut self, dir: &Path) -> Result<(), TrainError> {
        self.metrics.episodes = checkpoint::read_history(dir, self.episode)?;
        self.history_saved = self.episode;
        Ok(())
    }
}

/// Losses of one learning step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Losses {
    /// Critic / TD loss.
    pub value: f32,
    /// Actor loss, if the algorithm has an actor.
    pub policy: Option<f32>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// All `total_steps` done.
    Completed,
    /// Stopped by [`TrainSettings::halt_after_checkpoint_at`].
    Halted,
}

/// What an algorithm provides to the loop.
pub(crate) trait OffPolicy {
    /// The environment interface it trains on.
    type Env: ?Sized;
    /// Observation length.
    fn obs_dim(&self) -> usize;
    /// Start an episode: reset the environment (and the exploration state).
    fn begin_episode(
        &mut self,
        env: &mut Self::Env,
        seed: u64,
        obs: &mut [f32],
    ) -> Result<(), TrainError>;
    /// The constraint the agent trains under, if any.
    fn lagrangian(&self) -> Option<&Lagrangian>;
    /// Act with exploration at environment step `step`, step the environment and
    /// store the transition, its reward penalised by `lambda` times its cost
    /// ([`crate::lagrangian::penalised`]).
    fn explore(
        &mut self,
        env: &mut Self::Env,
        step: usize,
        obs: &[f32],
        next_obs: &mut [f32],
        rng: &mut ChaCha8Rng,
        lambda: f32,
    ) -> Result<EnvStep, TrainError>;
    /// Learn after `step` of the run's `total` environment steps, if due; the
    /// losses if it learned.
    fn learn(
        &mut self,
        step: usize,
        total: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<Losses>, TrainError>;
    /// The run stopped in the middle of an episode: mark the newest stored
    /// transition as the last of its episode.
    fn cut_episode(&mut self);
    /// Weights, optimiser state and replay buffer, with `state` embedded.
    fn checkpoint(&self, state: &LoopState) -> Result<Checkpoint, TrainError>;
}

fn check_finite(what: &'static str, value: f32, step: usize) -> Result<(), TrainError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TrainError::NonFinite { what, value, step })
    }
}

/// A learning rate falling linearly from `start` at step `from` to `end` at step
/// `to` (constant outside; `end = None` keeps `start`).
pub(crate) fn linear_schedule(
    start: f32,
    end: Option<f32>,
    step: usize,
    (from, to): (usize, usize),
) -> f32 {
    match end {
        None => start,
        Some(end) if to > from => {
            let f = (step.saturating_sub(from) as f32 / (to - from) as f32).min(1.0);
            start + f * (end - start)
        }
        Some(end) => end,
    }
}

/// Run the loop until `opts.total_steps` (or a halt).
pub(crate) fn run<A: OffPolicy>(
    agent: &mut A,
    env: &mut A::Env,
    state: &mut LoopState,
    opts: &TrainSettings,
    progress: &dyn Progress,
) -> Result<RunEnd, TrainError> {
    let mut obs = vec![0.0f32; agent.obs_dim()];
    let mut next_obs = obs.clone();
    let lagrangian = agent.lagrangian().copied();
    if state.lambda.is_none() {
        // a fresh run (a resumed one restored its λ)
        state.lambda = lagrangian.map(|l| l.lambda_init);
    }
    while state.step < opts.total_steps {
        let seed: u64 = state.rng.random();
        agent.begin_episode(env, seed, &mut obs)?;
        let (mut ret, mut length, mut success) = (0.0f32, 0usize, None);
        let mut cost = 0.0f32;
        let lambda = state.lambda.unwrap_or(0.0);
        let (mut value_sum, mut policy_sum, mut updates, mut policy_updates) =
            (0.0f64, 0.0f64, 0usize, 0usize);
        let finished = loop {
            let s = agent.explore(env, state.step, &obs, &mut next_obs, &mut state.rng, lambda)?;
            state.step += 1;
            ret += s.reward;
            cost += s.cost;
            length += 1;
            let schedule = opts.schedule_steps.unwrap_or(opts.total_steps);
            if let Some(l) = agent.learn(state.step, schedule, &mut state.rng)? {
                check_finite("value loss", l.value, state.step)?;
                value_sum += l.value as f64;
                updates += 1;
                if let Some(p) = l.policy {
                    check_finite("policy loss", p, state.step)?;
                    policy_sum += p as f64;
                    policy_updates += 1;
                }
            }
            progress.event(Event::Advanced {
                work: "",
                unit: Unit::Steps,
                done: state.step as u64,
                total: opts.total_steps as u64,
            });
            std::mem::swap(&mut obs, &mut next_obs);
            if s.done() {
                success = s.success;
                break true;
            }
            if state.step >= opts.total_steps {
                // a run extended later starts a new episode: n-step windows must
                // not run on into it
                agent.cut_episode();
                break false;
            }
        };
        if finished {
            if let (Some(l), Some(lambda)) = (&lagrangian, state.lambda) {
                check_finite("episode cost", cost, state.step)?;
                state.lambda = Some(l.update(lambda, cost));
            }
            let record = TrainingEpisode {
                step: state.step,
                episode: state.episode,
                ret,
                length,
                success,
                success_rate: state.metrics.success_rate_with(success),
                value_loss: (updates > 0).then(|| (value_sum / updates as f64) as f32),
                policy_loss: (policy_updates > 0)
                    .then(|| (policy_sum / policy_updates as f64) as f32),
                cost: lagrangian.is_some().then_some(cost),
                lambda: lagrangian.and(state.lambda),
            };
            progress.event(Event::Episode(&record));
            state.metrics.episodes.push(record);
            state.episode += 1;
        }
        let due = state.step >= state.last_checkpoint + opts.checkpoint_every
            || state.step >= opts.total_steps;
        if let (Some(dir), true) = (&opts.checkpoint_dir, due) {
            state.last_checkpoint = state.step;
            let fresh = state.history_saved == 0;
            checkpoint::append_history(dir, &state.metrics.episodes[state.history_saved..], fresh)?;
            state.history_saved = state.metrics.episodes.len();
            checkpoint::save(dir, &agent.checkpoint(state)?)?;
            progress.event(Event::Checkpoint {
                step: state.step as u64,
            });
            if opts
                .halt_after_checkpoint_at
                .is_some_and(|h| state.step >= h)
                && state.step < opts.total_steps
            {
                return Ok(RunEnd::Halted);
            }
        }
    }
    Ok(RunEnd::Completed)
}

/// A finished (or halted) training run.
#[derive(Debug)]
pub struct Trained<A> {
    /// The trained agent (act with it, or evaluate it).
    pub agent: A,
    /// Metric history.
    pub metrics: Metrics,
    /// Environment steps done.
    pub steps: usize,
    /// How the run ended.
    pub end: RunEnd,
}
