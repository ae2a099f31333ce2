//! The protocol of `wisemove bench driving`: one driving option's real training
//! step (its environment with the rule monitors, the replay buffer, one DDPG update
//! per step with the option's default hyperparameters), timed on the benchmark
//! thread's CPU clock after the random warm-up, with the update's FLOP rate and
//! the fraction of this core's FMA peak ([`wisemove_rl::speed`]) measured in the
//! same run.

use wisemove_options::{OptionEnv, OptionKind, OptionLibrary, OptionParams, Profile};
use wisemove_rl::speed::{self, StepClock, Throughput};
use wisemove_rl::{train_ddpg, TrainError, TrainSettings};

use crate::driving::OptionContinuousEnv;
use crate::runs::option_ddpg_config;

/// Timed learning steps of [`driving`].
pub const DRIVING_TIMED_STEPS: usize = 6_000;

/// The figures of [`driving`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivingBench {
    /// The option trained.
    pub option: OptionKind,
    /// The training profile of its reward.
    pub profile: Profile,
    /// Steps per CPU second, the update's FLOP rate and the peak.
    pub throughput: Throughput,
    /// Steps per wall-clock second (counts the time the thread waited for a core).
    pub wall_steps_per_sec: f64,
    /// The floating-point operations of one update's products.
    pub update_flops: f64,
    /// The dense kernel alone on the update's big products, next to the peak
    /// ([`speed::kernel_vs_peak`]).
    pub kernel: speed::KernelFigures,
}

/// Train `option` under `profile` with its default DDPG configuration (seed 0, no
/// checkpoints) for its warm-up and [`DRIVING_TIMED_STEPS`] learning steps, timing
/// the learning steps.
pub fn driving(option: OptionKind, profile: Profile) -> Result<DrivingBench, TrainError> {
    let config = option_ddpg_config(option);
    let env_error = |e: &dyn std::fmt::Display| {
        TrainError::Config(format!("option environment of {option}: {e}"))
    };
    let library = OptionLibrary::new(OptionParams::default(), true)
        .map_err(|e| env_error(&e))?
        .with_profile(profile);
    let env =
        OptionEnv::with_library(option, Default::default(), library).map_err(|e| env_error(&e))?;
    let mut task = OptionContinuousEnv::new(env);
    let warmup = config.off_policy.learning_starts;
    let opts = TrainSettings {
        total_steps: warmup + DRIVING_TIMED_STEPS,
        seed: 0,
        ..TrainSettings::default()
    };
    let clock = StepClock::new(warmup);
    let trained = train_ddpg(&mut task, &config, &opts, false, &clock)?;
    let rates = clock
        .rates(DRIVING_TIMED_STEPS)
        .map_err(|e| TrainError::Config(e.to_string()))?;
    let update_flops = trained.agent.update_flops();
    let flops_per_step = update_flops * config.off_policy.gradient_steps as f64;
    Ok(DrivingBench {
        option,
        profile,
        throughput: Throughput::measure_peak(rates.cpu, flops_per_step),
        wall_steps_per_sec: rates.wall,
        update_flops,
        kernel: speed::kernel_vs_peak(),
    })
}
