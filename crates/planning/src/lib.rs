//! # wisemove-planning
//!
//! Planning over options: Monte Carlo tree search ([`Mcts`]) from the current
//! state, whose edges run an option's low-level policy on a re-seeded copy of the
//! world, with the hierarchy's high-level policy as prior and leaf value; and the
//! runtime shield ([`OptionShield`]), which simulates each candidate option on
//! re-seeded copies and vetoes those that break a traffic rule or collide. It
//! needs the options and the world, and no learner: learned policies reach it
//! through the hierarchy's policy traits.
//!
//! - [`mcts`]: the search (its parameters, [`MctsParams`], are a hierarchy file's
//!   planner) and [`check_params`];
//! - [`shield`]: the option shield (its parameters are a hierarchy file's
//!   `shield`) and [`check_shield`];
//! - [`planner`]: [`Planner`], the decider of a hierarchy file's planner and
//!   shield;
//! - [`prediction`]: [`Predictor`], the world copies of the planners' prediction
//!   model (`oracle`, `believed`, `constant_velocity`).

pub mod mcts;
pub mod planner;
pub mod prediction;
pub mod shield;

pub use mcts::{check_params, Mcts, MctsError};
pub use planner::{PlanError, Planner};
pub use prediction::Predictor;
pub use shield::{check_shield, OptionShield, ShieldCheck, ShieldError};
pub use wisemove_options::MctsParams;
