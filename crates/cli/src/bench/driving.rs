//! `wisemove bench driving`: one driving option's real training step per CPU
//! second (the Stop option: its environment with the rule monitors, the replay
//! buffer and one DDPG update per step with its default configuration), the
//! update's FLOP rate, and both as fractions of this core's FMA peak measured in
//! the same run. The protocol is `wisemove_experiments::bench::driving`.

use wisemove_experiments::bench;
use wisemove_options::{OptionKind, Profile};

use super::peak_text;

/// The speed target: twice the 2,950 steps/s that `train low` ran at before the
/// kernels were rewritten (docs/benchmark.md, "Training a driving option")
/// \[environment steps/s\].
pub const TARGET_STEPS_PER_SEC: f64 = 5_900.0;

pub fn run(json: bool, profile: Profile) -> anyhow::Result<()> {
    let b = bench::driving(OptionKind::Stop, profile)?;
    let t = b.throughput;
    let kernel_fraction = b.kernel.fraction_of_peak;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "profile": b.profile,
                "steps_per_sec": t.steps_per_sec,
                "wall_steps_per_sec": b.wall_steps_per_sec,
                "gflops": t.gflops,
                "peak_gflops": t.peak_gflops,
                "fraction_of_peak": t.fraction_of_peak(),
                "update_mflop": b.update_flops / 1e6,
                "kernel_gflops": b.kernel.gflops,
                "kernel_fraction_of_peak": kernel_fraction,
            })
        );
    } else {
        println!(
            "driving ({} option, {} profile, 82-entry observation, 64x64, batch 64, 1 update/step): {:.0} env steps/s per CPU second; target {TARGET_STEPS_PER_SEC:.0} ({:.2}x); wall clock {:.0} steps/s",
            b.option,
            b.profile,
            t.steps_per_sec,
            t.steps_per_sec / TARGET_STEPS_PER_SEC,
            b.wall_steps_per_sec,
        );
        println!(
            "  whole step: {:.2} MFLOP of products per update, {}",
            b.update_flops / 1e6,
            peak_text(&t)
        );
        match kernel_fraction {
            Some(f) => println!(
                "  kernel alone on the update's products: {:.1} GFLOP/s, {:.1} % of the peak (median of runs paired with the probe)",
                b.kernel.gflops,
                100.0 * f
            ),
            None => println!(
                "  kernel alone on the update's products: {:.1} GFLOP/s",
                b.kernel.gflops
            ),
        }
    }
    Ok(())
}
