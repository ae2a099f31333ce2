//! CartPole-v1 with Gymnasium's constants, Euler integration, reward and limits.
//!
//! Observation `[x, ẋ, θ, θ̇]`, actions 0 (push left) and 1 (push right) with a 10 N
//! force. Reward 1 for every step, including the terminating one. Terminates when
//! |x| > 2.4 m or |θ| > 12°, truncated after 500 steps. The start state is uniform in
//! `[-0.05, 0.05]⁴` from the reset seed. Arithmetic in f64.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::{check_obs, DiscreteEnv, EnvError, EnvStep, Mask};

/// Gravity [m/s²].
pub const GRAVITY: f64 = 9.8;
/// Cart mass \[kg\].
pub const MASS_CART: f64 = 1.0;
/// Pole mass \[kg\].
pub const MASS_POLE: f64 = 0.1;
/// Half the pole length \[m\].
pub const HALF_LENGTH: f64 = 0.5;
/// Push force \[N\].
pub const FORCE_MAG: f64 = 10.0;
/// Time step \[s\].
pub const TAU: f64 = 0.02;
/// Pole angle beyond which the episode terminates \[rad\] (12°).
pub const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
/// Cart position beyond which the episode terminates \[m\].
pub const X_THRESHOLD: f64 = 2.4;
/// Steps before truncation (Gymnasium's TimeLimit).
pub const MAX_EPISODE_STEPS: usize = 500;
/// Bound of the uniform initial state components.
pub const INIT_BOUND: f64 = 0.05;

/// The CartPole-v1 balancing task.
#[derive(Debug, Clone, Default)]
pub struct CartPole {
    /// State `[x, ẋ, θ, θ̇]`.
    pub state: [f64; 4],
    /// Steps taken in the current episode.
    pub steps: usize,
    /// The episode has ended (terminated or truncated).
    pub done: bool,
}

impl CartPole {
    /// A cart-pole; call `reset` before stepping.
    pub fn new() -> Self {
        Self::default()
    }
    fn write_obs(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(self.state) {
            *o = s as f32;
        }
    }
}

impl DiscreteEnv for CartPole {
    fn obs_dim(&self) -> usize {
        4
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn action_mask(&self) -> Mask {
        Mask::first(2)
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        check_obs(obs, 4)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for s in &mut self.state {
            *s = rng.random_range(-INIT_BOUND..=INIT_BOUND);
        }
        self.steps = 0;
        self.done = false;
        self.write_obs(obs);
        Ok(())
    }
    fn step(&mut self, action: usize, obs: &mut [f32]) -> Result<EnvStep, EnvError> {
        check_obs(obs, 4)?;
        if action >= 2 {
            return Err(EnvError::ActionOutOfRange {
                action,
                num_actions: 2,
            });
        }
        if self.done {
            return Err(EnvError::EpisodeOver);
        }
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if action == 1 { FORCE_MAG } else { -FORCE_MAG };
        let total_mass = MASS_CART + MASS_POLE;
        let polemass_length = MASS_POLE * HALF_LENGTH;
        let (sin, cos) = theta.sin_cos();
        let temp = (force + polemass_length * theta_dot * theta_dot * sin) / total_mass;
        let theta_acc = (GRAVITY * sin - cos * temp)
            / (HALF_LENGTH * (4.0 / 3.0 - MASS_POLE * cos * cos / total_mass));
        let x_acc = temp - polemass_length * theta_acc * cos / total_mass;
        self.state = [
            x + TAU * x_dot,
            x_dot + TAU * x_acc,
            theta + TAU * theta_dot,
            theta_dot + TAU * theta_acc,
        ];
        self.steps += 1;
        let [x, _, theta, _] = self.state;
        let terminated = !(-X_THRESHOLD..=X_THRESHOLD).contains(&x)
            || !(-THETA_THRESHOLD..=THETA_THRESHOLD).contains(&theta);
        let truncated = !terminated && self.steps >= MAX_EPISODE_STEPS;
        self.done = terminated || truncated;
        self.write_obs(obs);
        Ok(EnvStep {
            reward: 1.0,
            terminated,
            truncated,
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
        let mut c = CartPole {
            state: [0.0, 0.0, 0.0, 0.0],
            steps: 0,
            done: false,
        };
        let mut obs = [0.0; 4];
        let s = c.step(1, &mut obs).unwrap();
        // θ = 0: temp = 10/1.1, θ̈ = -temp / (0.5 (4/3 - 0.1/1.1)), ẍ = temp - 0.05 θ̈ / 1.1
        let temp = 10.0 / 1.1;
        let th_acc = -temp / (0.5 * (4.0 / 3.0 - 0.1 / 1.1));
        let x_acc = temp - 0.05 * th_acc / 1.1;
        assert_eq!(c.state[0], 0.0);
        assert!((c.state[1] - 0.02 * x_acc).abs() < 1e-12);
        assert_eq!(c.state[2], 0.0);
        assert!((c.state[3] - 0.02 * th_acc).abs() < 1e-12);
        assert_eq!(s.reward, 1.0);
        assert!(!s.terminated);
    }

    #[test]
    fn terminates_past_the_angle_limit_and_truncates_at_500() {
        let mut c = CartPole {
            state: [0.0, 0.0, THETA_THRESHOLD - 1e-4, 1.0],
            ..Default::default()
        };
        let mut obs = [0.0; 4];
        let s = c.step(0, &mut obs).unwrap();
        assert!(s.terminated && s.reward == 1.0);
        assert!(matches!(c.step(0, &mut obs), Err(EnvError::EpisodeOver)));
        assert!(matches!(
            c.step(2, &mut obs),
            Err(EnvError::ActionOutOfRange { .. })
        ));

        c.reset(3, &mut obs).unwrap();
        assert!(c.state.iter().all(|s| s.abs() <= INIT_BOUND));
        // Pin the physics so the pole never falls, to test truncation alone.
        let mut last = None;
        for _ in 0..MAX_EPISODE_STEPS {
            c.state = [0.0; 4];
            last = Some(c.step(0, &mut obs).unwrap());
        }
        let last = last.unwrap();
        assert!(last.truncated && !last.terminated);
    }
}
