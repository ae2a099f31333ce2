//! `wisemove bench shield`: milliseconds of shield work per decision on one core,
//! with the default shield (8 copies × 30 steps per option, the action check's 4
//! copies × 20 steps per world step) over the all-programmed hierarchy, in scenes
//! that start with six other vehicles. A decision's shield work is its option check
//! plus the action checks of every step of the option it starts; decisions are
//! those of whole shielded episodes (seeds 0, 1, ...). Only the shield is timed;
//! the report adds what building the world copies of the prediction model
//! (`--model`, default `believed`) costs of each decision.
//!
//! "On one core": CPU time of the measuring thread where Linux tells it (see
//! `bench world`), wall-clock time otherwise.

use std::cell::Cell;
use std::hint::black_box;
use std::time::Duration;

use wisemove_options::{execute_option_guarded, OptionShieldParams};
use wisemove_planning::OptionShield;

use wisemove_rl::speed::timed;
use wisemove_worlds::PredictionModel;

/// The project's speed target: milliseconds per decision at most.
const TARGET_MS: f64 = 20.0;
/// Shield time to measure at least.
const BUDGET: Duration = Duration::from_secs(4);
/// Decisions to measure at least.
const MIN_DECISIONS: u32 = 20;

pub fn run(json: bool, model: PredictionModel) -> anyhow::Result<()> {
    let (hierarchy, mut world) = super::programmed_in_full_traffic()?;
    let params = OptionShieldParams {
        model,
        ..OptionShieldParams::default()
    };
    let mut shield = OptionShield::new(params, hierarchy.options())?;
    let mut states = Vec::new();
    let (mut decisions, mut steps, mut vetoes, mut brakes) = (0u32, 0u64, 0u32, 0u32);
    let (mut option_time, mut worst) = (Duration::ZERO, Duration::ZERO);
    let action_time = Cell::new(Duration::ZERO);
    let mut seed = 0;
    let total = |option: Duration, action: Duration| option + action;
    while total(option_time, action_time.get()) < BUDGET || decisions < MIN_DECISIONS {
        world.reset(seed);
        shield.seed(seed);
        while !world.is_over() {
            let available = hierarchy.available(&world);
            super::keep_state(&mut states, &world, decisions);
            let (check, spent, _) = timed(|| shield.check(&hierarchy, &world, available));
            let check = black_box(check?);
            option_time += spent;
            vetoes += u32::from(!check.vetoed.is_empty());
            let kind = hierarchy
                .high
                .choose(&world, check.allowed, world.observation().as_slice());
            let before = action_time.get();
            let exec = execute_option_guarded(
                &hierarchy,
                &mut world,
                kind,
                |w, a| {
                    let (r, spent, _) = timed(|| shield.guard_action(&hierarchy, w, kind, a));
                    action_time.set(action_time.get() + spent);
                    let (a, braked) = r?;
                    brakes += u32::from(braked);
                    Ok(a)
                },
                |_, _| {},
            )?;
            worst = worst.max(spent + (action_time.get() - before));
            steps += u64::from(exec.steps);
            decisions += 1;
        }
        seed += 1;
    }
    let per = |d: Duration| d.as_secs_f64() * 1e3 / f64::from(decisions);
    let ms = per(option_time) + per(action_time.get());
    let copies = shield.predictor().copies_made() as f64 / f64::from(decisions);
    let copy_ms = super::copy_cost(&states, model).as_secs_f64() * 1e3 * copies;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "ms_per_decision": ms,
                "option_check_ms": per(option_time),
                "action_check_ms_per_step": action_time.get().as_secs_f64() * 1e3 / steps.max(1) as f64,
                "model": model,
                "copy_ms_per_decision": copy_ms,
            })
        );
    } else {
        println!(
            "shield per decision: {ms:.2} ms per CPU (target ≤ {TARGET_MS:.0} ms, ratio {:.2}): option check {:.2} ms, action checks {:.2} ms ({:.3} ms per step, {:.1} steps per decision); slowest decision {:.2} ms; {decisions} decisions in {seed} episodes, a veto at {:.1}% of them, braking at {:.2}% of steps",
            ms / TARGET_MS,
            per(option_time),
            per(action_time.get()),
            action_time.get().as_secs_f64() * 1e3 / steps.max(1) as f64,
            steps as f64 / f64::from(decisions),
            worst.as_secs_f64() * 1e3,
            100.0 * f64::from(vetoes) / f64::from(decisions),
            100.0 * f64::from(brakes) / steps.max(1) as f64,
        );
        println!(
            "{model} model: building its {copies:.0} world copies per decision takes {copy_ms:.3} ms, {:.1}% of the decision's CPU time (target ≤ 10%)",
            100.0 * copy_ms / ms
        );
    }
    Ok(())
}
