//! # wisemove-planning
//!
//! Planning over options: Monte Carlo tree search ([`Mcts`]) from the current
//! state, whose edges run an option's low-level policy on a re-seeded copy of the
//! world, with the hierarchy's high-level policy as prior and leaf value. It needs
//! the options and the world, and no learner: learned policies reach it through the
//! hierarchy's policy traits.
//!
//! - [`mcts`]: the search (its parameters, [`MctsParams`], are a hierarchy file's
//!   planner), [`check_params`] and
//!   [`mcts::decider_for`], the high-level decider of a hierarchy file's planner.

pub mod mcts;

pub use mcts::{check_params, Mcts, MctsError};
pub use wisemove_options::MctsParams;
