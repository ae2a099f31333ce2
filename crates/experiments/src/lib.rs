//! # wisemove-experiments
//!
//! The driving experiments, on top of the learners (`wisemove_rl`), the planner
//! (`wisemove_planning`) and the options: what the command line and the Python
//! package run.
//!
//! - [`mod@bench`]: the driving training-step benchmark's protocol (`wisemove bench
//!   driving`);
//! - [`driving`]: the driving tasks as learner environments (an option for DDPG,
//!   the hierarchy over options for DQN);
//! - [`export`]: trained networks written as policy files;
//! - [`runs`]: the run directories of `train low` and `train high` (`run.json`,
//!   checkpoints, resumption, metrics, the exported policy and its hierarchy file);
//! - [`sanity`]: the run directories of `train sanity` (Pendulum with DDPG,
//!   CartPole with DQN): the same `run.json` and resumption, the evaluation file;
//! - [`evaluate`]: parallel, seed-deterministic evaluation of option hierarchies,
//!   with or without MCTS;
//! - [`compare`]: the planner comparison (`wisemove compare`): a grid of planners,
//!   each with and without the runtime shield, on the same episodes, with safety,
//!   time to the goal and milliseconds per decision;
//! - [`reproduce`]: the paper's Tables 2 and 3 as resumable protocols over those
//!   runs;
//! - [`plot`]: training curves, the Table 2 chart, the ablation chart and the
//!   comparison chart as PNG.

pub mod bench;
pub mod compare;
pub mod driving;
pub mod evaluate;
pub mod export;
pub mod plot;
pub mod reproduce;
pub mod runs;
pub mod sanity;
