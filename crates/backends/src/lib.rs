//! # wisemove-backends
//!
//! Learning and planning: neural networks (hand-written MLP passes, checked against
//! candle), replay buffer, DDPG, DQN,
//! Monte Carlo tree search, checkpoints, training and evaluation loops.
//!
//! - [`env`](mod@env): the environment traits the learners train on ([`ContinuousEnv`],
//!   [`DiscreteEnv`] with an action mask).
//! - [`nn`]: MLP with seeded init and batched forward/backward passes, Adam with
//!   checkpointable moments, soft target updates; [`replay`]: the replay buffer; [`noise`]: exploration noise.
//! - [`ddpg`], [`dqn`]: the algorithms; [`offpolicy`]: their shared training loop,
//!   [`TrainSettings`] and the [`Progress`] observer.
//! - [`bounds`]: hyperparameter ranges and sizes bounded by the machine's memory.
//! - [`checkpoint`]: atomic checkpoints and resumption; [`metrics`]: CSV, JSON and a
//!   PNG training curve ([`plot`]); [`greedy`]: a trained agent's greedy (noise-free) evaluation.
//! - [`sanity`]: Pendulum-v1 and CartPole-v1 with Gymnasium's dynamics.
//! - [`evaluate`]: parallel, seed-deterministic evaluation of option hierarchies.
//! - [`mcts`]: Monte Carlo tree search over options ([`Mcts`]).
//! - [`driving`]: the driving tasks as learner environments (an option for DDPG,
//!   the hierarchy over options for DQN); [`learned`]: trained networks as
//!   hierarchy policies and [`learned::build_hierarchy`]; [`runs`]: the run
//!   directories of `train low` and `train high`; [`reproduce`]: the paper's
//!   Tables 2 and 3 as resumable protocols over those runs.

pub mod bounds;
pub mod checkpoint;
pub mod ddpg;
pub mod dqn;
pub mod env;
pub mod error;
pub mod evaluate;
pub mod greedy;
pub mod mcts;
pub mod metrics;
pub mod nn;
pub mod noise;
pub mod offpolicy;
pub mod plot;
pub mod replay;
pub mod reproduce;
pub mod runs;
pub mod sanity;

pub use ddpg::{train_ddpg, Ddpg, DdpgConfig};
pub use dqn::{train_dqn, Dqn, DqnConfig};
pub use env::{ActionMask, ContinuousEnv, DiscreteEnv, EnvError, EnvStep};
pub use error::TrainError;
pub use mcts::{Mcts, MctsError, MctsParams};
pub use offpolicy::{NoProgress, Progress, RunEnd, TrainSettings, Trained};
pub mod driving;
pub mod learned;
