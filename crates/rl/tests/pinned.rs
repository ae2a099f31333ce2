//! Pinned numbers of the learners on the sanity tasks: short DDPG (Pendulum) and DQN
//! (CartPole) trainings must end with exactly the parameters they had when the
//! kernels were rewritten for speed (the driving trainings are pinned in
//! `crates/experiments/tests/pinned.rs`). Any change of the arithmetic order in the
//! passes, the kernels or the optimiser changes a checksum and fails the test.

use wisemove_rl::sanity::{CartPole, Pendulum};
use wisemove_rl::{
    train_ddpg, train_dqn, DdpgConfig, DqnConfig, NoProgress, OffPolicyConfig, TrainSettings,
};

fn checksum(params: &[&[f32]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in params.iter().flat_map(|p| p.iter()) {
        for b in x.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn opts(steps: usize, seed: u64) -> TrainSettings {
    TrainSettings {
        total_steps: steps,
        seed,
        ..TrainSettings::default()
    }
}

#[test]
fn ddpg_on_pendulum_keeps_its_parameters() {
    let config = DdpgConfig {
        off_policy: OffPolicyConfig {
            learning_starts: 300,
            ..DdpgConfig::default().off_policy
        },
        ..DdpgConfig::default()
    };
    let t = train_ddpg(
        &mut Pendulum::new(),
        &config,
        &opts(1_000, 7),
        false,
        &NoProgress,
    )
    .expect("training");
    let sum = checksum(&[t.agent.actor.params(), t.agent.critic.params()]);
    assert_eq!(sum, 0xc83848d68c5cf747, "got {sum:#018x}");
}

#[test]
fn dqn_on_cartpole_keeps_its_parameters() {
    let config = DqnConfig {
        off_policy: OffPolicyConfig {
            learning_starts: 200,
            ..DqnConfig::default().off_policy
        },
        ..DqnConfig::default()
    };
    let t = train_dqn(
        &mut CartPole::new(),
        &config,
        &opts(1_500, 7),
        false,
        &NoProgress,
    )
    .expect("training");
    let sum = checksum(&[t.agent.q.params()]);
    assert_eq!(sum, 0x9b29bf164a6f865d, "got {sum:#018x}");
}
