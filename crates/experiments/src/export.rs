//! Trained networks written as policy files (`wisemove_policy`): a DDPG actor as an
//! option's low-level policy, a DQN's Q network as the high-level policy. The file
//! format and the inference forward pass belong to `wisemove_policy`, what a policy
//! means in a hierarchy to `wisemove_options::learned`; this is where the trainer's
//! networks ([`wisemove_rl::nn::Mlp::to_dense`]) meet them.

use std::path::Path;

use wisemove_options::learned::LearnedLowLevel;
use wisemove_options::OptionKind;
use wisemove_policy::{write_policy, PolicyError, PolicyMeta};
use wisemove_rl::nn::Mlp;
use wisemove_rl::{Ddpg, Dqn};

/// Writes `mlp` as a policy file of `algorithm` (for `option`, if a low-level one).
fn export(
    mlp: &Mlp,
    algorithm: &str,
    option: Option<OptionKind>,
    path: &Path,
) -> Result<(), PolicyError> {
    let net = mlp.to_dense();
    let meta = PolicyMeta::of(&net, algorithm, option.map(OptionKind::name));
    write_policy(path, &meta, &net)
}

/// A trained DDPG agent's actor as `kind`'s low-level policy, in memory: what its
/// policy file ([`export_ddpg_policy`]) would load as.
pub fn ddpg_low_level(agent: &Ddpg, kind: OptionKind) -> LearnedLowLevel {
    LearnedLowLevel::new(kind, agent.actor.to_dense())
}

/// Writes a trained DDPG agent's actor as `kind`'s low-level policy file.
pub fn export_ddpg_policy(agent: &Ddpg, kind: OptionKind, path: &Path) -> Result<(), PolicyError> {
    export(&agent.actor, "ddpg", Some(kind), path)
}

/// Writes a trained DQN agent's Q network as a high-level policy file.
pub fn export_dqn_policy(agent: &Dqn, path: &Path) -> Result<(), PolicyError> {
    export(&agent.q, "dqn", None, path)
}
