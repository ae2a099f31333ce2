//! `wisemove bench ddpg`: environment steps per second of DDPG on Pendulum with one
//! gradient step per environment step (hidden 64×64, batch 64), on one thread.
//! Only the learning phase is timed (after the random warm-up).
//!
//! Measured on the shared 2-core development machine (Xeon with AVX-512): 2,447
//! steps/s with candle autograd (wall clock); about 10,000 per CPU second with the
//! hand-written passes of `wisemove_rl::nn` (`docs/learners.md`).

use wisemove_rl::sanity::Pendulum;
use wisemove_rl::{train_ddpg, DdpgConfig, OffPolicyConfig, TrainSettings};

use wisemove_rl::speed::{Rates, StepClock, Throughput};

use super::{learner_json, peak_text};

/// The speed target (docs/architecture.md, Targets) [environment steps/s].
pub const TARGET_STEPS_PER_SEC: f64 = 5_000.0;
/// Random warm-up steps before timing starts.
const WARMUP: usize = 1_000;
/// Timed learning steps.
const TIMED: usize = 10_000;

/// Run the benchmark: the rates and the update's FLOP rate next to the peak.
pub fn measure() -> anyhow::Result<(Rates, Throughput)> {
    let config = DdpgConfig {
        hidden: vec![64, 64],
        off_policy: OffPolicyConfig {
            batch_size: 64,
            gradient_steps: 1,
            learning_starts: WARMUP,
            ..DdpgConfig::default().off_policy
        },
        ..DdpgConfig::default()
    };
    let opts = TrainSettings {
        total_steps: WARMUP + TIMED,
        seed: 0,
        ..TrainSettings::default()
    };
    let clock = StepClock::new(WARMUP);
    let trained = train_ddpg(&mut Pendulum::new(), &config, &opts, false, &clock)?;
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
            "ddpg (pendulum, 64x64, batch 64, 1 update/step): {:.0} env steps/s per CPU second; target {TARGET_STEPS_PER_SEC:.0} ({:.2}x); wall clock {:.0} steps/s, {:.0}% of a core",
            r.cpu,
            r.cpu / TARGET_STEPS_PER_SEC,
            r.wall,
            100.0 * r.core_share
        );
        println!("  update: {}", peak_text(&t));
    }
    Ok(())
}
