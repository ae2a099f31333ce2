//! Exploration noise for DDPG, in the normalised action space [-1, 1].

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Which noise is added to the deterministic action while training.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum NoiseConfig {
    /// Independent N(0, σ²) per component and step.
    Gaussian {
        /// Standard deviation, in units of the half action range.
        sigma: f32,
    },
    /// Ornstein-Uhlenbeck: `x ← x + θ(-x)dt + σ√dt N(0,1)`, reset to 0 each episode.
    OrnsteinUhlenbeck {
        /// Volatility, in units of the half action range.
        sigma: f32,
        /// Mean reversion rate [1/s].
        theta: f32,
        /// Time step \[s\].
        dt: f32,
    },
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig::Gaussian { sigma: 0.1 }
    }
}

/// One standard normal draw (`rand_distr`'s ziggurat).
pub fn standard_normal(rng: &mut impl Rng) -> f32 {
    rng.sample(rand_distr::StandardNormal)
}

/// The noise process with its state (OU only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// Its configuration.
    pub config: NoiseConfig,
    /// OU state per component (zeros for Gaussian).
    pub state: Vec<f32>,
}

impl Noise {
    /// A process for `dim` components.
    pub fn new(config: NoiseConfig, dim: usize) -> Self {
        Self {
            config,
            state: vec![0.0; dim],
        }
    }
    /// Start of an episode.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|x| *x = 0.0);
    }
    /// Add one noise draw to `action` in place.
    pub fn add(&mut self, action: &mut [f32], rng: &mut impl Rng) {
        match self.config {
            NoiseConfig::Gaussian { sigma } => action
                .iter_mut()
                .for_each(|a| *a += sigma * standard_normal(rng)),
            NoiseConfig::OrnsteinUhlenbeck { sigma, theta, dt } => {
                for (a, x) in action.iter_mut().zip(self.state.iter_mut()) {
                    *x += -theta * *x * dt + sigma * dt.sqrt() * standard_normal(rng);
                    *a += *x;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn gaussian_has_the_configured_spread_and_ou_is_correlated() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut g = Noise::new(NoiseConfig::Gaussian { sigma: 0.5 }, 1);
        let xs: Vec<f32> = (0..20000)
            .map(|_| {
                let mut a = [0.0];
                g.add(&mut a, &mut rng);
                a[0]
            })
            .collect();
        let mean = xs.iter().sum::<f32>() / xs.len() as f32;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / xs.len() as f32;
        assert!(
            mean.abs() < 0.02 && (var.sqrt() - 0.5).abs() < 0.02,
            "{mean} {var}"
        );

        let mut ou = Noise::new(
            NoiseConfig::OrnsteinUhlenbeck {
                sigma: 0.3,
                theta: 0.15,
                dt: 0.05,
            },
            1,
        );
        let ys: Vec<f32> = (0..5000)
            .map(|_| {
                let mut a = [0.0];
                ou.add(&mut a, &mut rng);
                a[0]
            })
            .collect();
        let lag1 =
            ys.windows(2).map(|w| w[0] * w[1]).sum::<f32>() / ys.iter().map(|y| y * y).sum::<f32>();
        assert!(
            lag1 > 0.9,
            "OU noise should be strongly autocorrelated, got {lag1}"
        );
        ou.reset();
        assert_eq!(ou.state, vec![0.0]);
    }
}
