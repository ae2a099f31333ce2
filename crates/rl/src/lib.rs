//! # wisemove-rl
//!
//! Reinforcement learning on the CPU, knowing nothing of driving: the learners
//! train on any environment behind [`ContinuousEnv`] or [`DiscreteEnv`].
//!
//! - [`env`](mod@env): the environment traits the learners train on ([`ContinuousEnv`],
//!   [`DiscreteEnv`] with an action [`Mask`], `wisemove_policy`'s one set of
//!   allowed choices).
//! - [`nn`]: MLP with seeded init and hand-written batched forward/backward passes on
//!   `f32` slices (candle autograd is their reference in the tests only), Adam with
//!   checkpointable moments, soft target updates, and the copy of a network for
//!   inference (`wisemove_policy::DenseMlp`, the network of a policy file);
//!   [`replay`]: the replay buffer; [`noise`]: exploration noise.
//! - [`ddpg`], [`dqn`]: the algorithms, each optionally under a cost limit
//!   ([`lagrangian`]); [`offpolicy`]: their shared training loop,
//!   [`TrainSettings`], and the settings both learners have, [`OffPolicyConfig`].
//! - [`progress`]: the one observer of long work, [`Progress`], told of every
//!   [`Event`] by the training loop here and by the evaluations, comparisons and
//!   protocols of `wisemove_experiments`.
//! - [`bounds`]: hyperparameter ranges and sizes bounded by the machine's memory;
//!   [`renamed`]: the one reader of both learners' settings, which reads their
//!   former names (Stable-Baselines3's vocabulary now) and reports them to the caller.
//! - [`checkpoint`]: atomic checkpoints and resumption; [`metrics`]: a run's
//!   training episodes ([`metrics::TrainingEpisode`]) as CSV and JSON;
//!   [`greedy`]: a trained agent's greedy (noise-free) evaluation.
//! - [`sanity`]: Pendulum-v1 and CartPole-v1 with Gymnasium's dynamics.

pub mod bounds;
pub mod checkpoint;
pub mod ddpg;
pub mod dqn;
pub mod env;
pub mod error;
pub mod greedy;
pub mod lagrangian;
pub mod metrics;
pub mod nn;
pub mod noise;
pub mod offpolicy;
pub mod progress;
pub mod renamed;
pub mod replay;
pub mod sanity;
pub mod speed;

pub use ddpg::{train_ddpg, Ddpg, DdpgConfig};
pub use dqn::{train_dqn, Dqn, DqnConfig};
pub use env::{ContinuousEnv, DiscreteEnv, EnvError, EnvStep, Mask};
pub use error::TrainError;
pub use lagrangian::Lagrangian;
pub use offpolicy::{OffPolicyConfig, RunEnd, TrainSettings, Trained};
pub use progress::{Event, NoProgress, Progress, Unit};
