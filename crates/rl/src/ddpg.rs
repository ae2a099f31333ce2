//! DDPG (Lillicrap et al. 2016) for continuous actions, reading in the order the
//! algorithm runs: act with noise, store, sample, critic loss, actor loss, soft
//! update. The episode loop, metrics and checkpoints are in [`crate::offpolicy`].
//!
//! The actor outputs `tanh` actions in [-1, 1]ᵈ; they are scaled affinely to the
//! environment's bounds only when sent to it, so noise, replay and critic all work in
//! the normalised space.
//!
//! Three corrections of TD3 (Fujimoto et al. 2018, "Addressing function
//! approximation error in actor-critic methods") are switches of [`DdpgConfig`],
//! all off by default (plain DDPG): `twin_critics` (clipped double Q: two critics,
//! the TD target takes the smaller of their target values; the actor follows the
//! first), `policy_delay` (the actor and the target networks move once every k
//! critic steps) and `target_noise` (target policy smoothing: clipped Gaussian
//! noise on the target action).

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use wisemove_policy::Activation;

use crate::checkpoint::{self, Checkpoint};
use crate::env::{ContinuousEnv, EnvStep, Mask};
use crate::error::TrainError;
use crate::lagrangian::{penalised, Lagrangian};
use crate::nn::{Adam, AdamConfig, Mlp, Tape};
use crate::noise::{standard_normal, Noise, NoiseConfig};
use crate::offpolicy::{
    self, LoopState, Losses, OffPolicy, OffPolicyConfig, Progress, TrainSettings, Trained,
};
use crate::replay::{Batch, ReplayBuffer, Transition};

/// DDPG hyperparameters. The defaults solve Pendulum-v1 within 20,000 steps.
///
/// Read by [`crate::renamed::read`]: missing fields take these defaults, former
/// names read as the current ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
// the derived pair is the strict form (every field present); the trait impls
// below wrap it
#[serde(remote = "Self", deny_unknown_fields)]
pub struct DdpgConfig {
    /// Hidden layer widths of actor and critic. Default `[64, 64]`.
    pub hidden: Vec<usize>,
    /// Actor optimiser. Default Adam, lr 1e-4, the DDPG paper's, a tenth of the
    /// critic's (with 1e-3 the learned KeepLane lost 15 points of success in the
    /// hierarchy: docs/learners.md, "Third round").
    pub actor_adam: AdamConfig,
    /// Critic optimiser. Default Adam, lr 1e-3.
    pub critic_adam: AdamConfig,
    /// The settings DDPG shares with DQN: `gamma`, `tau`, `batch_size`,
    /// `buffer_size`, `learning_starts`, `gradient_steps`, `lr_end_fraction`
    /// (written beside the others; DDPG's defaults in [`OffPolicyConfig`]'s docs).
    #[serde(flatten)]
    pub off_policy: OffPolicyConfig,
    /// Exploration noise in the normalised action space. Default Gaussian σ = 0.1.
    pub noise: NoiseConfig,
    /// Uniform bound of the last layers' initial weights (the DDPG paper's 3e-3);
    /// `null` for the fan-in default. Default 3e-3.
    pub final_layer_init: Option<f32>,
    /// Clipped double Q (TD3): a second critic, and TD targets from the smaller of
    /// the two target critics. Default false.
    pub twin_critics: bool,
    /// The actor and the target networks are updated once every this many critic
    /// steps (TD3's delayed policy update; 1 updates them on every step). Default 1.
    pub policy_delay: usize,
    /// Target policy smoothing (TD3): noise added to the target actor's action in
    /// the TD target; `null` for none. Default none.
    pub target_noise: Option<TargetNoise>,
    /// A limit on the episode cost kept by a Lagrange multiplier
    /// ([`crate::lagrangian`]; `train low|high --cost-limit C`); `null`, the
    /// default, trains on the reward alone (and is not written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lagrangian: Option<Lagrangian>,
}

impl Serialize for DdpgConfig {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        DdpgConfig::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for DdpgConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        crate::renamed::read(deserializer, DdpgConfig::deserialize)
    }
}

/// Target policy smoothing: `clip(N(0, sigma²), -clip, clip)` per action
/// component, in the normalised action space, the sum clipped to [-1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetNoise {
    /// Standard deviation.
    pub sigma: f32,
    /// Bound of the noise's magnitude.
    pub clip: f32,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        Self {
            hidden: vec![64, 64],
            actor_adam: AdamConfig {
                lr: 1e-4,
                ..AdamConfig::default()
            },
            critic_adam: AdamConfig::default(),
            off_policy: OffPolicyConfig {
                gamma: 0.99,
                tau: 0.005,
                batch_size: 64,
                buffer_size: 100_000,
                learning_starts: 1_000,
                gradient_steps: 1,
                lr_end_fraction: None,
            },
            noise: NoiseConfig::default(),
            final_layer_init: Some(3e-3),
            twin_critics: false,
            policy_delay: 1,
            target_noise: None,
            lagrangian: None,
        }
    }
}

impl DdpgConfig {
    /// Check ranges; the error names the field.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |f: &str, why: &str| Err(TrainError::Config(format!("ddpg.{f}: {why}")));
        if self.hidden.contains(&0) {
            return bad("hidden", "layer widths must be positive");
        }
        self.off_policy.validate("ddpg")?;
        if self.actor_adam.lr <= 0.0 || self.critic_adam.lr <= 0.0 {
            return bad("actor_adam.lr / critic_adam.lr", "must be positive");
        }
        if self.policy_delay == 0 {
            return bad("policy_delay", "must be at least 1");
        }
        if let Some(n) = self.target_noise {
            if !(n.sigma.is_finite() && n.sigma >= 0.0 && n.clip.is_finite() && n.clip >= 0.0) {
                return bad(
                    "target_noise",
                    "sigma and clip must be finite and non-negative",
                );
            }
        }
        if let Some(l) = &self.lagrangian {
            l.validate("ddpg")?;
        }
        Ok(())
    }
}

/// A DDPG agent: networks, targets, optimisers, replay buffer and noise.
#[derive(Debug)]
pub struct Ddpg {
    /// Hyperparameters.
    pub config: DdpgConfig,
    obs_dim: usize,
    act_dim: usize,
    lo: Vec<f32>,
    hi: Vec<f32>,
    /// μ(s) ∈ [-1, 1]ᵈ.
    pub actor: Mlp,
    /// Q(s, a) with `a` normalised.
    pub critic: Mlp,
    actor_target: Mlp,
    critic_target: Mlp,
    actor_opt: Adam,
    critic_opt: Adam,
    /// The second critic of `twin_critics`.
    twin: Option<Box<TwinCritic>>,
    replay: ReplayBuffer,
    noise: Noise,
    batch: Batch,
    work: Work,
}

/// The second critic of clipped double Q, with its target, optimiser and gradients
/// (it runs on the first critic's tapes, after them).
#[derive(Debug, Clone)]
struct TwinCritic {
    critic: Mlp,
    target: Mlp,
    opt: Adam,
    grads: Vec<f32>,
}

/// Buffers of the update and of acting, reused (nothing is allocated per step).
#[derive(Debug, Clone, Default)]
struct Work {
    /// Tapes of the online actor, the online critic and the target networks.
    actor_tape: Tape,
    critic_tape: Tape,
    target_tape: Tape,
    /// A tape for acting (one row).
    act_tape: Tape,
    /// Target policy smoothing noise of the minibatch, `batch × act`.
    target_eps: Vec<f32>,
    /// TD targets.
    y: Vec<f32>,
    /// Gradient of a loss with respect to the critic's output.
    dq: Vec<f32>,
    /// Gradient of the actor loss with respect to the action columns of the
    /// critic's input (the gradient with respect to μ(s)).
    d_pi: Vec<f32>,
    /// Parameter gradients.
    actor_grads: Vec<f32>,
    critic_grads: Vec<f32>,
    /// The action being taken, normalised and in the environment's units.
    action: Vec<f32>,
    env_action: Vec<f32>,
}

/// Rows `[s | a]` of `s` (`rows × sd`) and `a` (`rows × ad`) into `out`.
fn concat_rows(s: &[f32], a: &[f32], (sd, ad): (usize, usize), out: &mut Vec<f32>) {
    out.clear();
    for (sr, ar) in s.chunks_exact(sd).zip(a.chunks_exact(ad)) {
        out.extend_from_slice(sr);
        out.extend_from_slice(ar);
    }
}

/// The target critics' input: rows `[s' | μ'(s')]` of the next states `s`
/// (`rows × sd`) and the target actor's actions `a` (`rows × ad`) into `out`,
/// each action `clamp(a + ε, -1, 1)` with the smoothing noise `eps` when there
/// is (`rows × ad`; empty for none).
fn target_input(s: &[f32], a: &[f32], eps: &[f32], (sd, ad): (usize, usize), out: &mut Vec<f32>) {
    out.clear();
    for (r, (sr, ar)) in s.chunks_exact(sd).zip(a.chunks_exact(ad)).enumerate() {
        out.extend_from_slice(sr);
        if eps.is_empty() {
            out.extend_from_slice(ar);
        } else {
            let er = &eps[r * ad..(r + 1) * ad];
            out.extend(ar.iter().zip(er).map(|(a, e)| (a + e).clamp(-1.0, 1.0)));
        }
    }
}

/// What `state.json` holds for DDPG besides the tensors.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DdpgState {
    algorithm: String,
    config: DdpgConfig,
    obs_dim: usize,
    act_dim: usize,
    actor_adam_t: u64,
    critic_adam_t: u64,
    noise: Noise,
    run: LoopState,
}

const ALGORITHM: &str = "ddpg";

impl Ddpg {
    /// A fresh agent for the given dimensions and bounds, initialised from `rng`.
    pub fn new(
        config: DdpgConfig,
        obs_dim: usize,
        act_dim: usize,
        bounds: (Vec<f32>, Vec<f32>),
        rng: &mut impl Rng,
    ) -> Result<Self, TrainError> {
        config.validate()?;
        let (lo, hi) = bounds;
        if lo.len() != act_dim
            || hi.len() != act_dim
            || lo
                .iter()
                .zip(&hi)
                .any(|(l, h)| l.partial_cmp(h) != Some(std::cmp::Ordering::Less))
        {
            return Err(TrainError::Config(format!(
                "action bounds must have {act_dim} components with lo < hi, got {lo:?} / {hi:?}"
            )));
        }
        let sizes =
            |input: usize, output: usize| [&[input][..], &config.hidden, &[output]].concat();
        let actor = Mlp::new(
            &sizes(obs_dim, act_dim),
            Activation::Relu,
            Activation::Tanh,
            config.final_layer_init,
            rng,
        )?;
        let new_critic = |rng: &mut _| {
            Mlp::new(
                &sizes(obs_dim + act_dim, 1),
                Activation::Relu,
                Activation::Identity,
                config.final_layer_init,
                rng,
            )
        };
        let critic = new_critic(&mut *rng)?;
        // Drawn after the first critic, so that the twin leaves the actor's and the
        // first critic's initial weights as plain DDPG draws them.
        let twin = if config.twin_critics {
            let c = new_critic(&mut *rng)?;
            Some(Box::new(TwinCritic {
                target: c.clone(),
                opt: Adam::new(c.params().len(), config.critic_adam),
                grads: vec![0.0; c.params().len()],
                critic: c,
            }))
        } else {
            None
        };
        Ok(Self {
            actor_target: actor.clone(),
            critic_target: critic.clone(),
            actor_opt: Adam::new(actor.params().len(), config.actor_adam),
            critic_opt: Adam::new(critic.params().len(), config.critic_adam),
            twin,
            replay: ReplayBuffer::new(config.off_policy.buffer_size, obs_dim, act_dim),
            noise: Noise::new(config.noise, act_dim),
            batch: Batch::default(),
            work: Work {
                actor_grads: vec![0.0; actor.params().len()],
                critic_grads: vec![0.0; critic.params().len()],
                ..Work::default()
            },
            actor,
            critic,
            obs_dim,
            act_dim,
            lo,
            hi,
            config,
        })
    }

    /// The deterministic policy μ(s), in the environment's units.
    pub fn act(&self, obs: &[f32]) -> Result<Vec<f32>, TrainError> {
        let mut a = self.actor.forward_one(obs)?;
        self.to_env(&mut a);
        Ok(a)
    }

    /// Map a normalised action in [-1, 1] to the bounds, in place.
    fn to_env(&self, a: &mut [f32]) {
        for ((x, l), h) in a.iter_mut().zip(&self.lo).zip(&self.hi) {
            *x = l + (x.clamp(-1.0, 1.0) + 1.0) * 0.5 * (h - l);
        }
    }

    /// One gradient step of critic and actor on a minibatch sampled from the
    /// replay buffer, then the soft target update.
    pub fn update(&mut self, rng: &mut impl Rng) -> Result<Losses, TrainError> {
        self.replay
            .sample(self.config.off_policy.batch_size, rng, &mut self.batch);
        let eps = &mut self.work.target_eps;
        eps.clear();
        if let Some(n) = self.config.target_noise {
            let len = self.batch.size * self.act_dim;
            eps.extend((0..len).map(|_| (n.sigma * standard_normal(rng)).clamp(-n.clip, n.clip)));
        }
        Ok(self.update_on_batch())
    }

    /// The update of [`Ddpg::update`] on the minibatch in `self.batch` (which
    /// holds the same rows again when it returns: its observation buffers are
    /// lent to the tapes as the actors' inputs, not copied there).
    fn update_on_batch(&mut self) -> Losses {
        let (b, od, ad) = (self.batch.size, self.obs_dim, self.act_dim);
        let gamma = self.config.off_policy.gamma;
        let batch = &mut self.batch;
        let Work {
            actor_tape,
            critic_tape,
            target_tape,
            target_eps,
            y,
            dq,
            d_pi,
            actor_grads,
            critic_grads,
            ..
        } = &mut self.work;

        // Critic target: r + γ (1 - terminated) Q'(s', μ'(s')); with smoothing
        // μ'(s') + ε, with twin critics the smaller of Q'₁ and Q'₂. The next
        // states go onto the target tape by a swap of buffers; the critics'
        // input [s' | μ'(s')] is built in the buffer swapped out, and swapped in.
        std::mem::swap(target_tape.input_mut(), &mut batch.next_obs);
        self.actor_target.forward_input(b, target_tape);
        let (next_obs, next_act) = target_tape.input_and_output();
        target_input(
            &next_obs[..b * od],
            next_act,
            target_eps,
            (od, ad),
            &mut batch.next_obs,
        );
        std::mem::swap(target_tape.input_mut(), &mut batch.next_obs);
        y.clear();
        y.extend_from_slice(self.critic_target.forward_input(b, target_tape));
        if let Some(t) = self.twin.as_deref_mut() {
            // the first target's values are in `y` already: its tape is free, and
            // still holds the input
            let q2 = t.target.forward_input(b, target_tape);
            y.iter_mut().zip(q2).for_each(|(q, q2)| *q = q.min(*q2));
        }
        for (i, q_next) in y.iter_mut().enumerate() {
            *q_next = batch.rewards[i] + gamma * (1.0 - batch.terminated[i]) * *q_next;
        }

        // Critic loss: mean (Q(s, a) - y)²; its gradient 2 (Q - y) / B.
        concat_rows(
            &batch.obs,
            &batch.actions,
            (od, ad),
            critic_tape.input_mut(),
        );
        let q = self.critic.forward_input(b, critic_tape);
        dq.clear();
        dq.extend(
            q.iter()
                .zip(y.iter())
                .map(|(q, y)| 2.0 * (q - y) / b as f32),
        );
        let critic_loss = q
            .iter()
            .zip(y.iter())
            .map(|(q, y)| (q - y) * (q - y))
            .sum::<f32>()
            / b as f32;
        self.critic
            .backward(critic_tape, dq, Some(critic_grads), None);
        self.critic_opt.step(self.critic.params_mut(), critic_grads);
        if let Some(t) = self.twin.as_deref_mut() {
            // the first critic's backward pass is done: its tape is free, and still
            // holds the input
            let q2 = t.critic.forward_input(b, critic_tape);
            dq.clear();
            dq.extend(
                q2.iter()
                    .zip(y.iter())
                    .map(|(q, y)| 2.0 * (q - y) / b as f32),
            );
            t.critic.backward(critic_tape, dq, Some(&mut t.grads), None);
            t.opt.step(t.critic.params_mut(), &mut t.grads);
        }
        // The delayed policy update: the actor and the targets move on every
        // `policy_delay`-th critic step only.
        if self.critic_opt.t % self.config.policy_delay as u64 != 0 {
            return Losses {
                value: critic_loss,
                policy: None,
            };
        }

        // Actor loss: -mean Q(s, μ(s)) through the updated critic, differentiated
        // into the actor's parameters only.
        // The states go onto the actor's tape by a swap (back after its
        // backward pass); the critic's tape holds [s | a] still, and only its
        // action columns change to μ(s).
        std::mem::swap(actor_tape.input_mut(), &mut batch.obs);
        let pi = self.actor.forward_input(b, actor_tape);
        let input = critic_tape.input_mut();
        for (row, p) in input.chunks_exact_mut(od + ad).zip(pi.chunks_exact(ad)) {
            row[od..].copy_from_slice(p);
        }
        let q = self.critic.forward_input(b, critic_tape);
        let actor_loss = -q.iter().sum::<f32>() / b as f32;
        dq.clear();
        dq.resize(b, -1.0 / b as f32);
        // only the action columns of the critic's input gradient
        d_pi.resize(b * ad, 0.0);
        self.critic
            .backward_input_cols(critic_tape, dq, None, Some(d_pi), od..od + ad);
        self.actor
            .backward(actor_tape, d_pi, Some(actor_grads), None);
        std::mem::swap(actor_tape.input_mut(), &mut batch.obs);
        self.actor_opt.step(self.actor.params_mut(), actor_grads);

        // Soft target updates.
        self.actor_target
            .soft_update_from(&self.actor, self.config.off_policy.tau);
        self.critic_target
            .soft_update_from(&self.critic, self.config.off_policy.tau);
        if let Some(t) = self.twin.as_deref_mut() {
            t.target
                .soft_update_from(&t.critic, self.config.off_policy.tau);
        }
        Losses {
            value: critic_loss,
            policy: Some(actor_loss),
        }
    }

    /// Floating-point operations of the products of one [`Ddpg::update`]
    /// ([`Mlp::forward_flops`] and [`Mlp::backward_flops`] of every pass it runs),
    /// the actor's share averaged over `policy_delay` critic steps.
    pub fn update_flops(&self) -> f64 {
        let b = self.config.off_policy.batch_size;
        let critics = if self.twin.is_some() { 2 } else { 1 };
        let critic_pass = self.critic.forward_flops(b) + self.critic.backward_flops(b, true, 0);
        let critic_part = self.actor_target.forward_flops(b)
            + critics * (self.critic_target.forward_flops(b) + critic_pass);
        let actor_part = self.actor.forward_flops(b)
            + self.critic.forward_flops(b)
            + self.critic.backward_flops(b, false, self.act_dim)
            + self.actor.backward_flops(b, true, 0);
        critic_part as f64 + actor_part as f64 / self.config.policy_delay as f64
    }

    fn tensors(&self) -> Vec<checkpoint::NamedTensor> {
        let mut t = Vec::new();
        self.actor.export("actor", &mut t);
        self.critic.export("critic", &mut t);
        self.actor_target.export("actor_target", &mut t);
        self.critic_target.export("critic_target", &mut t);
        self.actor_opt.export("adam.actor", &mut t);
        self.critic_opt.export("adam.critic", &mut t);
        if let Some(tw) = self.twin.as_deref() {
            tw.critic.export("critic2", &mut t);
            tw.target.export("critic2_target", &mut t);
            tw.opt.export("adam.critic2", &mut t);
        }
        t
    }

    /// Rebuild an agent and the loop state from a checkpoint directory. The
    /// environment's dimensions and bounds must match the checkpoint's.
    fn restore(
        dir: &Path,
        obs_dim: usize,
        act_dim: usize,
        bounds: (Vec<f32>, Vec<f32>),
    ) -> Result<(Self, LoopState), TrainError> {
        let mut r = checkpoint::restore::<DdpgState>(dir, ALGORITHM)?;
        if (r.state.obs_dim, r.state.act_dim) != (obs_dim, act_dim) {
            return Err(r
                .mismatch(format!(
                    "checkpoint is for obs_dim {} / act_dim {}, environment has {obs_dim} / {act_dim}",
                    r.state.obs_dim, r.state.act_dim
                ))
                .into());
        }
        // Weights are overwritten below; the init RNG is a throwaway.
        let seed_rng = &mut ChaCha8Rng::seed_from_u64(0);
        let mut agent = Self::new(r.state.config.clone(), obs_dim, act_dim, bounds, seed_rng)?;
        let ckpt = &r.checkpoint;
        agent.actor.import("actor", ckpt, dir)?;
        agent.critic.import("critic", ckpt, dir)?;
        agent.actor_target.import("actor_target", ckpt, dir)?;
        agent.critic_target.import("critic_target", ckpt, dir)?;
        let (ta, tc) = (r.state.actor_adam_t, r.state.critic_adam_t);
        agent.actor_opt.import("adam.actor", ta, ckpt, dir)?;
        agent.critic_opt.import("adam.critic", tc, ckpt, dir)?;
        if let Some(tw) = agent.twin.as_deref_mut() {
            tw.critic.import("critic2", ckpt, dir)?;
            tw.target.import("critic2_target", ckpt, dir)?;
            // the twin steps with the first critic, so it shares its count
            tw.opt.import("adam.critic2", tc, ckpt, dir)?;
        }
        agent.replay = r.take_replay(agent.config.off_policy.buffer_size, (obs_dim, act_dim))?;
        agent.noise = r.state.noise;
        let mut run = r.state.run;
        run.restore_history(dir)?;
        Ok((agent, run))
    }

    /// Load a trained agent (for acting) from a checkpoint directory.
    pub fn load(
        dir: &Path,
        obs_dim: usize,
        act_dim: usize,
        bounds: (Vec<f32>, Vec<f32>),
    ) -> Result<Self, TrainError> {
        Ok(Self::restore(dir, obs_dim, act_dim, bounds)?.0)
    }
}

impl<E: ContinuousEnv + ?Sized> OffPolicy for DdpgOn<'_, E> {
    type Env = E;
    fn obs_dim(&self) -> usize {
        self.0.obs_dim
    }
    fn begin_episode(&mut self, env: &mut E, seed: u64, obs: &mut [f32]) -> Result<(), TrainError> {
        self.0.noise.reset();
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
        // Act: uniformly random during warm-up, then μ(s) plus noise, clipped.
        let mut a = std::mem::take(&mut agent.work.action);
        a.clear();
        if step < agent.config.off_policy.learning_starts {
            a.extend((0..agent.act_dim).map(|_| rng.random_range(-1.0f32..=1.0)));
        } else {
            a.extend_from_slice(agent.actor.forward(obs, 1, &mut agent.work.act_tape));
            agent.noise.add(&mut a, rng);
            a.iter_mut().for_each(|x| *x = x.clamp(-1.0, 1.0));
        }
        let mut env_action = std::mem::take(&mut agent.work.env_action);
        env_action.clear();
        env_action.extend_from_slice(&a);
        agent.to_env(&mut env_action);
        let stepped = env.step(&env_action, next_obs);
        agent.work.env_action = env_action;
        let s = stepped.map_err(|source| TrainError::Env { step, source })?;
        // Store.
        agent.replay.push(Transition {
            obs,
            action: &a,
            reward: penalised(s.reward, s.cost, lambda),
            next_obs,
            terminated: s.terminated,
            truncated: s.truncated,
            next_mask: Mask::NONE,
        });
        agent.work.action = a;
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
        agent.actor_opt.config.lr = c.off_policy.lr_at(c.actor_adam.lr, step, total);
        agent.critic_opt.config.lr = c.off_policy.lr_at(c.critic_adam.lr, step, total);
        if let Some(t) = agent.twin.as_deref_mut() {
            t.opt.config.lr = agent.critic_opt.config.lr;
        }
        let mut last = None;
        for _ in 0..agent.config.off_policy.gradient_steps {
            last = Some(agent.update(rng)?);
        }
        Ok(last)
    }

    fn cut_episode(&mut self) {
        self.0.replay.cut_episode();
    }

    fn checkpoint(&self, state: &LoopState) -> Result<Checkpoint, TrainError> {
        let a = &*self.0;
        let s = DdpgState {
            algorithm: ALGORITHM.into(),
            config: a.config.clone(),
            obs_dim: a.obs_dim,
            act_dim: a.act_dim,
            actor_adam_t: a.actor_opt.t,
            critic_adam_t: a.critic_opt.t,
            noise: a.noise.clone(),
            run: state.clone(),
        };
        Ok(Checkpoint {
            tensors: a.tensors(),
            state: serde_json::to_value(s).expect("state serialises"),
            replay: a.replay.clone(),
        })
    }
}

/// The agent bound to an environment type for the loop.
struct DdpgOn<'a, E: ?Sized>(&'a mut Ddpg, std::marker::PhantomData<E>);

/// Train DDPG on `env` for `opts.total_steps`, or continue the run checkpointed in
/// `opts.checkpoint_dir` when `resume` is true (the checkpoint's hyperparameters
/// are used and `config` is ignored).
pub fn train_ddpg<E: ContinuousEnv + ?Sized>(
    env: &mut E,
    config: &DdpgConfig,
    opts: &TrainSettings,
    resume: bool,
    progress: &dyn Progress,
) -> Result<Trained<Ddpg>, TrainError> {
    let (obs_dim, act_dim, bounds) = (env.obs_dim(), env.act_dim(), env.action_bounds());
    let (mut agent, mut state) = match (&opts.checkpoint_dir, resume) {
        (Some(dir), true) => Ddpg::restore(dir, obs_dim, act_dim, bounds)?,
        (None, true) => {
            return Err(TrainError::Config(
                "resume needs a checkpoint directory".into(),
            ))
        }
        (_, false) => {
            let mut state = LoopState::new(opts.seed);
            let agent = Ddpg::new(config.clone(), obs_dim, act_dim, bounds, &mut state.rng)?;
            (agent, state)
        }
    };
    let end = offpolicy::run(
        &mut DdpgOn(&mut agent, std::marker::PhantomData),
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
    use candle_core::{Device, Tensor, Var};
    use candle_nn::{AdamW, Optimizer, ParamsAdamW};

    use super::*;
    use crate::nn::tests::{assert_close, candle_forward, candle_vars, flat_all};

    fn adamw(vars: Vec<Var>, c: &AdamConfig) -> AdamW {
        let p = ParamsAdamW {
            lr: c.lr as f64,
            beta1: c.beta1 as f64,
            beta2: c.beta2 as f64,
            eps: c.eps as f64,
            weight_decay: 0.0,
        };
        AdamW::new(vars, p).unwrap()
    }

    fn soft_update(target: &[Var], online: &[Var], tau: f64) {
        for (t, s) in target.iter().zip(online) {
            let d = (s.as_tensor() - t.as_tensor()).unwrap();
            t.set(&(t.as_tensor() + (d * tau).unwrap()).unwrap())
                .unwrap();
        }
    }

    /// An agent on 3-d observations and 1-d actions with `count` random transitions.
    fn filled(config: DdpgConfig, count: usize, rng: &mut ChaCha8Rng) -> Ddpg {
        let mut agent = Ddpg::new(config, 3, 1, (vec![-2.0], vec![2.0]), rng).unwrap();
        for i in 0..count {
            let o: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
            let n: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
            agent.replay.push(Transition {
                obs: &o,
                action: &[rng.random_range(-1.0..1.0)],
                reward: rng.random_range(-5.0..0.0),
                next_obs: &n,
                terminated: i % 7 == 0,
                truncated: i % 11 == 0,
                next_mask: Mask::NONE,
            });
        }
        agent
    }

    /// Three updates of the agent against the same updates written with candle
    /// autograd and `candle_nn::AdamW` (the implementation before the hand-written
    /// passes), on the same minibatches: all four networks agree after each.
    #[test]
    fn updates_equal_candle_autograd_and_adamw() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let config = DdpgConfig::default();
        let mut agent = filled(config.clone(), 300, &mut rng);
        let (actor, critic) = (candle_vars(&agent.actor), candle_vars(&agent.critic));
        let (actor_t, critic_t) = (
            candle_vars(&agent.actor_target),
            candle_vars(&agent.critic_target),
        );
        let mut actor_opt = adamw(actor.clone(), &config.actor_adam);
        let mut critic_opt = adamw(critic.clone(), &config.critic_adam);
        let (b, dev) = (config.off_policy.batch_size, &Device::Cpu);
        for _ in 0..3 {
            agent.replay.sample(b, &mut rng, &mut agent.batch);
            let batch = agent.batch.clone();
            let losses = agent.update_on_batch();

            let t = |v: &[f32], cols: usize| Tensor::from_slice(v, (b, cols), dev).unwrap();
            let (obs, act, next) = (
                t(&batch.obs, 3),
                t(&batch.actions, 1),
                t(&batch.next_obs, 3),
            );
            let (r, done) = (t(&batch.rewards, 1), t(&batch.terminated, 1));
            let next_act = candle_forward(&agent.actor, &actor_t, &next).detach();
            let q_next = candle_forward(
                &agent.critic,
                &critic_t,
                &Tensor::cat(&[&next, &next_act], 1).unwrap(),
            )
            .detach();
            let not_done = done.affine(-1.0, 1.0).unwrap();
            let y = (r + ((not_done * q_next).unwrap() * config.off_policy.gamma as f64).unwrap())
                .unwrap();
            let q = candle_forward(
                &agent.critic,
                &critic,
                &Tensor::cat(&[&obs, &act], 1).unwrap(),
            );
            let critic_loss = (q - y).unwrap().sqr().unwrap().mean_all().unwrap();
            critic_opt.backward_step(&critic_loss).unwrap();
            let pi = candle_forward(&agent.actor, &actor, &obs);
            let actor_loss = candle_forward(
                &agent.critic,
                &critic,
                &Tensor::cat(&[&obs, &pi], 1).unwrap(),
            )
            .mean_all()
            .unwrap()
            .neg()
            .unwrap();
            actor_opt.backward_step(&actor_loss).unwrap();
            soft_update(&actor_t, &actor, config.off_policy.tau as f64);
            soft_update(&critic_t, &critic, config.off_policy.tau as f64);

            let tol = 1e-5;
            let vals = |vs: &[Var]| flat_all(vs.iter().map(|v| v.as_tensor()));
            assert_close("critic", agent.critic.params(), &vals(&critic), tol);
            assert_close("actor", agent.actor.params(), &vals(&actor), tol);
            assert_close(
                "critic target",
                agent.critic_target.params(),
                &vals(&critic_t),
                tol,
            );
            assert_close(
                "actor target",
                agent.actor_target.params(),
                &vals(&actor_t),
                tol,
            );
            let scalar = |x: &Tensor| x.to_vec0::<f32>().unwrap();
            assert_close(
                "critic loss",
                &[losses.value],
                &[scalar(&critic_loss)],
                1e-5,
            );
            assert_close(
                "actor loss",
                &[losses.policy.unwrap()],
                &[scalar(&actor_loss)],
                1e-5,
            );
        }
    }

    /// With twin critics the TD target takes the smaller target critic: the first
    /// critic's loss equals the mean squared error against exactly that target, and
    /// both critics learn.
    #[test]
    fn twin_critics_take_the_smaller_target_value() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        // fan-in initial weights: critics that differ by more than a few 1e-3
        let config = DdpgConfig {
            twin_critics: true,
            final_layer_init: None,
            ..DdpgConfig::default()
        };
        let mut agent = filled(config.clone(), 100, &mut rng);
        agent
            .replay
            .sample(config.off_policy.batch_size, &mut rng, &mut agent.batch);
        let batch = agent.batch.clone();
        let b = batch.size;
        let mut tape = Tape::default();
        let mut sa = Vec::new();
        let next_act = agent
            .actor_target
            .forward(&batch.next_obs, b, &mut tape)
            .to_vec();
        concat_rows(&batch.next_obs, &next_act, (3, 1), &mut sa);
        let q1 = agent.critic_target.forward(&sa, b, &mut tape).to_vec();
        // shift the twin target's output bias onto the first's mean, so that each
        // is the smaller one on part of the batch
        let mean = |q: &[f32]| q.iter().sum::<f32>() / q.len() as f32;
        let twin = agent.twin.as_deref_mut().unwrap();
        let q2 = twin.target.forward(&sa, b, &mut tape).to_vec();
        *twin.target.params_mut().last_mut().unwrap() += mean(&q1) - mean(&q2);
        let twin = twin.clone();
        let q2 = twin.target.forward(&sa, b, &mut tape).to_vec();
        assert!(
            q1.iter().zip(&q2).any(|(a, b)| a < b) && q1.iter().zip(&q2).any(|(a, b)| a > b),
            "the two critics differ both ways, so the minimum matters"
        );
        concat_rows(&batch.obs, &batch.actions, (3, 1), &mut sa);
        let q = agent.critic.forward(&sa, b, &mut tape).to_vec();
        let want: f32 = (0..b)
            .map(|i| {
                let y = batch.rewards[i]
                    + config.off_policy.gamma * (1.0 - batch.terminated[i]) * q1[i].min(q2[i]);
                (q[i] - y) * (q[i] - y)
            })
            .sum::<f32>()
            / b as f32;
        let losses = agent.update_on_batch();
        assert!(
            (losses.value - want).abs() < 1e-5,
            "{} vs {want}",
            losses.value
        );
        let after = agent.twin.as_deref().unwrap();
        assert_ne!(
            after.critic.params(),
            twin.critic.params(),
            "the twin learns"
        );
        assert_ne!(
            after.target.params(),
            twin.target.params(),
            "its target follows"
        );
    }

    /// With `policy_delay: 2` the actor and the targets move on every second update
    /// only, the critic on every one; the smoothing noise stays within its clip.
    #[test]
    fn the_policy_update_is_delayed_and_the_target_noise_clipped() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let noise = TargetNoise {
            sigma: 0.5,
            clip: 0.1,
        };
        let config = DdpgConfig {
            policy_delay: 2,
            target_noise: Some(noise),
            ..DdpgConfig::default()
        };
        let mut agent = filled(config, 100, &mut rng);
        for k in 1..=4 {
            let (actor, target, critic) = (
                agent.actor.params().to_vec(),
                agent.critic_target.params().to_vec(),
                agent.critic.params().to_vec(),
            );
            let losses = agent.update(&mut rng).unwrap();
            assert_ne!(agent.critic.params(), &critic[..], "update {k}: critic");
            let moved = agent.actor.params() != &actor[..];
            assert_eq!(moved, k % 2 == 0, "update {k}: actor");
            assert_eq!(agent.critic_target.params() != &target[..], k % 2 == 0);
            assert_eq!(losses.policy.is_some(), k % 2 == 0);
            let eps = &agent.work.target_eps;
            assert_eq!(eps.len(), agent.batch.size);
            assert!(eps.iter().all(|e| e.abs() <= noise.clip));
            assert!(
                eps.iter().any(|e| e.abs() == noise.clip),
                "sigma ≫ clip: some clip"
            );
        }
        let bad = DdpgConfig {
            policy_delay: 0,
            ..DdpgConfig::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("policy_delay"));
    }

    /// The learning rates fall linearly from the warm-up's end to the run's last
    /// step, to the configured fraction; without one they stay put.
    #[test]
    fn learning_rates_decay_linearly_to_the_end_fraction() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let config = DdpgConfig {
            off_policy: OffPolicyConfig {
                learning_starts: 100,
                batch_size: 4,
                lr_end_fraction: Some(0.1),
                ..DdpgConfig::default().off_policy
            },
            ..DdpgConfig::default()
        };
        let mut agent = Ddpg::new(config.clone(), 3, 1, (vec![-2.0], vec![2.0]), &mut rng).unwrap();
        for _ in 0..8 {
            agent.replay.push(Transition {
                obs: &[0.1, 0.2, 0.3],
                action: &[0.5],
                reward: -1.0,
                next_obs: &[0.2, 0.3, 0.4],
                terminated: false,
                truncated: false,
                next_mask: Mask::NONE,
            });
        }
        let (lr, critic_lr) = (config.actor_adam.lr, config.critic_adam.lr);
        let mut on = DdpgOn::<crate::sanity::Pendulum>(&mut agent, std::marker::PhantomData);
        // each optimiser falls from its own start by the same fraction
        for (step, fraction) in [(100, 1.0), (600, 0.55), (1100, 0.1), (5000, 0.1)] {
            on.learn(step, 1100, &mut rng).unwrap();
            assert!(
                (on.0.actor_opt.config.lr - fraction * lr).abs() < 1e-9,
                "step {step}"
            );
            assert!(
                (on.0.critic_opt.config.lr - fraction * critic_lr).abs() < 1e-9,
                "step {step}"
            );
        }
        on.0.config.off_policy.lr_end_fraction = None;
        on.learn(600, 1100, &mut rng).unwrap();
        assert_eq!(on.0.actor_opt.config.lr, lr);
        let mut bad = DdpgConfig::default();
        bad.off_policy.lr_end_fraction = Some(1.5);
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("lr_end_fraction"));
    }
}
