//! Quick learning checks: budgets far below the full protocol, thresholds no random
//! or broken learner reaches (a random policy scores about -1200 on Pendulum and
//! about 22 on CartPole).

use wisemove_backends::sanity::{run_sanity, SanityConfig, SanityRun, SanityTask};
use wisemove_backends::{DdpgConfig, DqnConfig, NoProgress};

fn quick(task: SanityTask, steps: usize, config: SanityConfig) -> f32 {
    wisemove_backends::nn::use_single_thread_matmul();
    let run = SanityRun {
        task,
        seed: 0,
        steps,
        config,
        checkpoint_dir: None,
        checkpoint_every: usize::MAX,
        resume: false,
    };
    run_sanity(&run, &mut NoProgress)
        .unwrap()
        .result
        .mean_return
}

#[test]
fn ddpg_learns_to_swing_up_pendulum() {
    let r = quick(
        SanityTask::Pendulum,
        PENDULUM_STEPS,
        SanityConfig::Ddpg(DdpgConfig::default()),
    );
    assert!(r >= PENDULUM_THRESHOLD, "mean return {r}");
}

#[test]
fn dqn_learns_to_balance_cartpole() {
    let r = quick(
        SanityTask::Cartpole,
        CARTPOLE_STEPS,
        SanityConfig::Dqn(DqnConfig::default()),
    );
    assert!(r >= CARTPOLE_THRESHOLD, "mean return {r}");
}

const PENDULUM_STEPS: usize = 8_000;
const PENDULUM_THRESHOLD: f32 = -500.0;
const CARTPOLE_STEPS: usize = 15_000;
const CARTPOLE_THRESHOLD: f32 = 150.0;
