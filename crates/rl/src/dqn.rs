//! Double DQN (van Hasselt et al. 2016) over a discrete, masked action set — for the
//! high-level policy over options, where one step is one option execution. Reads in
//! the order the algorithm runs: act ε-greedily among valid actions, store (with the
//! next state's mask), sample, TD target (online argmax among the valid next actions,
//! evaluated by the target network), TD loss, target update. The episode loop,
//! metrics and checkpoints are in [`crate::offpolicy`].
//!
//! Masking: actions outside [`DiscreteEnv::action_mask`] are never chosen, neither
//! when acting nor in the bootstrap target's argmax. A non-terminal next state with
//! no valid action bootstraps 0 (nothing can be done from it).

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use wisemove_policy::Activation;

use crate::checkpoint::{self, Checkpoint};
use crate::env::{DiscreteEnv, EnvStep, Mask, MAX_DISCRETE_ACTIONS};
use crate::error::TrainError;
use crate::lagrangian::{penalised, Lagrangian};
use crate::nn::{Adam, AdamConfig, Mlp, Tape};
use crate::offpolicy::{
    self, LoopState, Losses, OffPolicy, OffPolicyConfig, Progress, TrainSettings, Trained,
};
use crate::replay::{Batch, ReplayBuffer, Transition};

/// DQN hyperparameters. The defaults solve CartPole-v1 within 50,000 steps on 39 of
/// 40 seeds (0–39; every 10 consecutive seeds at least 9). How they were found, each
/// change measured against the previous one: `docs/learners.md`.
///
/// Read by [`crate::renamed::read`]: missing fields take these defaults, former
/// names read as the current ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
// the derived pair is the strict form (every field present); the trait impls
// below wrap it
#[serde(remote = "Self", deny_unknown_fields)]
pub struct DqnConfig {
    /// Hidden layer widths of the Q network. Default `[64, 64]`.
    pub hidden: Vec<usize>,
    /// Optimiser of the Q network (DDPG has two, `actor_adam` and `critic_adam`:
    /// one per network). Default Adam, lr 1.5e-3 (falling to 0:
    /// `lr_end_fraction`), gradient norm clipped to 10.
    ///
    /// Why lr 1.5e-3: it solved the most seeds of CartPole-v1 (50,000 steps,
    /// greedy evaluation over 20 episodes, seeds solved (mean ≥ 475) of 0–9 /
    /// 10–19 (/ 20–29 / 30–39)). With n-step returns (below) and the lr falling
    /// linearly to 0: n = 6, lr 1.5e-3: 10 / 10 / 10 / 9; n = 5, lr 1.5e-3:
    /// 9 / 9 / 10; n = 5, lr 1e-3: 10 / 9 / 8; n = 8, lr 1e-3: 9 / 9 / 10.
    /// One-step DQN with a constant lr 5e-4: 6 / 2.
    pub adam: AdamConfig,
    /// The settings DQN shares with DDPG: `gamma`, `tau`, `batch_size`,
    /// `buffer_size`, `learning_starts`, `gradient_steps`, `lr_end_fraction`
    /// (written beside the others; DQN's defaults in [`OffPolicyConfig`]'s docs).
    ///
    /// `lr_end_fraction` 0, the rate falling linearly to 0: alone (one-step, lr 5e-4 → 0) it did not help: 4 / 2
    /// of seeds 0–9 / 10–19 (6 / 2 constant). With the default n = 6 and lr
    /// 1.5e-3 it keeps the late policy from wandering off a solved one: 10 / 10,
    /// against 9 / 8 at a constant 1.5e-3 (failures at 219, 459 and 419).
    #[serde(flatten)]
    pub off_policy: OffPolicyConfig,
    /// Steps of the bootstrapped return (`n`-step Q-learning, as in Rainbow): the
    /// target is `r₀ + γ r₁ + … + γⁿ⁻¹ rₙ₋₁ + γⁿ Q'(sₙ, ·)`, cut at episode ends. 1
    /// is plain one-step DQN. Default 6.
    ///
    /// Why: the failing one-step seeds' curves showed two patterns, a policy that
    /// reached 500 and collapsed near the end, and (more often) a policy stuck at a
    /// fixed episode length of 80–140 steps: it balances the pole but lets the cart
    /// drift off the track, the same way in every evaluation episode. The only
    /// signal against drifting is the termination 100+ steps later, which one-step
    /// targets carry back one step per target-network lag; faster targets (τ 0.02,
    /// 0.05) diverged instead (1 and 0 of 10). n-step returns carry it n steps per
    /// update: with lr 5e-4 → 0, n = 3 solved 6 and n = 5 6 of seeds 0–9, but every
    /// n = 5 seed reached at least 397 (one-step: 24–500).
    pub n_step: usize,
    /// Learn (`gradient_steps` gradient steps) every this many environment steps
    /// (Stable-Baselines3's `train_freq` in steps; DDPG learns on every step).
    /// Default 1.
    pub train_freq: usize,
    /// Move the target network (by `tau`) every this many environment steps.
    /// Default 1.
    pub target_update_interval: usize,
    /// ε, the probability of a uniformly random valid action, at step 0.
    /// Default 1.0.
    pub exploration_initial_eps: f32,
    /// ε after the decay. Default 0.02.
    pub exploration_final_eps: f32,
    /// Environment steps over which ε falls linearly from
    /// `exploration_initial_eps` to `exploration_final_eps`. A number of steps,
    /// not Stable-Baselines3's `exploration_fraction` (a fraction of the run), so
    /// that a run's schedule does not change with its length. Default 10,000.
    pub exploration_decay_steps: usize,
    /// Double DQN target (online argmax, target value); `false` for the plain max of
    /// the target network. Default true.
    pub double: bool,
    /// Huber (smooth L1, δ = 1) TD loss; `false` for squared error. Default true.
    pub huber: bool,
    /// A limit on the episode cost kept by a Lagrange multiplier
    /// ([`crate::lagrangian`]; `train low|high --cost-limit C`); `null`, the
    /// default, trains on the reward alone (and is not written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lagrangian: Option<Lagrangian>,
}

impl Default for DqnConfig {
    fn default() -> Self {
        Self {
            hidden: vec![64, 64],
            adam: AdamConfig {
                lr: 1.5e-3,
                max_grad_norm: Some(10.0),
                ..AdamConfig::default()
            },
            off_policy: OffPolicyConfig {
                gamma: 0.99,
                tau: 0.005,
                batch_size: 64,
                buffer_size: 50_000,
                learning_starts: 1_000,
                gradient_steps: 1,
                lr_end_fraction: Some(0.0),
            },
            n_step: 6,
            train_freq: 1,
            target_update_interval: 1,
            exploration_initial_eps: 1.0,
            exploration_final_eps: 0.02,
            exploration_decay_steps: 10_000,
            double: true,
            huber: true,
            lagrangian: None,
        }
    }
}

impl DqnConfig {
    /// Check ranges; the error names the field.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |f: &str, why: &str| Err(TrainError::Config(format!("dqn.{f}: {why}")));
        if self.hidden.contains(&0) {
            return bad("hidden", "layer widths must be positive");
        }
        self.off_policy.validate("dqn")?;
        for (f, v) in [
            ("train_freq", self.train_freq),
            ("target_update_interval", self.target_update_interval),
            ("n_step", self.n_step),
        ] {
            if v == 0 {
                return bad(f, "must be positive");
            }
        }
        if !(0.0..=1.0).contains(&self.exploration_initial_eps)
            || !(0.0..=1.0).contains(&self.exploration_final_eps)
        {
            return bad(
                "exploration_initial_eps / exploration_final_eps",
                "must be in [0, 1]",
            );
        }
        if self.adam.lr <= 0.0 {
            return bad("adam.lr", "must be positive");
        }
        if let Some(l) = &self.lagrangian {
            l.validate("dqn")?;
        }
        Ok(())
    }

    /// ε at environment step `step` (linear decay, then constant).
    pub fn epsilon(&self, step: usize) -> f32 {
        if step >= self.exploration_decay_steps {
            self.exploration_final_eps
        } else {
            let f = step as f32 / self.exploration_decay_steps as f32;
            self.exploration_initial_eps
                + f * (self.exploration_final_eps - self.exploration_initial_eps)
        }
    }
}

impl Serialize for DqnConfig {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        DqnConfig::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for DqnConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        crate::renamed::read(deserializer, DqnConfig::deserialize)
    }
}

/// A DQN agent: Q network, target, optimiser, replay buffer.
#[derive(Debug)]
pub struct Dqn {
    /// Hyperparameters.
    pub config: DqnConfig,
    obs_dim: usize,
    num_actions: usize,
    /// Q(s, ·) for all actions.
    pub q: Mlp,
    q_target: Mlp,
    opt: Adam,
    replay: ReplayBuffer,
    batch: Batch,
    work: Work,
}

/// Buffers of the update and of acting, reused (nothing is allocated per step).
#[derive(Debug, Clone, Default)]
struct Work {
    /// Tape of the online network (updates).
    tape: Tape,
    /// Tape of the target network.
    target_tape: Tape,
    /// A tape for acting (one row).
    act_tape: Tape,
    /// Q(s', ·) of the online network (double DQN's argmax).
    q_next_online: Vec<f32>,
    /// TD targets.
    y: Vec<f32>,
    /// Gradient of the loss with respect to Q(s, ·).
    dq: Vec<f32>,
    /// Parameter gradients.
    grads: Vec<f32>,
}

/// What `state.json` holds for DQN besides the tensors.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DqnState {
    algorithm: String,
    config: DqnConfig,
    obs_dim: usize,
    num_actions: usize,
    adam_t: u64,
    run: LoopState,
}

const ALGORITHM: &str = "dqn";

/// The valid action with the largest value in `q`, or `None` if the mask is empty.
pub fn masked_argmax(q: &[f32], mask: Mask) -> Option<usize> {
    q.iter()
        .enumerate()
        .filter(|(a, _)| mask.contains(*a))
        .fold(None, |best: Option<(usize, f32)>, (a, &v)| match best {
            Some((_, bv)) if bv >= v => best,
            _ => Some((a, v)),
        })
        .map(|(a, _)| a)
}

/// A uniformly random valid action, or `None` if the mask is empty.
fn random_valid(mask: Mask, n: usize, rng: &mut impl Rng) -> Option<usize> {
    let valid: Vec<usize> = (0..n).filter(|a| mask.contains(*a)).collect();
    (!valid.is_empty()).then(|| valid[rng.random_range(0..valid.len())])
}

impl Dqn {
    /// A fresh agent, initialised from `rng`.
    pub fn new(
        config: DqnConfig,
        obs_dim: usize,
        num_actions: usize,
        rng: &mut impl Rng,
    ) -> Result<Self, TrainError> {
        config.validate()?;
        if num_actions == 0 || num_actions > MAX_DISCRETE_ACTIONS {
            return Err(TrainError::Config(format!(
                "num_actions {num_actions} must be in 1..={MAX_DISCRETE_ACTIONS}"
            )));
        }
        let sizes = [&[obs_dim][..], &config.hidden, &[num_actions]].concat();
        let q = Mlp::new(&sizes, Activation::Relu, Activation::Identity, None, rng)?;
        Ok(Self {
            q_target: q.clone(),
            opt: Adam::new(q.params().len(), config.adam),
            replay: ReplayBuffer::new(config.off_policy.buffer_size, obs_dim, 1),
            batch: Batch::default(),
            work: Work {
                grads: vec![0.0; q.params().len()],
                ..Work::default()
            },
            q,
            obs_dim,
            num_actions,
            config,
        })
    }

    /// The greedy valid action; `None` if `mask` allows nothing.
    pub fn act(&self, obs: &[f32], mask: Mask) -> Result<Option<usize>, TrainError> {
        Ok(masked_argmax(&self.q.forward_one(obs)?, mask))
    }

    /// Q values of one observation, for all actions.
    pub fn q_values(&self, obs: &[f32]) -> Result<Vec<f32>, TrainError> {
        self.q.forward_one(obs)
    }

    /// One gradient step on a minibatch sampled from the replay buffer.
    pub fn update(&mut self, rng: &mut impl Rng) -> Result<Losses, TrainError> {
        let (c, o) = (&self.config, &self.config.off_policy);
        self.replay
            .sample_n_step(o.batch_size, c.n_step, o.gamma, rng, &mut self.batch);
        Ok(self.update_on_batch())
    }

    /// Floating-point operations of the products of one [`Dqn::update`]
    /// ([`Mlp::forward_flops`] and [`Mlp::backward_flops`] of every pass it runs).
    pub fn update_flops(&self) -> f64 {
        let b = self.config.off_policy.batch_size;
        let online_next = if self.config.double {
            self.q.forward_flops(b)
        } else {
            0
        };
        (online_next
            + self.q_target.forward_flops(b)
            + self.q.forward_flops(b)
            + self.q.backward_flops(b, true, 0)) as f64
    }

    /// The update of [`Dqn::update`] on the minibatch in `self.batch`.
    fn update_on_batch(&mut self) -> Losses {
        let (b, n) = (self.batch.size, self.num_actions);
        let (double, huber) = (self.config.double, self.config.huber);
        let batch = &self.batch;
        let Work {
            tape,
            target_tape,
            q_next_online,
            y,
            dq,
            grads,
            ..
        } = &mut self.work;

        // TD target: r + γᵏ (1 - terminated) Q'(s', argmax over valid a' of Q(s', a'))
        // (k = 1, or the steps of an n-step transition).
        q_next_online.clear();
        if double {
            q_next_online.extend_from_slice(self.q.forward(&batch.next_obs, b, tape));
        }
        let q_next_target = self.q_target.forward(&batch.next_obs, b, target_tape);
        let argmax_from = if double {
            &q_next_online[..]
        } else {
            q_next_target
        };
        y.clear();
        y.extend((0..b).map(|i| {
            let row = i * n..(i + 1) * n;
            let next_mask = batch.next_masks[i];
            let boot = match masked_argmax(&argmax_from[row.clone()], next_mask) {
                Some(a) => q_next_target[row][a],
                None => 0.0,
            };
            batch.rewards[i] + batch.discounts[i] * (1.0 - batch.terminated[i]) * boot
        }));

        // TD loss on Q(s, a) of the actions taken: mean Huber (δ = 1) or squared
        // error; only the taken action's output gets a gradient.
        let q = self.q.forward(&batch.obs, b, tape);
        dq.clear();
        dq.resize(b * n, 0.0);
        let mut loss = 0.0f32;
        for i in 0..b {
            let a = batch.actions[i] as usize;
            let d = q[i * n + a] - y[i];
            let (l, g) = if !huber {
                (d * d, 2.0 * d)
            } else if d.abs() <= 1.0 {
                (0.5 * d * d, d)
            } else {
                (d.abs() - 0.5, d.signum())
            };
            loss += l;
            dq[i * n + a] = g / b as f32;
        }
        self.q.backward(tape, dq, Some(grads), None);
        self.opt.step(self.q.params_mut(), grads);
        Losses {
            value: loss / b as f32,
            policy: None,
        }
    }

    fn tensors(&self) -> Vec<checkpoint::NamedTensor> {
        let mut t = Vec::new();
        self.q.export("q", &mut t);
        self.q_target.export("q_target", &mut t);
        self.opt.export("adam.q", &mut t);
        t
    }

    fn restore(
        dir: &Path,
        obs_dim: usize,
        num_actions: usize,
    ) -> Result<(Self, LoopState), TrainError> {
        let mut r = checkpoint::restore::<DqnState>(dir, ALGORITHM)?;
        if (r.state.obs_dim, r.state.num_actions) != (obs_dim, num_actions) {
            return Err(r
                .mismatch(format!(
                    "checkpoint is for obs_dim {} / {} actions, environment has {obs_dim} / {num_actions}",
                    r.state.obs_dim, r.state.num_actions
                ))
                .into());
        }
        // Weights are overwritten below; the init RNG is a throwaway.
        let seed_rng = &mut ChaCha8Rng::seed_from_u64(0);
        let mut agent = Self::new(r.state.config.clone(), obs_dim, num_actions, seed_rng)?;
        let ckpt = &r.checkpoint;
        agent.q.import("q", ckpt, dir)?;
        agent.q_target.import("q_target", ckpt, dir)?;
        agent.opt.import("adam.q", r.state.adam_t, ckpt, dir)?;
        agent.replay = r.take_replay(agent.config.off_policy.buffer_size, (obs_dim, 1))?;
        let mut run = r.state.run;
        run.restore_history(dir)?;
        Ok((agent, run))
    }

    /// Load a trained agent (for acting) from a checkpoint directory.
    pub fn load(dir: &Path, obs_dim: usize, num_actions: usize) -> Result<Self, TrainError> {
        Ok(Self::restore(dir, obs_dim, num_actions)?.0)
    }
}

/// The agent bound to an environment type for the loop.
struct DqnOn<'a, E: ?Sized>(&'a mut Dqn, std::marker::PhantomData<E>);

impl<E: DiscreteEnv + ?Sized> OffPolicy for DqnOn<'_, E> {
    type Env = E;
    fn obs_dim(&self) -> usize {
        self.0.obs_dim
    }
    fn begin_episode(&mut self, env: &mut E, seed: u64, obs: &mut [f32]) -> Result<(), TrainError> {
        env.reset(seed, obs)
            .map_err(|source| TrainError::Env { step: 0, source })
    }

    fn lagrangian(&self) -> Option<&Lagrangian> {
        self.0.config.lagrangian.as_ref()
    }

    fn explore(
        &mut self,
        env: &mut E,
        step: usize,
        obs: &[f32],
        next_obs: &mut [f32],
        rng: &mut ChaCha8Rng,
        lambda: f32,
    ) -> Result<EnvStep, TrainError> {
        let agent = &mut *self.0;
        // Act ε-greedily among the valid actions.
        let mask = env.action_mask();
        let explore = rng.random::<f32>() < agent.config.epsilon(step);
        let action = if explore {
            random_valid(mask, agent.num_actions, rng)
        } else {
            masked_argmax(agent.q.forward(obs, 1, &mut agent.work.act_tape), mask)
        }
        .ok_or(TrainError::NoValidAction { step })?;
        let s = env
            .step(action, next_obs)
            .map_err(|source| TrainError::Env { step, source })?;
        // Store, with the next state's mask for the bootstrap target.
        agent.replay.push(Transition {
            obs,
            action: &[action as f32],
            reward: penalised(s.reward, s.cost, lambda),
            next_obs,
            terminated: s.terminated,
            truncated: s.truncated,
            next_mask: env.action_mask(),
        });
        Ok(s)
    }

    fn learn(
        &mut self,
        step: usize,
        total: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<Losses>, TrainError> {
        let agent = &mut *self.0;
        if step < agent.config.off_policy.learning_starts || agent.replay.is_empty() {
            return Ok(None);
        }
        let c = &agent.config;
        agent.opt.config.lr = c.off_policy.lr_at(c.adam.lr, step, total);
        let mut last = None;
        if step % agent.config.train_freq == 0 {
            for _ in 0..agent.config.off_policy.gradient_steps {
                last = Some(agent.update(rng)?);
            }
        }
        // Target update.
        if step % agent.config.target_update_interval == 0 {
            agent
                .q_target
                .soft_update_from(&agent.q, agent.config.off_policy.tau);
        }
        Ok(last)
    }

    fn cut_episode(&mut self) {
        self.0.replay.cut_episode();
    }

    fn checkpoint(&self, state: &LoopState) -> Result<Checkpoint, TrainError> {
        let a = &*self.0;
        let s = DqnState {
            algorithm: ALGORITHM.into(),
            config: a.config.clone(),
            obs_dim: a.obs_dim,
            num_actions: a.num_actions,
            adam_t: a.opt.t,
            run: state.clone(),
        };
        Ok(Checkpoint {
            tensors: a.tensors(),
            state: serde_json::to_value(s).expect("state serialises"),
            replay: a.replay.clone(),
        })
    }
}

/// Train DQN on `env` for `opts.total_steps`, or continue the run checkpointed in
/// `opts.checkpoint_dir` when `resume` is true (the checkpoint's hyperparameters
/// are used and `config` is ignored).
pub fn train_dqn<E: DiscreteEnv + ?Sized>(
    env: &mut E,
    config: &DqnConfig,
    opts: &TrainSettings,
    resume: bool,
    progress: &dyn Progress,
) -> Result<Trained<Dqn>, TrainError> {
    let (obs_dim, n) = (env.obs_dim(), env.num_actions());
    let (mut agent, mut state) = match (&opts.checkpoint_dir, resume) {
        (Some(dir), true) => Dqn::restore(dir, obs_dim, n)?,
        (None, true) => {
            return Err(TrainError::Config(
                "resume needs a checkpoint directory".into(),
            ))
        }
        (_, false) => {
            let mut state = LoopState::new(opts.seed);
            let agent = Dqn::new(config.clone(), obs_dim, n, &mut state.rng)?;
            (agent, state)
        }
    };
    let end = offpolicy::run(
        &mut DqnOn(&mut agent, std::marker::PhantomData),
        env,
        &mut state,
        opts,
        progress,
    )?;
    Ok(Trained {
        agent,
        metrics: state.metrics,
        steps: state.step,
        end,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_argmax_ignores_masked_actions() {
        let q = [5.0, 1.0, 3.0];
        assert_eq!(masked_argmax(&q, Mask::from_bits(0b110)), Some(2));
        assert_eq!(masked_argmax(&q, Mask::first(3)), Some(0));
        assert_eq!(masked_argmax(&q, Mask::NONE), None);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for _ in 0..50 {
            assert_eq!(random_valid(Mask::from_bits(0b100), 3, &mut rng), Some(2));
        }
    }

    #[test]
    fn epsilon_decays_linearly() {
        let c = DqnConfig {
            exploration_initial_eps: 1.0,
            exploration_final_eps: 0.1,
            exploration_decay_steps: 100,
            ..Default::default()
        };
        assert_eq!(c.epsilon(0), 1.0);
        assert!((c.epsilon(50) - 0.55).abs() < 1e-6);
        assert_eq!(c.epsilon(1000), 0.1);
    }
}

#[cfg(test)]
mod reference {
    use candle_core::{Device, Tensor, Var};
    use candle_nn::{AdamW, Optimizer, ParamsAdamW};

    use super::*;
    use crate::nn::tests::{assert_close, candle_forward, candle_vars, flat_all};

    /// Three updates against the same updates written with candle autograd and
    /// `candle_nn::AdamW` (the implementation before the hand-written passes) on the
    /// same minibatches, with masks, double DQN, the Huber loss and an active
    /// gradient-norm clip: the networks agree after each.
    #[test]
    fn updates_equal_candle_autograd_and_adamw() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let config = DqnConfig {
            adam: AdamConfig {
                lr: 1e-3,
                max_grad_norm: Some(0.05),
                ..AdamConfig::default()
            },
            ..DqnConfig::default()
        };
        let (od, n) = (4, 3);
        let mut agent = Dqn::new(config.clone(), od, n, &mut rng).unwrap();
        for i in 0..300 {
            let o: Vec<f32> = (0..od).map(|_| rng.random_range(-1.0..1.0)).collect();
            let x: Vec<f32> = (0..od).map(|_| rng.random_range(-1.0..1.0)).collect();
            agent.replay.push(Transition {
                obs: &o,
                action: &[rng.random_range(0..n) as f32],
                // large rewards so that some TD errors are beyond the Huber knee
                reward: rng.random_range(-3.0..3.0),
                next_obs: &x,
                terminated: i % 5 == 0,
                truncated: i % 11 == 0,
                next_mask: Mask::from_bits([0b111, 0b101, 0b010, 0][i % 4]),
            });
        }
        let q = candle_vars(&agent.q);
        let q_t = candle_vars(&agent.q_target);
        let c = config.adam;
        let mut opt = AdamW::new(
            q.clone(),
            ParamsAdamW {
                lr: c.lr as f64,
                beta1: c.beta1 as f64,
                beta2: c.beta2 as f64,
                eps: c.eps as f64,
                weight_decay: 0.0,
            },
        )
        .unwrap();
        let (b, dev) = (config.off_policy.batch_size, &Device::Cpu);
        for _ in 0..3 {
            agent
                .replay
                .sample_n_step(b, 3, config.off_policy.gamma, &mut rng, &mut agent.batch);
            let batch = agent.batch.clone();
            let losses = agent.update_on_batch();

            let t = |v: &[f32], cols: usize| Tensor::from_slice(v, (b, cols), dev).unwrap();
            let (obs, next) = (t(&batch.obs, od), t(&batch.next_obs, od));
            let flat = |x: &Tensor| x.flatten_all().unwrap().to_vec1::<f32>().unwrap();
            let online_next = flat(&candle_forward(&agent.q, &q, &next));
            let target_next = flat(&candle_forward(&agent.q, &q_t, &next));
            let y: Vec<f32> = (0..b)
                .map(|i| {
                    let row = i * n..(i + 1) * n;
                    let next_mask = batch.next_masks[i];
                    let boot = masked_argmax(&online_next[row.clone()], next_mask)
                        .map_or(0.0, |a| target_next[row][a]);
                    batch.rewards[i] + batch.discounts[i] * (1.0 - batch.terminated[i]) * boot
                })
                .collect();
            let y = Tensor::from_vec(y, (b, 1), dev).unwrap();
            let idx: Vec<u32> = batch.actions.iter().map(|&a| a as u32).collect();
            let idx = Tensor::from_vec(idx, (b, 1), dev).unwrap();
            let q_sa = candle_forward(&agent.q, &q, &obs).gather(&idx, 1).unwrap();
            let a = (q_sa - y).unwrap().abs().unwrap();
            let quad = a.clamp(0f32, 1f32).unwrap();
            let loss = ((quad.sqr().unwrap() * 0.5).unwrap() + (a - quad).unwrap())
                .unwrap()
                .mean_all()
                .unwrap();
            let mut grads = loss.backward().unwrap();
            let gs: Vec<Tensor> = q
                .iter()
                .map(|v| grads.get(v.as_tensor()).unwrap().clone())
                .collect();
            let norm = flat_all(&gs).iter().map(|g| g * g).sum::<f32>().sqrt();
            let max = c.max_grad_norm.unwrap();
            assert!(norm > max, "the clip is active ({norm})");
            for (v, g) in q.iter().zip(gs) {
                grads.insert(v.as_tensor(), (g * (max / (norm + 1e-6)) as f64).unwrap());
            }
            opt.step(&grads).unwrap();

            let vals = |vs: &[Var]| flat_all(vs.iter().map(|v| v.as_tensor()));
            assert_close("q", agent.q.params(), &vals(&q), 1e-5);
            assert_close(
                "loss",
                &[losses.value],
                &[loss.to_vec0::<f32>().unwrap()],
                1e-5,
            );
        }
    }
}
