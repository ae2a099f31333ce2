//! # wisemove-backends
//!
//! Learning and planning: neural networks on candle, replay buffer, DDPG, DQN,
//! Monte Carlo tree search, checkpoints, training and evaluation loops.

pub mod evaluate;
