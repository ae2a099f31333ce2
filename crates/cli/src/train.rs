//! `wisemove train sanity pendulum|cartpole`: train DDPG (Pendulum) or DQN
//! (CartPole), evaluate the deterministic policy, write the result JSON, metrics,
//! training curve and checkpoints. Several seeds run in parallel, one thread each.
//!
//! `wisemove train low --option NAME`: DDPG on one option's environment; writes the
//! policy file, checkpoint, metrics, curve and `hierarchy.json` (everything
//! programmed except that option). `wisemove train high --hierarchy FILE`: DQN over
//! the options of FILE with its low-level policies; writes the policy file,
//! checkpoint, metrics, curve and `hierarchy.json` (FILE with the learned high
//! level). See [`crate::train_driving`].

use std::path::PathBuf;

use crate::output::write_json;
use anyhow::{bail, Context};
use clap::ValueEnum;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use wisemove_backends::metrics::EpisodeRecord;
use wisemove_backends::sanity::{run_sanity, SanityConfig, SanityResult, SanityRun, SanityTask};
use wisemove_backends::Progress;

/// Arguments of `wisemove train`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Train and evaluate on a sanity task (Pendulum with DDPG, CartPole with DQN).
    Sanity(SanityArgs),
    /// Train one option's low-level policy with DDPG in its own environment.
    Low(crate::train_driving::LowArgs),
    /// Train the high-level policy over a hierarchy's options with DQN.
    High(crate::train_driving::HighArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum Task {
    Pendulum,
    Cartpole,
}

#[derive(clap::Args)]
struct SanityArgs {
    /// The task.
    #[arg(value_enum)]
    task: Task,
    /// Training seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Several seeds, comma separated (overrides --seed), trained in parallel.
    #[arg(long, value_delimiter = ',')]
    seeds: Option<Vec<u64>>,
    /// Parallel runs for --seeds.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Training steps (default: 20000 for pendulum, 50000 for cartpole).
    #[arg(long)]
    steps: Option<usize>,
    /// Hyperparameters as JSON (DdpgConfig for pendulum, DqnConfig for cartpole);
    /// missing fields take their defaults, unknown fields are an error.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the result as JSON here (an array with --seeds).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Output directory: metrics.csv, metrics.json, curve.png and checkpoint/ (per
    /// seed in seed-S/ with --seeds).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the killed run whose output directory is DIR.
    #[arg(long, conflicts_with = "out")]
    resume: Option<PathBuf>,
    /// Checkpoint interval [environment steps].
    #[arg(long, default_value_t = 5_000)]
    checkpoint_every: usize,
}

/// Drives an indicatif bar from the library's progress callbacks.
pub(crate) struct Bar {
    pub(crate) bar: ProgressBar,
    pub(crate) last_return: Option<f32>,
}

/// Steps between bar refreshes.
const BAR_EVERY: usize = 200;

impl Progress for Bar {
    fn on_step(&mut self, step: usize, total: usize) {
        if step % BAR_EVERY == 0 || step == total {
            self.bar.set_length(total as u64);
            self.bar.set_position(step as u64);
        }
    }
    fn on_episode(&mut self, record: &EpisodeRecord) {
        self.last_return = Some(record.ret);
        let success = record
            .success_rate
            .map(|r| format!(" success {:.0}%", 100.0 * r))
            .unwrap_or_default();
        self.bar.set_message(format!(
            "ep {} return {:.1}{success}",
            record.episode, record.ret
        ));
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Sanity(a) => sanity(a),
        What::Low(a) => crate::train_driving::low(a),
        What::High(a) => crate::train_driving::high(a),
    }
}

fn sanity(a: SanityArgs) -> anyhow::Result<()> {
    let task = match a.task {
        Task::Pendulum => SanityTask::Pendulum,
        Task::Cartpole => SanityTask::Cartpole,
    };
    let config = match &a.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading config {}", path.display()))?;
            SanityConfig::from_json(task, &text)
                .with_context(|| format!("config {}", path.display()))?
        }
        None => SanityConfig::default_for(task),
    };
    let seeds = a.seeds.clone().unwrap_or_else(|| vec![a.seed]);
    if seeds.is_empty() {
        bail!("--seeds needs at least one seed");
    }
    if a.resume.is_some() && seeds.len() > 1 {
        bail!("--resume continues one run; it cannot be combined with several --seeds");
    }
    let (base, resume) = match (&a.resume, &a.out) {
        (Some(dir), _) => {
            if !wisemove_backends::checkpoint::exists(&dir.join("checkpoint")) {
                bail!(
                    "--resume {}: no checkpoint in {}",
                    dir.display(),
                    dir.join("checkpoint").display()
                );
            }
            (Some(dir.clone()), true)
        }
        (None, out) => (out.clone(), false),
    };
    let steps = a.steps.unwrap_or_else(|| task.default_steps());
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:30}] {pos}/{len} steps {per_sec} ETA {eta} {msg}",
    )
    .expect("valid template")
    .progress_chars("=> ");
    let run_one = |seed: u64| -> anyhow::Result<SanityResult> {
        let out_dir = base.as_ref().map(|b| {
            if seeds.len() > 1 {
                b.join(format!("seed-{seed}"))
            } else {
                b.clone()
            }
        });
        let run = SanityRun {
            task,
            seed,
            steps,
            config: config.clone(),
            checkpoint_dir: out_dir.as_ref().map(|d| d.join("checkpoint")),
            checkpoint_every: a.checkpoint_every,
            resume,
        };
        let bar = multi.add(ProgressBar::new(steps as u64));
        bar.set_style(style.clone());
        bar.set_prefix(format!("{} seed {seed}", task.name()));
        let mut progress = Bar {
            bar,
            last_return: None,
        };
        let outcome = run_sanity(&run, &mut progress)
            .with_context(|| format!("{} seed {seed}", task.name()))?;
        progress.bar.finish_with_message(format!(
            "eval mean return {:.1}",
            outcome.result.mean_return
        ));
        if let Some(dir) = &out_dir {
            outcome
                .metrics
                .write_all(dir)
                .with_context(|| format!("writing metrics to {}", dir.display()))?;
            write_json(&dir.join("eval.json"), &outcome.eval)?;
        }
        Ok(outcome.result)
    };
    let results: Vec<SanityResult> = if seeds.len() == 1 {
        vec![run_one(seeds[0])?]
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(a.jobs.max(1))
            .build()
            .context("thread pool")?;
        pool.install(|| {
            seeds
                .par_iter()
                .map(|&s| run_one(s))
                .collect::<anyhow::Result<_>>()
        })?
    };
    let solved = task.solved_return();
    for r in &results {
        let verdict = if r.mean_return >= solved {
            "solved"
        } else {
            "not solved"
        };
        println!(
            "{} seed {}: mean return {:.1} after {} steps ({verdict}, threshold {solved})",
            r.task, r.seed, r.mean_return, r.steps
        );
    }
    if results.len() > 1 {
        let n = results.iter().filter(|r| r.mean_return >= solved).count();
        println!("{n} of {} seeds solved {}", results.len(), task.name());
    }
    if let Some(path) = &a.json {
        if results.len() == 1 {
            write_json(path, &results[0])?;
        } else {
            write_json(path, &results)?;
        }
    }
    Ok(())
}
