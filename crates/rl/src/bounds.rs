//! Checks of learner configurations beyond each config's own `validate`: every
//! hyperparameter in its mathematical range (Adam's betas, the noise scale, at
//! least one gradient step) and every size within what the machine can hold.
//!
//! Sizes are bounded by the memory budget of [`wisemove_host::memory`]. Estimates count the
//! networks with their targets, Adam moments and gradients, one minibatch's
//! activations, and the replay buffer when full; a configuration over the budget is
//! refused before any allocation, naming the field that asks for the memory.
//! Running out of memory halfway through a run (the allocator aborts, exit code
//! 134, no clean checkpoint) is what this prevents.

use wisemove_host::memory::check_memory;

use crate::ddpg::DdpgConfig;
use crate::dqn::DqnConfig;
use crate::error::TrainError;
use crate::nn::AdamConfig;
use crate::noise::NoiseConfig;

/// Weights and biases of an MLP `input → hidden… → output`.
fn mlp_params(input: usize, hidden: &[usize], output: usize) -> f64 {
    let mut widths = vec![input as f64];
    widths.extend(hidden.iter().map(|&h| h as f64));
    widths.push(output as f64);
    widths.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
}

/// Copies of every parameter held while learning: the network, its target, Adam's
/// two moments and the gradient.
const PARAM_COPIES: f64 = 5.0;
/// Copies of every activation of a minibatch (forward values, backward gradients
/// and the backward pass's scratch buffers).
const ACTIVATION_COPIES: f64 = 6.0;
const F32: f64 = 4.0;

fn bad(prefix: &str, field: &str, why: String) -> TrainError {
    TrainError::Config(format!("{prefix}.{field}: {why}"))
}

/// Adam's hyperparameters in range: `lr` and `eps` positive and finite, `beta1`
/// and `beta2` in [0, 1), `max_grad_norm` positive if given.
pub fn check_adam(prefix: &str, adam: &AdamConfig) -> Result<(), TrainError> {
    let positive = |v: f32| v.is_finite() && v > 0.0;
    if !positive(adam.lr) {
        return Err(bad(
            prefix,
            "lr",
            format!("must be positive, got {}", adam.lr),
        ));
    }
    for (field, v) in [("beta1", adam.beta1), ("beta2", adam.beta2)] {
        if !(0.0..1.0).contains(&v) {
            return Err(bad(prefix, field, format!("must be in [0, 1), got {v}")));
        }
    }
    if !positive(adam.eps) {
        return Err(bad(
            prefix,
            "eps",
            format!("must be positive, got {}", adam.eps),
        ));
    }
    if let Some(n) = adam.max_grad_norm {
        if !positive(n) {
            return Err(bad(
                prefix,
                "max_grad_norm",
                format!("must be positive (or null for none), got {n}"),
            ));
        }
    }
    Ok(())
}

/// The noise's scale non-negative and finite, its rate and time step positive.
pub fn check_noise(prefix: &str, noise: &NoiseConfig) -> Result<(), TrainError> {
    let sigma = match *noise {
        NoiseConfig::Gaussian { sigma } => sigma,
        NoiseConfig::OrnsteinUhlenbeck { sigma, theta, dt } => {
            if !(theta.is_finite() && theta >= 0.0) {
                return Err(bad(prefix, "theta", format!("must be ≥ 0, got {theta}")));
            }
            if !(dt.is_finite() && dt > 0.0) {
                return Err(bad(prefix, "dt", format!("must be positive, got {dt}")));
            }
            sigma
        }
    };
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(bad(prefix, "sigma", format!("must be ≥ 0, got {sigma}")));
    }
    Ok(())
}

/// Everything of a DDPG configuration [`DdpgConfig::validate`] leaves out, for an
/// environment with `obs_dim` observations and `act_dim` actions; `budget` is the
/// memory budget in bytes ([`wisemove_host::memory::memory_budget`] on the command line).
pub fn check_ddpg(
    c: &DdpgConfig,
    obs_dim: usize,
    act_dim: usize,
    budget: u64,
) -> Result<(), TrainError> {
    c.validate()?;
    check_adam("ddpg.actor_adam", &c.actor_adam)?;
    check_adam("ddpg.critic_adam", &c.critic_adam)?;
    check_noise("ddpg.noise", &c.noise)?;
    if c.off_policy.gradient_steps == 0 {
        return Err(bad("ddpg", "gradient_steps", "must be at least 1".into()));
    }
    let params =
        mlp_params(obs_dim, &c.hidden, act_dim) + mlp_params(obs_dim + act_dim, &c.hidden, 1);
    let widths: f64 = c.hidden.iter().map(|&h| h as f64).sum::<f64>() * 2.0;
    sizes(
        "ddpg",
        Sizes {
            hidden: &c.hidden,
            params,
            batch_size: c.off_policy.batch_size,
            per_sample: (widths + (2 * obs_dim + act_dim) as f64) * ACTIVATION_COPIES,
            buffer_size: c.off_policy.buffer_size,
            per_transition: (2 * obs_dim + act_dim + 2) as f64,
        },
        budget,
    )
}

/// Everything of a DQN configuration [`DqnConfig::validate`] leaves out, for an
/// environment with `obs_dim` observations and `actions` discrete actions.
pub fn check_dqn(
    c: &DqnConfig,
    obs_dim: usize,
    actions: usize,
    budget: u64,
) -> Result<(), TrainError> {
    c.validate()?;
    check_adam("dqn.adam", &c.adam)?;
    if c.off_policy.gradient_steps == 0 {
        return Err(bad("dqn", "gradient_steps", "must be at least 1".into()));
    }
    let widths: f64 = c.hidden.iter().map(|&h| h as f64).sum::<f64>() * 2.0;
    sizes(
        "dqn",
        Sizes {
            hidden: &c.hidden,
            params: mlp_params(obs_dim, &c.hidden, actions),
            batch_size: c.off_policy.batch_size,
            per_sample: (widths + (2 * obs_dim + actions) as f64) * ACTIVATION_COPIES,
            buffer_size: c.off_policy.buffer_size,
            per_transition: (2 * obs_dim + 4) as f64,
        },
        budget,
    )
}

/// The sizes of a configuration, in f32 values.
struct Sizes<'a> {
    hidden: &'a [usize],
    /// Parameters of all networks (one copy).
    params: f64,
    batch_size: usize,
    /// Values per minibatch sample, all copies.
    per_sample: f64,
    buffer_size: usize,
    /// Values per stored transition.
    per_transition: f64,
}

fn sizes(prefix: &str, s: Sizes<'_>, budget: u64) -> Result<(), TrainError> {
    let name = |f: &str| format!("{prefix}.{f}");
    let networks = s.params * PARAM_COPIES * F32;
    let batch = s.batch_size as f64 * s.per_sample * F32;
    let replay = s.buffer_size as f64 * s.per_transition * F32;
    let config = |e: String| TrainError::Config(e);
    check_memory(
        &name("hidden"),
        &format!("{:?}", s.hidden),
        networks,
        budget,
    )
    .map_err(config)?;
    check_memory(
        &name("batch_size"),
        &s.batch_size.to_string(),
        batch,
        budget,
    )
    .map_err(config)?;
    check_memory(
        &name("buffer_size"),
        &s.buffer_size.to_string(),
        replay,
        budget,
    )
    .map_err(config)?;
    check_memory(
        &format!("{prefix} (hidden, batch_size and buffer_size together)"),
        "the configuration",
        networks + batch + replay,
        budget,
    )
    .map_err(config)?;
    if s.batch_size > s.buffer_size {
        return Err(TrainError::Config(format!(
            "{prefix}.batch_size: {} is larger than buffer_size {}: no minibatch could ever be drawn",
            s.batch_size, s.buffer_size
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GB: u64 = 1 << 30;

    fn ddpg(json: &str) -> Result<(), String> {
        let c: DdpgConfig = serde_json::from_str(json).map_err(|e| e.to_string())?;
        check_ddpg(&c, 82, 2, 8 * GB).map_err(|e| e.to_string())
    }

    fn dqn(json: &str) -> Result<(), String> {
        let c: DqnConfig = serde_json::from_str(json).map_err(|e| e.to_string())?;
        check_dqn(&c, 82, 5, 8 * GB).map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_pass_and_every_bad_value_names_its_field() {
        ddpg("{}").unwrap();
        dqn("{}").unwrap();
        for (json, field) in [
            (
                r#"{"noise": {"kind": "gaussian", "sigma": -1}}"#,
                "ddpg.noise.sigma",
            ),
            (r#"{"actor_adam": {"beta1": 1.5}}"#, "ddpg.actor_adam.beta1"),
            (
                r#"{"critic_adam": {"beta2": 1.0}}"#,
                "ddpg.critic_adam.beta2",
            ),
            (r#"{"gradient_steps": 0}"#, "ddpg.gradient_steps"),
            (r#"{"hidden": [100000, 100000]}"#, "ddpg.hidden"),
            (r#"{"batch_size": 1000000000}"#, "ddpg.batch_size"),
            (r#"{"buffer_size": 10000000000}"#, "ddpg.buffer_size"),
            (
                r#"{"batch_size": 200, "buffer_size": 100}"#,
                "ddpg.batch_size",
            ),
        ] {
            let e = ddpg(json).unwrap_err();
            assert!(e.contains(field), "{json}: {e}");
        }
        for (json, field) in [
            (r#"{"adam": {"beta1": 1.5}}"#, "dqn.adam.beta1"),
            (r#"{"gradient_steps": 0}"#, "dqn.gradient_steps"),
            (r#"{"hidden": [100000, 100000]}"#, "dqn.hidden"),
            (r#"{"batch_size": 1000000000}"#, "dqn.batch_size"),
        ] {
            let e = dqn(json).unwrap_err();
            assert!(e.contains(field), "{json}: {e}");
        }
    }

    #[test]
    fn a_partial_adam_object_takes_the_defaults_for_the_rest() {
        let c: DdpgConfig = serde_json::from_str(r#"{"actor_adam": {"lr": 0.0005}}"#).unwrap();
        assert_eq!(c.actor_adam.lr, 0.0005);
        assert_eq!(c.actor_adam.beta1, AdamConfig::default().beta1);
        assert!(
            serde_json::from_str::<DdpgConfig>(r#"{"actor_adam": {"lr": 1, "b": 2}}"#).is_err()
        );
    }
}
