//! `wisemove bench convergence`: how reliably the learners solve their sanity tasks.
//! Ten consecutive seeds each of DQN on CartPole-v1 (50,000 steps, solved at a mean
//! return ≥ 475 over 20 greedy episodes) and DDPG on Pendulum-v1 (20,000 steps,
//! solved at ≥ -200), default hyperparameters; prints every seed's result and how
//! many solved. Targets (docs/architecture.md, Targets): at least 9 of 10 on CartPole, 10
//! of 10 on Pendulum. Runs are independent and deterministic, so `--jobs` only changes
//! the time taken.

use anyhow::Context;
use rayon::prelude::*;
use wisemove_rl::sanity::{run_sanity, SanityConfig, SanityRun, SanityTask};
use wisemove_rl::NoProgress;

/// Seeds per task.
pub const SEEDS: u64 = 10;

/// Seeds that must solve, per task.
fn target(task: SanityTask) -> usize {
    match task {
        SanityTask::Cartpole => 9,
        SanityTask::Pendulum => 10,
    }
}

pub fn run(json: bool, first_seed: u64, jobs: usize) -> anyhow::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("thread pool")?;
    let mut report = serde_json::Map::new();
    for task in [SanityTask::Cartpole, SanityTask::Pendulum] {
        let seeds: Vec<u64> = (first_seed..first_seed + SEEDS).collect();
        let results = pool.install(|| {
            seeds
                .par_iter()
                .map(|&seed| {
                    let run = SanityRun {
                        task,
                        seed,
                        steps: task.default_steps(),
                        config: SanityConfig::default_for(task),
                        checkpoint_dir: None,
                        checkpoint_every: usize::MAX,
                        resume: false,
                    };
                    run_sanity(&run, &NoProgress)
                        .map(|o| o.result.mean_return)
                        .with_context(|| format!("{} seed {seed}", task.name()))
                })
                .collect::<anyhow::Result<Vec<f32>>>()
        })?;
        let threshold = task.solved_return();
        let solved = results.iter().filter(|r| **r >= threshold).count();
        if !json {
            for (seed, r) in seeds.iter().zip(&results) {
                let verdict = if *r >= threshold {
                    "solved"
                } else {
                    "not solved"
                };
                println!(
                    "{} seed {seed}: mean return {r:.1} after {} steps ({verdict}, threshold {threshold})",
                    task.name(),
                    task.default_steps()
                );
            }
            println!(
                "{solved} of {SEEDS} seeds solved {} (target {} of {SEEDS})",
                task.name(),
                target(task)
            );
        }
        report.insert(
            task.name().into(),
            serde_json::json!({
                "seeds": seeds,
                "mean_returns": results,
                "solved": solved,
                "target": target(task),
            }),
        );
    }
    if json {
        println!("{}", serde_json::Value::Object(report));
    }
    Ok(())
}
