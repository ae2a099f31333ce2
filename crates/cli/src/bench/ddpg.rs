//! `wisemove bench ddpg`: environment steps per second of DDPG on Pendulum with one
//! gradient step per environment step (hidden 64×64, batch 64), on one thread.
//! Only the learning phase is timed (after the random warm-up).

use std::time::Instant;

use wisemove_backends::sanity::Pendulum;
use wisemove_backends::{train_ddpg, DdpgConfig, Progress, RunOptions};

/// The target of DESIGN §7 [environment steps/s].
pub const TARGET_STEPS_PER_SEC: f64 = 2_000.0;
/// Random warm-up steps before timing starts.
const WARMUP: usize = 1_000;
/// Timed learning steps.
const TIMED: usize = 5_000;

struct Clock {
    start_at: usize,
    start: Option<Instant>,
}

impl Progress for Clock {
    fn on_step(&mut self, step: usize, _total: usize) {
        if step == self.start_at {
            self.start = Some(Instant::now());
        }
    }
}

/// Run the benchmark; returns steps per second.
pub fn measure() -> anyhow::Result<f64> {
    let config = DdpgConfig {
        hidden: vec![64, 64],
        batch_size: 64,
        gradient_steps: 1,
        warmup_steps: WARMUP,
        ..DdpgConfig::default()
    };
    let opts = RunOptions {
        total_steps: WARMUP + TIMED,
        seed: 0,
        ..RunOptions::default()
    };
    let mut clock = Clock {
        start_at: WARMUP,
        start: None,
    };
    train_ddpg(&mut Pendulum::new(), &config, &opts, false, &mut clock)?;
    let elapsed = clock
        .start
        .map(|s| s.elapsed().as_secs_f64())
        .unwrap_or(f64::NAN);
    Ok(TIMED as f64 / elapsed)
}

pub fn run(json: bool) -> anyhow::Result<()> {
    let sps = measure()?;
    if json {
        println!("{}", serde_json::json!({ "steps_per_sec": sps }));
    } else {
        println!(
            "ddpg (pendulum, 64x64, batch 64, 1 update/step): {sps:.0} env steps/s; target {TARGET_STEPS_PER_SEC:.0} ({:.2}x)",
            sps / TARGET_STEPS_PER_SEC
        );
    }
    Ok(())
}
