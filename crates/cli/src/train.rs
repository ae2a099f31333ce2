//! `wisemove train sanity pendulum|cartpole`: train DDPG (Pendulum) or DQN
//! (CartPole), evaluate the deterministic policy, write the result JSON, metrics,
//! training curve and checkpoints. Several seeds run in parallel, one thread each.
//! The run directory and its resumption are `wisemove_experiments::sanity`'s; this
//! module parses the arguments, shows progress and prints.
//!
//! `wisemove train low --option NAME`: DDPG on one option's environment; writes the
//! policy file, checkpoint, metrics, curve and `hierarchy.json` (everything
//! programmed except that option). `wisemove train high --hierarchy FILE`: DQN over
//! the options of FILE with its low-level policies; writes the policy file,
//! checkpoint, metrics, curve and `hierarchy.json` (FILE with the learned high
//! level). See [`crate::train_driving`].

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use indicatif::MultiProgress;
use rayon::prelude::*;
use serde::de::IgnoredAny;
use wisemove_experiments::sanity::{resume_sanity, seed_dir, train_sanity, SanityRequest};
use wisemove_host::json::{from_object_str, ObjectError};
use wisemove_rl::bounds;
use wisemove_rl::renamed::Renamed;
use wisemove_rl::sanity::{CartPole, Pendulum, SanityConfig, SanityResult, SanityTask};
use wisemove_rl::{ContinuousEnv, DiscreteEnv};

use crate::output::{summary_stream, JsonTarget};
use crate::progress::{Ticker, TrainProgress};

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

#[derive(clap::Args)]
struct SanityArgs {
    /// The task.
    #[arg(value_parser = task_names())]
    task: String,
    /// Training seed [default: 0]; with --resume, must be the run's.
    #[arg(long)]
    seed: Option<u64>,
    /// Several seeds, comma separated (instead of --seed), trained in parallel.
    #[arg(long, value_delimiter = ',', conflicts_with = "seed")]
    seeds: Option<Vec<u64>>,
    /// Parallel runs for --seeds (at least 1; more than the seeds are not started).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Training steps [default: 20000 for pendulum, 50000 for cartpole]; with
    /// --resume, the new total (not below the steps already done).
    #[arg(long)]
    steps: Option<usize>,
    /// Hyperparameters as JSON (DdpgConfig for pendulum, DqnConfig for cartpole);
    /// missing fields take their defaults, unknown fields are an error. With
    /// --resume, must be the run's.
    #[arg(long, value_name = "FILE.json")]
    config: Option<PathBuf>,
    /// Write the result as JSON to FILE (an array with --seeds); `-` or no value:
    /// print it on stdout (the summary then goes to stderr).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    json: Option<PathBuf>,
    /// Output directory: run.json, metrics.csv, metrics.json, curve.png, eval.json
    /// and checkpoint/ (per seed in seed-S/ with --seeds).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the killed run whose output directory is DIR (its run.json gives
    /// the task, seed, hyperparameters and checkpoint interval).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    resume: Option<PathBuf>,
    /// Checkpoint interval [environment steps] (at least 1) [default: 5000, or the
    /// resumed run's].
    #[arg(long)]
    checkpoint_every: Option<usize>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Sanity(a) => sanity(a),
        What::Low(a) => crate::train_driving::low(a),
        What::High(a) => crate::train_driving::high(a),
    }
}

/// Every range and size of `config` for its task's environment, before any work.
fn check_config(config: &SanityConfig) -> anyhow::Result<()> {
    let budget = wisemove_host::memory::memory_budget();
    match config {
        SanityConfig::Ddpg(c) => {
            let env = Pendulum::new();
            bounds::check_ddpg(c, env.obs_dim(), env.act_dim(), budget)?;
        }
        SanityConfig::Dqn(c) => {
            let env = CartPole::new();
            bounds::check_dqn(c, env.obs_dim(), env.num_actions(), budget)?;
        }
    }
    Ok(())
}

/// Reads a file that must hold a JSON object (an array would be read positionally,
/// past the unknown-field checks; [`wisemove_host::json::from_object_str`]); errors
/// name the file. Whether the object parses is the caller's to say, with the fields
/// it expects.
pub(crate) fn read_object(path: &Path, what: &str) -> anyhow::Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {what} {}", path.display()))?;
    if let Err(ObjectError::NotAnObject) = from_object_str::<IgnoredAny>(&text) {
        bail!(
            "{what} {}: expected a JSON object of named fields",
            path.display()
        );
    }
    Ok(text)
}

/// Tells the user, on stderr, which settings of the config file `path` were given
/// under a former name ([`wisemove_rl::renamed`]).
pub(crate) fn warn_renamed(path: &Path, renamed: &[Renamed]) {
    for r in renamed {
        eprintln!("warning: config {}: {r}", path.display());
    }
}

/// The command line's task names: [`SanityTask::name`] of each task.
fn task_names() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(SanityTask::ALL.map(SanityTask::name))
}

fn sanity(a: SanityArgs) -> anyhow::Result<()> {
    let task = SanityTask::from_name(&a.task).expect("clap offers only the tasks' names");
    if a.jobs == 0 {
        bail!("--jobs 0: give at least 1 (parallel runs)");
    }
    if a.checkpoint_every == Some(0) {
        bail!("--checkpoint-every 0: give at least 1 (environment steps between checkpoints)");
    }
    let given_config = match &a.config {
        Some(path) => {
            let text = read_object(path, "config")?;
            let (c, renamed) = SanityConfig::from_json(task, &text)
                .with_context(|| format!("config {}", path.display()))?;
            warn_renamed(path, &renamed);
            check_config(&c).with_context(|| format!("config {}", path.display()))?;
            Some(c)
        }
        None => None,
    };
    let json = JsonTarget::from_arg(a.json.as_deref());
    if let Some(j) = &json {
        j.check()?;
    }
    let seeds = a.seeds.clone().unwrap_or_else(|| vec![a.seed.unwrap_or(0)]);
    if seeds.is_empty() {
        bail!("--seeds needs at least one seed");
    }
    if let Some((_, dup)) = seeds
        .iter()
        .enumerate()
        .find(|(i, s)| seeds[..*i].contains(s))
    {
        bail!("--seeds: seed {dup} is given twice");
    }
    if a.resume.is_some() && seeds.len() > 1 {
        bail!("--resume continues one run; it cannot be combined with several --seeds");
    }
    let request = SanityRequest {
        seed: a.seed,
        steps: a.steps,
        config: given_config,
        config_file: a.config.clone(),
        checkpoint_every: a.checkpoint_every,
    };
    let (base, resumed) = match (&a.resume, &a.out) {
        (Some(dir), _) => (Some(dir.clone()), Some(resume_sanity(dir, task, &request)?)),
        (None, out) => (out.clone(), None),
    };
    if let Some(b) = &base {
        let what = if resumed.is_some() {
            "--resume"
        } else {
            "--out"
        };
        crate::output::check_dir_writable(b, what)?;
    }
    let multi = MultiProgress::new();
    let run_one = |seed: u64| -> anyhow::Result<SanityResult> {
        let out_dir = base.as_ref().map(|b| {
            if seeds.len() > 1 {
                seed_dir(b, seed)
            } else {
                b.clone()
            }
        });
        let run = match &resumed {
            Some(r) => r.clone(),
            None => request.fresh(task, seed),
        };
        let ticker = Ticker::new(
            format!("train {} seed {seed}", task.name()),
            "steps",
            run.steps as u64,
            (seeds.len() > 1).then_some(&multi),
        );
        let outcome = train_sanity(
            &run,
            out_dir.as_deref(),
            resumed.is_some(),
            &TrainProgress { ticker: &ticker },
        )?;
        ticker.finish(format!(
            "eval mean return {:.1}",
            outcome.result.mean_return
        ));
        Ok(outcome.result)
    };
    let results: Vec<SanityResult> = if seeds.len() == 1 {
        vec![run_one(seeds[0])?]
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(a.jobs.min(seeds.len()))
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
    let mut say = summary_stream(json.as_ref());
    for r in &results {
        let verdict = if r.mean_return >= solved {
            "solved"
        } else {
            "not solved"
        };
        writeln!(
            say,
            "{} seed {}: mean return {:.1} after {} steps ({verdict}, threshold {solved})",
            r.task, r.seed, r.mean_return, r.steps
        )?;
    }
    if results.len() > 1 {
        let n = results.iter().filter(|r| r.mean_return >= solved).count();
        writeln!(say, "{n} of {} seeds solved {}", results.len(), task.name())?;
    }
    if let Some(j) = &json {
        if results.len() == 1 {
            j.write(&results[0])?;
        } else {
            j.write(&results)?;
        }
    }
    Ok(())
}
