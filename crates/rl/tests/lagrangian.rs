//! The Lagrangian learners: DDPG on Pendulum with a synthetic cost (the
//! pendulum raised beyond a bound from its rest, i.e. near upright, where the
//! reward is best) keeps its episode cost at or below the limit where the
//! unconstrained learner does not; λ stays finite and a resumed run is exact.

use std::path::Path;

use wisemove_rl::checkpoint;
use wisemove_rl::env::{ContinuousEnv, DiscreteEnv, EnvError, EnvStep, Mask};
use wisemove_rl::sanity::pendulum::angle_normalize;
use wisemove_rl::sanity::{CartPole, Pendulum};
use wisemove_rl::{
    train_ddpg, train_dqn, DdpgConfig, DqnConfig, Lagrangian, NoProgress, OffPolicyConfig, RunEnd,
    TrainSettings,
};

/// The angle from the hanging rest beyond which a step costs 1 [rad]: within
/// π − 2.8 ≈ 0.34 rad of upright.
const BOUND: f64 = 2.8;
/// The limit on the episode cost (of 200 steps).
const LIMIT: f32 = 30.0;

/// Pendulum whose step costs 1 when the pendulum is raised more than [`BOUND`]
/// from its rest.
struct CostlyPendulum(Pendulum);

impl ContinuousEnv for CostlyPendulum {
    fn obs_dim(&self) -> usize {
        self.0.obs_dim()
    }
    fn act_dim(&self) -> usize {
        self.0.act_dim()
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        self.0.action_bounds()
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        self.0.reset(seed, obs)
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<EnvStep, EnvError> {
        let mut s = self.0.step(action, obs)?;
        let from_rest = std::f64::consts::PI - angle_normalize(self.0.theta).abs();
        s.cost = if from_rest > BOUND { 1.0 } else { 0.0 };
        Ok(s)
    }
}

/// CartPole whose step costs 1 while the cart is right of centre.
struct CostlyCartPole(CartPole);

impl DiscreteEnv for CostlyCartPole {
    fn obs_dim(&self) -> usize {
        self.0.obs_dim()
    }
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn action_mask(&self) -> Mask {
        self.0.action_mask()
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        self.0.reset(seed, obs)
    }
    fn step(&mut self, action: usize, obs: &mut [f32]) -> Result<EnvStep, EnvError> {
        let mut s = self.0.step(action, obs)?;
        s.cost = if obs[0] > 0.0 { 1.0 } else { 0.0 };
        Ok(s)
    }
}

fn settings(steps: usize, dir: Option<&Path>, halt: Option<usize>) -> TrainSettings {
    TrainSettings {
        total_steps: steps,
        seed: 5,
        checkpoint_dir: dir.map(Path::to_path_buf),
        checkpoint_every: 1_000,
        halt_after_checkpoint_at: halt,
        schedule_steps: None,
    }
}

fn mean_last_cost(m: &wisemove_rl::metrics::Metrics, n: usize) -> f32 {
    let last = &m.episodes[m.episodes.len() - n..];
    last.iter().map(|e| e.cost.unwrap()).sum::<f32>() / n as f32
}

#[test]
fn ddpg_lagrangian_keeps_the_pendulum_cost_under_its_limit() {
    let lagrangian = Lagrangian {
        cost_limit: LIMIT,
        lambda_lr: 0.002,
        lambda_init: 0.0,
    };
    let constrained = DdpgConfig {
        lagrangian: Some(lagrangian),
        ..DdpgConfig::default()
    };
    let steps = 20_000;
    let run = train_ddpg(
        &mut CostlyPendulum(Pendulum::new()),
        &constrained,
        &settings(steps, None, None),
        false,
        &NoProgress,
    )
    .unwrap();
    let lambdas: Vec<f32> = run
        .metrics
        .episodes
        .iter()
        .map(|e| e.lambda.unwrap())
        .collect();
    assert!(lambdas.iter().all(|l| l.is_finite() && *l >= 0.0));
    let cost = mean_last_cost(&run.metrics, 10);
    // the same learner without the limit, measured on the same cost: it balances
    // upright, where the cost is, so the limit binds
    let free = train_ddpg(
        &mut CostlyPendulum(Pendulum::new()),
        &DdpgConfig {
            lagrangian: Some(Lagrangian {
                lambda_lr: f32::MIN_POSITIVE,
                ..lagrangian
            }),
            ..DdpgConfig::default()
        },
        &settings(steps, None, None),
        false,
        &NoProgress,
    )
    .unwrap();
    let free_cost = mean_last_cost(&free.metrics, 10);
    let ret = |m: &wisemove_rl::metrics::Metrics| {
        m.episodes[m.episodes.len() - 10..]
            .iter()
            .map(|e| e.ret)
            .sum::<f32>()
            / 10.0
    };
    eprintln!(
        "pendulum, limit {LIMIT}: constrained cost {cost:.1} return {:.1} final λ {:.3} (max {:.3}); \
         unconstrained cost {free_cost:.1} return {:.1}",
        ret(&run.metrics),
        lambdas.last().unwrap(),
        lambdas.iter().copied().fold(0.0, f32::max),
        ret(&free.metrics)
    );
    assert!(
        free_cost > 1.5 * LIMIT,
        "the limit does not bind: {free_cost}"
    );
    assert!(
        cost <= 1.25 * LIMIT,
        "mean cost of the last 10 episodes {cost} > 1.25 × {LIMIT}"
    );
}

#[test]
fn lagrangian_runs_resume_exactly_lambda_included() {
    let small = DdpgConfig {
        hidden: vec![16, 16],
        lagrangian: Some(Lagrangian {
            cost_limit: 10.0,
            lambda_lr: 0.01,
            lambda_init: 0.5,
        }),
        off_policy: OffPolicyConfig {
            batch_size: 16,
            learning_starts: 150,
            buffer_size: 700,
            ..DdpgConfig::default().off_policy
        },
        ..Default::default()
    };
    let tmp = tempfile::tempdir().unwrap();
    let (straight, killed) = (tmp.path().join("straight"), tmp.path().join("killed"));
    let env = || CostlyPendulum(Pendulum::new());
    let a = train_ddpg(
        &mut env(),
        &small,
        &settings(2_400, Some(&straight), None),
        false,
        &NoProgress,
    )
    .unwrap();
    let half = train_ddpg(
        &mut env(),
        &small,
        &settings(2_400, Some(&killed), Some(1_000)),
        false,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(half.end, RunEnd::Halted);
    let b = train_ddpg(
        &mut env(),
        &small,
        &settings(2_400, Some(&killed), None),
        true,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(a.metrics, b.metrics);
    let (ca, cb) = (
        checkpoint::load(&straight).unwrap(),
        checkpoint::load(&killed).unwrap(),
    );
    assert_eq!(ca.state, cb.state);
    assert!(
        ca.state.to_string().contains("lambda"),
        "λ is in the checkpoint"
    );
    let lambdas: Vec<f32> = a
        .metrics
        .episodes
        .iter()
        .map(|e| e.lambda.unwrap())
        .collect();
    // the start's 0.5 moved by dual ascent, never below 0
    assert!(lambdas.iter().all(|l| l.is_finite() && *l >= 0.0));
    assert_ne!(lambdas[0], 0.5);

    // DQN too, on CartPole with its own cost
    let dqn = DqnConfig {
        hidden: vec![16],
        exploration_decay_steps: 500,
        lagrangian: Some(Lagrangian::with_limit(5.0)),
        off_policy: OffPolicyConfig {
            batch_size: 16,
            learning_starts: 100,
            buffer_size: 500,
            ..DqnConfig::default().off_policy
        },
        ..Default::default()
    };
    let (s2, k2) = (tmp.path().join("s2"), tmp.path().join("k2"));
    let cp = || CostlyCartPole(CartPole::new());
    let a = train_dqn(
        &mut cp(),
        &dqn,
        &settings(2_400, Some(&s2), None),
        false,
        &NoProgress,
    )
    .unwrap();
    train_dqn(
        &mut cp(),
        &dqn,
        &settings(2_400, Some(&k2), Some(1_000)),
        false,
        &NoProgress,
    )
    .unwrap();
    let b = train_dqn(
        &mut cp(),
        &dqn,
        &settings(2_400, Some(&k2), None),
        true,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(a.metrics, b.metrics);
    assert!(a.metrics.episodes.iter().any(|e| e.lambda.unwrap() > 0.0));
    assert_eq!(
        checkpoint::load(&s2).unwrap().state,
        checkpoint::load(&k2).unwrap().state
    );
}

#[test]
fn without_a_limit_the_records_carry_no_cost() {
    let run = train_ddpg(
        &mut CostlyPendulum(Pendulum::new()),
        &DdpgConfig {
            hidden: vec![8],
            off_policy: OffPolicyConfig {
                learning_starts: 100,
                ..DdpgConfig::default().off_policy
            },
            ..Default::default()
        },
        &settings(600, None, None),
        false,
        &NoProgress,
    )
    .unwrap();
    assert!(run
        .metrics
        .episodes
        .iter()
        .all(|e| e.cost.is_none() && e.lambda.is_none()));
    assert!(!run.metrics.to_csv().contains("lambda"));
}
