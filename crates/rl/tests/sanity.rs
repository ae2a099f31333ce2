//! Learning checks. Quick ones: budgets far below the full protocol, thresholds no
//! random or broken learner reaches (a random policy scores about -1200 on Pendulum
//! and about 22 on CartPole). And the full protocol on a few seeds (`wisemove bench
//! convergence` runs ten): the default hyperparameters solve CartPole within 50,000
//! steps and Pendulum within 20,000.

use wisemove_rl::sanity::{run_sanity, SanityConfig, SanityRun, SanityTask};
use wisemove_rl::{DdpgConfig, DqnConfig, NoProgress};

fn run(task: SanityTask, seed: u64, steps: usize, config: SanityConfig) -> f32 {
    let run = SanityRun {
        task,
        seed,
        steps,
        config,
        checkpoint_dir: None,
        checkpoint_every: usize::MAX,
        resume: false,
    };
    run_sanity(&run, &NoProgress).unwrap().result.mean_return
}

#[test]
fn ddpg_learns_to_swing_up_pendulum() {
    let r = run(
        SanityTask::Pendulum,
        0,
        PENDULUM_STEPS,
        SanityConfig::Ddpg(DdpgConfig::default()),
    );
    assert!(r >= PENDULUM_THRESHOLD, "mean return {r}");
}

#[test]
fn dqn_learns_to_balance_cartpole() {
    let r = run(
        SanityTask::Cartpole,
        0,
        CARTPOLE_STEPS,
        SanityConfig::Dqn(DqnConfig::default()),
    );
    assert!(r >= CARTPOLE_THRESHOLD, "mean return {r}");
}

/// The full protocol on seeds `seeds`: every one solves.
fn solves(task: SanityTask, seeds: std::ops::Range<u64>) {
    for seed in seeds {
        let r = run(
            task,
            seed,
            task.default_steps(),
            SanityConfig::default_for(task),
        );
        assert!(
            r >= task.solved_return(),
            "{} seed {seed}: mean return {r}, threshold {}",
            task.name(),
            task.solved_return()
        );
    }
}

#[test]
fn dqn_solves_cartpole_within_50k_steps_on_three_seeds() {
    solves(SanityTask::Cartpole, 11..14);
}

#[test]
fn ddpg_solves_pendulum_within_20k_steps_on_three_seeds() {
    solves(SanityTask::Pendulum, 11..14);
}

const PENDULUM_STEPS: usize = 8_000;
const PENDULUM_THRESHOLD: f32 = -500.0;
const CARTPOLE_STEPS: usize = 15_000;
const CARTPOLE_THRESHOLD: f32 = 150.0;
