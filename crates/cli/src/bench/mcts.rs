//! `wisemove bench mcts`: milliseconds per MCTS decision with 100 iterations (depth
//! 5, exploration 1.4: the hierarchy file's defaults) on one core, in scenes that
//! start with six other vehicles, over the all-programmed hierarchy of
//! `configs/programmed.json`. Decisions are those of whole planned episodes
//! (seeds 0, 1, ...), each episode driven by the planner's choices; only the
//! searches are timed. The human report also says how often the search chose what
//! the high-level policy would have, and what building the world copies of the
//! prediction model (`--model`, default `believed`) costs of each decision.
//!
//! "On one core": CPU time of the measuring thread where Linux tells it (see
//! `bench world`), wall-clock time otherwise.

use std::hint::black_box;
use std::time::Duration;

use wisemove_options::execute_option;
use wisemove_planning::{Mcts, MctsParams};

use wisemove_rl::speed::timed;
use wisemove_worlds::PredictionModel;

/// The project's speed target: milliseconds per decision at most.
const TARGET_MS: f64 = 20.0;
/// Iterations per decision.
const ITERATIONS: u32 = 100;
/// Search time to measure at least.
const BUDGET: Duration = Duration::from_secs(4);
/// Decisions to measure at least.
const MIN_DECISIONS: u32 = 20;

pub fn run(json: bool, model: PredictionModel) -> anyhow::Result<()> {
    let (hierarchy, mut world) = super::programmed_in_full_traffic()?;
    let mut mcts = Mcts::new(MctsParams {
        iterations: ITERATIONS,
        model,
        ..MctsParams::default()
    })?;
    let mut states = Vec::new();
    let (mut decisions, mut executions, mut others, mut episodes) = (0u32, 0u64, 0u64, 0u64);
    let mut agree = 0u32;
    let (mut cpu, mut wall, mut worst) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let mut seed = 0;
    while wall < BUDGET || decisions < MIN_DECISIONS {
        world.reset(seed);
        mcts.seed(seed);
        episodes += 1;
        while !world.is_over() && (wall < BUDGET || decisions < MIN_DECISIONS) {
            let available = hierarchy.available(&world);
            super::keep_state(&mut states, &world, decisions);
            let (r, spent, dt) = timed(|| black_box(mcts.search(&hierarchy, &world, available)));
            let r = r?;
            wall += dt;
            cpu += spent;
            worst = worst.max(spent);
            decisions += 1;
            executions += u64::from(mcts.stats().executions);
            others += world.others().len() as u64;
            let policy = hierarchy
                .high
                .choose(&world, available, world.observation().as_slice());
            agree += u32::from(policy == r.chosen);
            execute_option(&hierarchy, &mut world, r.chosen, |_, _| {})?;
        }
        seed += 1;
    }
    let ms = cpu.as_secs_f64() * 1e3 / f64::from(decisions);
    let copies = mcts.predictor().copies_made() as f64 / f64::from(decisions);
    let copy_ms = super::copy_cost(&states, model).as_secs_f64() * 1e3 * copies;
    if json {
        println!(
            "{}",
            serde_json::json!({ "ms_per_decision": ms, "model": model, "copy_ms_per_decision": copy_ms })
        );
    } else {
        let wall_ms = wall.as_secs_f64() * 1e3 / f64::from(decisions);
        println!(
            "mcts decision ({ITERATIONS} iterations): {ms:.2} ms per CPU (target ≤ {TARGET_MS:.0} ms, ratio {:.2}); wall clock {wall_ms:.2} ms; slowest {:.2} ms; {decisions} decisions in {episodes} episodes, {:.1} option executions per decision, {:.2} other vehicles on average; the search agrees with the high-level policy in {:.1}% of decisions",
            ms / TARGET_MS,
            worst.as_secs_f64() * 1e3,
            executions as f64 / f64::from(decisions),
            others as f64 / f64::from(decisions),
            100.0 * f64::from(agree) / f64::from(decisions),
        );
        println!(
            "{model} model: building its {copies:.0} world copies per decision takes {copy_ms:.3} ms, {:.1}% of the decision's CPU time (target ≤ 10%)",
            100.0 * copy_ms / ms
        );
    }
    Ok(())
}
