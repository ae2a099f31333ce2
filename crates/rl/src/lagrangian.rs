//! A constraint on the episode cost, kept by a Lagrange multiplier (the
//! Lagrangian method of constrained RL, as PPO-, SAC- and DDPG-Lagrangian in
//! OmniSafe and SafePO).
//!
//! The learner maximises `reward − λ·cost` per step, the environments' cost
//! ([`crate::EnvStep::cost`]); the stored transition carries the penalised reward
//! with the λ of the moment it was collected. After each finished episode λ takes
//! one step of projected dual ascent on that episode's cost `J_c`:
//! `λ ← max(0, λ + lambda_lr · (J_c − cost_limit))`, so λ grows while episodes
//! cost more than the limit and shrinks back (never below 0) once they cost less.
//! λ is part of the training loop's state: checkpointed, resumed exactly, and in
//! every episode record.

use serde::{Deserialize, Serialize};

use crate::error::TrainError;

/// The constraint: the limit on the expected episode cost and the multiplier's
/// update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lagrangian {
    /// The limit on the episode cost (the sum of the steps' costs), finite, ≥ 0.
    /// Default 0.
    pub cost_limit: f32,
    /// λ's step size per episode (dual ascent), finite, > 0. Default 0.05.
    pub lambda_lr: f32,
    /// λ at the start of a run, finite, ≥ 0. Default 0.
    pub lambda_init: f32,
}

impl Default for Lagrangian {
    fn default() -> Self {
        Lagrangian {
            cost_limit: 0.0,
            lambda_lr: 0.05,
            lambda_init: 0.0,
        }
    }
}

impl Lagrangian {
    /// The constraint with limit `cost_limit` and the default update.
    pub fn with_limit(cost_limit: f32) -> Lagrangian {
        Lagrangian {
            cost_limit,
            ..Lagrangian::default()
        }
    }

    /// Checks the ranges; the error names the field as `{learner}.lagrangian.FIELD`.
    pub fn validate(&self, learner: &str) -> Result<(), TrainError> {
        let bad = |f: &str, v: f32, why: &str| {
            Err(TrainError::Config(format!(
                "{learner}.lagrangian.{f} = {v}: {why}"
            )))
        };
        if !(self.cost_limit.is_finite() && self.cost_limit >= 0.0) {
            return bad(
                "cost_limit",
                self.cost_limit,
                "must be a non-negative finite number",
            );
        }
        if !(self.lambda_lr.is_finite() && self.lambda_lr > 0.0) {
            return bad(
                "lambda_lr",
                self.lambda_lr,
                "must be a positive finite number",
            );
        }
        if !(self.lambda_init.is_finite() && self.lambda_init >= 0.0) {
            return bad(
                "lambda_init",
                self.lambda_init,
                "must be a non-negative finite number",
            );
        }
        Ok(())
    }

    /// λ after an episode that cost `episode_cost`, from `lambda`.
    pub fn update(&self, lambda: f32, episode_cost: f32) -> f32 {
        (lambda + self.lambda_lr * (episode_cost - self.cost_limit)).max(0.0)
    }
}

/// The reward a learner under multiplier `lambda` stores for a step of `reward`
/// and `cost` (exactly `reward` when `lambda` is 0, so a run without a
/// constraint learns from the environment's rewards bit for bit).
#[inline]
pub fn penalised(reward: f32, cost: f32, lambda: f32) -> f32 {
    if lambda == 0.0 {
        reward
    } else {
        reward - lambda * cost
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_ascent_grows_over_the_limit_and_stops_at_zero() {
        let l = Lagrangian {
            cost_limit: 2.0,
            lambda_lr: 0.5,
            lambda_init: 0.0,
        };
        assert_eq!(l.update(0.0, 4.0), 1.0);
        assert_eq!(l.update(1.0, 0.0), 0.0);
        assert_eq!(l.update(0.2, 1.0), 0.0);
        assert_eq!(penalised(-1.0, 3.0, 0.0), -1.0);
        assert_eq!(penalised(-1.0, 3.0, 0.5), -2.5);
        assert!(l.validate("ddpg").is_ok());
        let e = Lagrangian {
            cost_limit: -1.0,
            ..l
        }
        .validate("ddpg")
        .unwrap_err();
        assert!(e.to_string().contains("ddpg.lagrangian.cost_limit"), "{e}");
        let e = Lagrangian {
            lambda_lr: f32::NAN,
            ..l
        }
        .validate("dqn")
        .unwrap_err();
        assert!(e.to_string().contains("dqn.lagrangian.lambda_lr"), "{e}");
    }
}
