//! `wisemove bench dqn`: environment steps per second of DQN on CartPole with one
//! gradient step per environment step (hidden 64×64, batch 64, double DQN, Huber
//! loss, soft target update every step), on one thread. Only the learning phase is
//! timed (after `learning_starts`).

use wisemove_rl::sanity::CartPole;
use wisemove_rl::{train_dqn, DqnConfig, OffPolicyConfig, TrainSettings};

use wisemove_rl::speed::{Rates, StepClock, Throughput};

use super::{learner_json, peak_text};

/// The speed target (docs/architecture.md, Targets) [environment steps/s].
pub const TARGET_STEPS_PER_SEC: f64 = 8_000.0;
/// Steps before learning starts (not timed).
const WARMUP: usize = 1_000;
/// Timed learning steps.
const TIMED: usize = 20_000;

/// Run the benchmark: the rates and the update's FLOP rate next to the peak.
pub fn measure() -> anyhow::Result<(Rates, Throughput)> {
    let config = DqnConfig {
        hidden: vec![64, 64],
        train_freq: 1,
        target_update_interval: 1,
        off_policy: OffPolicyConfig {
            batch_size: 64,
            gradient_steps: 1,
            learning_starts: WARMUP,
            ..DqnConfig::default().off_policy
        },
        ..DqnConfig::default()
    };
    let opts = TrainSettings {
        total_steps: WARMUP + TIMED,
        seed: 0,
        ..TrainSettings::default()
    };
    let clock = StepClock::new(WARMUP);
    let trained = train_dqn(&mut CartPole::new(), &config, &opts, false, &clock)?;
    let r = clock.rates(TIMED)?;
    let t = Throughput::measure_peak(r.cpu, trained.agent.update_flops());
    Ok((r, t))
}

pub fn run(json: bool) -> anyhow::Result<()> {
    let (r, t) = measure()?;
    if json {
        println!("{}", learner_json(&r, &t));
    } else {
        println!(
            "dqn (cartpole, 64x64, batch 64, 1 update/step): {:.0} env steps/s per CPU second; target {TARGET_STEPS_PER_SEC:.0} ({:.2}x); wall clock {:.0} steps/s, {:.0}% of a core",
            r.cpu,
            r.cpu / TARGET_STEPS_PER_SEC,
            r.wall,
            100.0 * r.core_share
        );
        println!("  update: {}", peak_text(&t));
    }
    Ok(())
}
