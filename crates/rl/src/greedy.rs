//! Greedy evaluation of a trained agent: its deterministic policy (no noise, the
//! greedy action), for the sanity tasks. Driving evaluations are in
//! `wisemove_experiments::evaluate`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::ddpg::Ddpg;
use crate::dqn::Dqn;
use crate::env::{ContinuousEnv, DiscreteEnv, EnvError, EnvStep};
use crate::error::TrainError;

/// Returns of evaluation episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalSummary {
    /// Mean episode return.
    pub mean_return: f32,
    /// Standard deviation of the episode return.
    pub std_return: f32,
    /// Fraction of successful episodes, where the task defines success.
    pub success_rate: Option<f32>,
    /// Each episode's return.
    pub returns: Vec<f32>,
}

fn summarise(returns: Vec<f32>, successes: Vec<bool>) -> EvalSummary {
    let n = returns.len().max(1) as f32;
    let mean = returns.iter().sum::<f32>() / n;
    let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f32>() / n;
    let success_rate = (!successes.is_empty())
        .then(|| successes.iter().filter(|s| **s).count() as f32 / successes.len() as f32);
    EvalSummary {
        mean_return: mean,
        std_return: var.sqrt(),
        success_rate,
        returns,
    }
}

/// Guard against environments that never end an episode.
const MAX_EVAL_EPISODE_STEPS: usize = 1_000_000;

/// Run `episodes` episodes of μ(s); reset seeds come from `seed`.
pub fn evaluate_ddpg<E: ContinuousEnv + ?Sized>(
    agent: &Ddpg,
    env: &mut E,
    episodes: usize,
    seed: u64,
) -> Result<EvalSummary, TrainError> {
    let obs_dim = env.obs_dim();
    run_episodes(
        env,
        obs_dim,
        episodes,
        seed,
        |env, s, obs| env.reset(s, obs),
        |env, step, obs| {
            let a = agent.act(obs)?;
            env.step(&a, obs)
                .map_err(|source| TrainError::Env { step, source })
        },
    )
}

/// Run `episodes` episodes of the greedy masked policy; reset seeds come from `seed`.
pub fn evaluate_dqn<E: DiscreteEnv + ?Sized>(
    agent: &Dqn,
    env: &mut E,
    episodes: usize,
    seed: u64,
) -> Result<EvalSummary, TrainError> {
    let obs_dim = env.obs_dim();
    run_episodes(
        env,
        obs_dim,
        episodes,
        seed,
        |env, s, obs| env.reset(s, obs),
        |env, step, obs| {
            let a = agent
                .act(obs, env.action_mask())?
                .ok_or(TrainError::NoValidAction { step })?;
            env.step(a, obs)
                .map_err(|source| TrainError::Env { step, source })
        },
    )
}

/// The episode loop both evaluations share: `reset` with a seed drawn from `seed`,
/// then `act_and_step` until the episode ends, summing the rewards.
fn run_episodes<E: ?Sized>(
    env: &mut E,
    obs_dim: usize,
    episodes: usize,
    seed: u64,
    reset: impl Fn(&mut E, u64, &mut [f32]) -> Result<(), EnvError>,
    mut act_and_step: impl FnMut(&mut E, usize, &mut [f32]) -> Result<EnvStep, TrainError>,
) -> Result<EvalSummary, TrainError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = vec![0.0; obs_dim];
    let (mut returns, mut successes) = (Vec::new(), Vec::new());
    for _ in 0..episodes {
        reset(env, rng.random(), &mut obs).map_err(|source| TrainError::Env { step: 0, source })?;
        let mut ret = 0.0;
        for step in 0..MAX_EVAL_EPISODE_STEPS {
            let s = act_and_step(env, step, &mut obs)?;
            ret += s.reward;
            if s.done() {
                successes.extend(s.success);
                break;
            }
        }
        returns.push(ret);
    }
    Ok(summarise(returns, successes))
}
