//! Trained networks written as policy files (`wisemove_options::learned`): a DDPG
//! actor as an option's low-level policy, a DQN's Q network as the high-level
//! policy. The file format and the inference belong to the options crate; this is
//! where the trainer's networks meet it.

use std::path::Path;

use wisemove_options::learned::{
    write_policy, Activation, DenseMlp, LearnedLowLevel, PolicyError, PolicyMeta, FORMAT,
};
use wisemove_options::OptionKind;
use wisemove_rl::nn::{self, Mlp};
use wisemove_rl::{Ddpg, Dqn};

/// Why a trained network could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The network could not be read out of candle.
    #[error(transparent)]
    Train(#[from] wisemove_rl::TrainError),
    /// The network does not form a policy, or its file cannot be written.
    #[error(transparent)]
    Policy(#[from] PolicyError),
}

/// The policy file's name for a trainer activation.
fn file_activation(a: nn::Activation) -> Activation {
    match a {
        nn::Activation::Relu => Activation::Relu,
        nn::Activation::Tanh => Activation::Tanh,
        nn::Activation::Identity => Activation::Identity,
    }
}

/// A copy of a candle [`Mlp`]'s weights for inference.
pub fn dense_mlp(
    mlp: &Mlp,
    hidden: nn::Activation,
    output: nn::Activation,
) -> Result<DenseMlp, ExportError> {
    let mut tensors = Vec::new();
    mlp.export("net", &mut tensors)?;
    let mut it = tensors.into_iter();
    let mut pairs = Vec::new();
    while let (Some(w), Some(b)) = (it.next(), it.next()) {
        pairs.push((w, b));
    }
    DenseMlp::from_tensors(pairs, file_activation(hidden), file_activation(output))
        .map_err(|reason| ExportError::Train(wisemove_rl::TrainError::Config(reason)))
}

/// Writes `net` as a policy file of `algorithm` (for `option`, if a low-level one).
fn export(
    mlp: &Mlp,
    output: nn::Activation,
    algorithm: &str,
    option: Option<OptionKind>,
    path: &Path,
) -> Result<(), ExportError> {
    let net = dense_mlp(mlp, nn::Activation::Relu, output)?;
    let meta = PolicyMeta {
        format: FORMAT.into(),
        algorithm: algorithm.into(),
        option: option.map(|k| k.name().into()),
        obs_dim: net.input_len(),
        out_dim: net.output_len(),
        hidden_activation: Activation::Relu,
        output_activation: file_activation(output),
    };
    Ok(write_policy(path, &meta, &net)?)
}

/// A trained DDPG agent's actor as `kind`'s low-level policy, in memory: what its
/// policy file ([`export_ddpg_policy`]) would load as.
pub fn ddpg_low_level(agent: &Ddpg, kind: OptionKind) -> Result<LearnedLowLevel, ExportError> {
    let net = dense_mlp(&agent.actor, nn::Activation::Relu, nn::Activation::Tanh)?;
    Ok(LearnedLowLevel::new(kind, net))
}

/// Writes a trained DDPG agent's actor as `kind`'s low-level policy file.
pub fn export_ddpg_policy(agent: &Ddpg, kind: OptionKind, path: &Path) -> Result<(), ExportError> {
    export(&agent.actor, nn::Activation::Tanh, "ddpg", Some(kind), path)
}

/// Writes a trained DQN agent's Q network as a high-level policy file.
pub fn export_dqn_policy(agent: &Dqn, path: &Path) -> Result<(), ExportError> {
    export(&agent.q, nn::Activation::Identity, "dqn", None, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use wisemove_options::learned::STACK_WIDTH;
    use wisemove_options::OPTION_OBS_LEN;

    #[test]
    fn the_hand_written_forward_equals_candles() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for (sizes, out) in [
            (vec![OPTION_OBS_LEN, 16, 8, 2], nn::Activation::Tanh),
            (vec![7, 5, 3], nn::Activation::Identity),
            // wider than STACK_WIDTH: the heap-buffer path
            (vec![STACK_WIDTH + 20, 9, 2], nn::Activation::Identity),
        ] {
            let mlp = Mlp::new(&sizes, nn::Activation::Relu, out, None, &mut rng).unwrap();
            let dense = dense_mlp(&mlp, nn::Activation::Relu, out).unwrap();
            for _ in 0..20 {
                let x: Vec<f32> = (0..sizes[0]).map(|_| rng.random_range(-1.0..1.0)).collect();
                let want = mlp.forward_one(&x).unwrap();
                let got = dense.forward(&x);
                assert_eq!(got.len(), want.len());
                for (g, w) in got.iter().zip(&want) {
                    assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
                }
            }
        }
    }
}
