//! Pendulum-v1 with Gymnasium's dynamics, reward and time limit.
//!
//! State (θ, θ̇) with θ = 0 upright. Observation `[cos θ, sin θ, θ̇]`, action a torque
//! in `[-2, 2]`. Reward `-(norm(θ)² + 0.1 θ̇² + 0.001 u²)` with θ normalised to
//! `[-π, π)`; never terminates, truncated after 200 steps. The start state is uniform
//! in θ ∈ [-π, π], θ̇ ∈ [-1, 1] from the reset seed. Arithmetic in f64 like NumPy.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::{check_obs, ContinuousEnv, EnvError, EnvStep};

/// Largest angular speed [rad/s].
pub const MAX_SPEED: f64 = 8.0;
/// Largest torque [N m].
pub const MAX_TORQUE: f64 = 2.0;
/// Time step \[s\].
pub const DT: f64 = 0.05;
/// Gravity [m/s²].
pub const G: f64 = 10.0;
/// Mass \[kg\].
pub const MASS: f64 = 1.0;
/// Length \[m\].
pub const LENGTH: f64 = 1.0;
/// Steps before truncation (Gymnasium's TimeLimit).
pub const MAX_EPISODE_STEPS: usize = 200;
/// Bound of the uniform initial angle \[rad\].
pub const INIT_THETA: f64 = std::f64::consts::PI;
/// Bound of the uniform initial angular speed [rad/s].
pub const INIT_THETA_DOT: f64 = 1.0;

/// The Pendulum-v1 swing-up task.
#[derive(Debug, Clone, Default)]
pub struct Pendulum {
    /// Angle \[rad\], 0 is upright.
    pub theta: f64,
    /// Angular speed [rad/s].
    pub theta_dot: f64,
    /// Steps taken in the current episode.
    pub steps: usize,
}

/// θ wrapped into `[-π, π)` as Python's `((x + π) % 2π) - π`.
pub fn angle_normalize(x: f64) -> f64 {
    use std::f64::consts::PI;
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// A pendulum; call `reset` before stepping.
    pub fn new() -> Self {
        Self::default()
    }

    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.theta.cos() as f32;
        obs[1] = self.theta.sin() as f32;
        obs[2] = self.theta_dot as f32;
    }
}

impl ContinuousEnv for Pendulum {
    fn obs_dim(&self) -> usize {
        3
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-MAX_TORQUE as f32], vec![MAX_TORQUE as f32])
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        check_obs(obs, 3)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.theta = rng.random_range(-INIT_THETA..=INIT_THETA);
        self.theta_dot = rng.random_range(-INIT_THETA_DOT..=INIT_THETA_DOT);
        self.steps = 0;
        self.write_obs(obs);
        Ok(())
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<EnvStep, EnvError> {
        check_obs(obs, 3)?;
        if action.len() != 1 {
            return Err(EnvError::ActionLength {
                expected: 1,
                got: action.len(),
            });
        }
        if !action[0].is_finite() {
            return Err(EnvError::NonFiniteAction {
                index: 0,
                value: action[0],
            });
        }
        if self.steps >= MAX_EPISODE_STEPS {
            return Err(EnvError::EpisodeOver);
        }
        let u = (action[0] as f64).clamp(-MAX_TORQUE, MAX_TORQUE);
        let th = self.theta;
        let cost = angle_normalize(th).powi(2) + 0.1 * self.theta_dot.powi(2) + 0.001 * u * u;
        let acc = 3.0 * G / (2.0 * LENGTH) * th.sin() + 3.0 / (MASS * LENGTH * LENGTH) * u;
        let new_dot = (self.theta_dot + acc * DT).clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_dot * DT;
        self.theta_dot = new_dot;
        self.steps += 1;
        self.write_obs(obs);
        Ok(EnvStep {
            reward: -cost as f32,
            terminated: false,
            truncated: self.steps >= MAX_EPISODE_STEPS,
            success: None,
            cost: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_hand_computation() {
        let mut p = Pendulum {
            theta: 1.0,
            theta_dot: 0.5,
            steps: 0,
        };
        let mut obs = [0.0; 3];
        let s = p.step(&[1.5], &mut obs).unwrap();
        // cost = 1 + 0.1*0.25 + 0.001*2.25 = 1.02725
        assert!((s.reward as f64 + 1.02725).abs() < 1e-6);
        // θ̇' = 0.5 + (15 sin 1 + 3*1.5)*0.05
        let dot = 0.5 + (15.0 * 1f64.sin() + 4.5) * 0.05;
        assert!((p.theta_dot - dot).abs() < 1e-12);
        assert!((p.theta - (1.0 + dot * 0.05)).abs() < 1e-12);
        assert!((obs[0] as f64 - p.theta.cos()).abs() < 1e-6);
        assert!(!s.terminated && !s.truncated);
    }

    #[test]
    fn torque_and_speed_are_clipped_and_angle_normalised() {
        let mut p = Pendulum {
            theta: 3.0 * std::f64::consts::PI,
            theta_dot: 7.9,
            steps: 0,
        };
        let mut obs = [0.0; 3];
        let s = p.step(&[100.0], &mut obs).unwrap();
        // angle_normalize(3π) = -π; cost uses u = 2
        let expected = std::f64::consts::PI.powi(2) + 0.1 * 7.9f64.powi(2) + 0.004;
        assert!((s.reward as f64 + expected).abs() < 1e-4);
        assert_eq!(p.theta_dot, MAX_SPEED);
    }

    #[test]
    fn truncates_after_200_steps_and_rejects_nan() {
        let mut p = Pendulum::new();
        let mut obs = [0.0; 3];
        p.reset(7, &mut obs).unwrap();
        assert!(p.theta.abs() <= INIT_THETA && p.theta_dot.abs() <= INIT_THETA_DOT);
        assert!(matches!(
            p.step(&[f32::NAN], &mut obs),
            Err(EnvError::NonFiniteAction { .. })
        ));
        for i in 0..MAX_EPISODE_STEPS {
            let s = p.step(&[0.0], &mut obs).unwrap();
            assert_eq!(s.truncated, i + 1 == MAX_EPISODE_STEPS);
        }
        assert!(matches!(
            p.step(&[0.0], &mut obs),
            Err(EnvError::EpisodeOver)
        ));
    }
}
