//! Pinned numbers: short DDPG trainings of an option, with the option's defaults and
//! with odd sizes (every kernel tail, twin critics, target smoothing), must end with
//! exactly the tensors they had when the kernels were rewritten for speed. A change
//! of the arithmetic order anywhere in the update (kernel blocking, fused passes,
//! Adam, soft updates) changes these checksums and fails the test; a deliberate
//! change of the numbers must re-pin them and say so.

use wisemove_experiments::driving::OptionContinuousEnv;
use wisemove_experiments::runs::option_ddpg_config;
use wisemove_host::checksum::fnv1a_chunks;
use wisemove_options::{OptionEnv, OptionKind, OptionParams};
use wisemove_rl::ddpg::TargetNoise;
use wisemove_rl::{train_ddpg, DdpgConfig, NoProgress, OffPolicyConfig, TrainSettings};

/// FNV-1a of the bits of actor and critic parameters after `steps` steps.
fn trained_checksum(config: &DdpgConfig, steps: usize, seed: u64) -> u64 {
    let env = OptionEnv::new(
        OptionKind::Stop,
        Default::default(),
        OptionParams::default(),
        true,
    )
    .expect("Stop's environment");
    let mut task = OptionContinuousEnv::new(env);
    let opts = TrainSettings {
        total_steps: steps,
        seed,
        ..TrainSettings::default()
    };
    let t = train_ddpg(&mut task, config, &opts, false, &NoProgress).expect("training");
    let bytes: Vec<u8> = t
        .agent
        .actor
        .params()
        .iter()
        .chain(t.agent.critic.params())
        .flat_map(|x| x.to_bits().to_le_bytes())
        .collect();
    fnv1a_chunks([&bytes[..]])
}

#[test]
fn stop_with_its_defaults_keeps_its_tensors() {
    // 1,000 random warm-up steps, then 600 updates of the default 64×64 networks
    // on batches of 64 over the 82-entry observation
    let sum = trained_checksum(&option_ddpg_config(OptionKind::Stop), 1_600, 3);
    assert_eq!(sum, 0x8f5021e6ca81c90a, "got {sum:#018x}");
}

#[test]
fn odd_sizes_twin_critics_and_smoothing_keep_their_tensors() {
    let config = DdpgConfig {
        hidden: vec![37, 21],
        twin_critics: true,
        policy_delay: 2,
        target_noise: Some(TargetNoise {
            sigma: 0.2,
            clip: 0.5,
        }),
        off_policy: OffPolicyConfig {
            batch_size: 13,
            learning_starts: 200,
            ..DdpgConfig::default().off_policy
        },
        ..option_ddpg_config(OptionKind::Stop)
    };
    let sum = trained_checksum(&config, 700, 4);
    assert_eq!(sum, 0x3eb4ad367b0c3bdd, "got {sum:#018x}");
}
