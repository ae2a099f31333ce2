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

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use indicatif::MultiProgress;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wisemove_rl::bounds;
use wisemove_rl::renamed::Renamed;
use wisemove_rl::sanity::{
    run_sanity, CartPole, Pendulum, SanityConfig, SanityResult, SanityRun, SanityTask,
};
use wisemove_rl::{ContinuousEnv, DiscreteEnv};

use crate::output::{summary_stream, write_json, JsonTarget};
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

/// Checkpoint interval of a sanity run without --checkpoint-every.
const SANITY_CHECKPOINT_EVERY: usize = 5_000;

/// A sanity run's settings, kept in `DIR/run.json` so `--resume DIR` continues the
/// same run (and refuses flags that contradict it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SanityRunFile {
    task: SanityTask,
    seed: u64,
    steps: usize,
    /// The DdpgConfig (pendulum) or DqnConfig (cartpole), every field.
    config: serde_json::Value,
    checkpoint_every: usize,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Sanity(a) => sanity(a),
        What::Low(a) => crate::train_driving::low(a),
        What::High(a) => crate::train_driving::high(a),
    }
}

fn config_value(config: &SanityConfig) -> anyhow::Result<serde_json::Value> {
    Ok(match config {
        SanityConfig::Ddpg(c) => serde_json::to_value(c)?,
        SanityConfig::Dqn(c) => serde_json::to_value(c)?,
    })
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
/// past the unknown-field checks); errors name the file.
pub(crate) fn read_object(path: &Path, what: &str) -> anyhow::Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {what} {}", path.display()))?;
    if !text.trim_start().starts_with('{') {
        bail!(
            "{what} {}: expected a JSON object of named fields",
            path.display()
        );
    }
    Ok(text)
}

/// The steps a checkpoint has done (its `state.json`'s step counter), if readable.
pub(crate) fn steps_done(checkpoint: &Path) -> Option<usize> {
    let text =
        std::fs::read_to_string(checkpoint.join(wisemove_rl::checkpoint::STATE_FILE)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.pointer("/state/run/step")?.as_u64().map(|s| s as usize)
}

/// The settings of `--resume DIR`, with the flags given checked against them: a
/// contradicting one is an error; `--steps` (not below the steps done) and
/// `--checkpoint-every` are honoured.
fn resume_settings(
    a: &SanityArgs,
    task: SanityTask,
    dir: &Path,
    config: Option<&SanityConfig>,
) -> anyhow::Result<SanityRunFile> {
    let ckpt = dir.join("checkpoint");
    if !wisemove_rl::checkpoint::exists(&ckpt) {
        bail!(
            "--resume {}: no checkpoint in {}",
            dir.display(),
            ckpt.display()
        );
    }
    let path = dir.join(crate::train_driving::RUN_FILE);
    let text = read_object(&path, "--resume: run file")?;
    let mut run: SanityRunFile =
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    let resumed = || format!("the run being resumed ({})", path.display());
    if run.task != task {
        bail!(
            "task {}: conflicts with {}, a {} run",
            task.name(),
            resumed(),
            run.task.name()
        );
    }
    if let Some(seed) = a.seed.filter(|s| *s != run.seed) {
        bail!(
            "--seed {seed}: conflicts with {}, which has seed {}; drop --seed",
            resumed(),
            run.seed
        );
    }
    if let Some(c) = config {
        // the run file's settings as read (a run written before a setting was
        // renamed holds its former name)
        let (recorded, _) = SanityConfig::from_json(task, &run.config.to_string())
            .with_context(|| format!("{}", path.display()))?;
        if config_value(c)? != config_value(&recorded)? {
            bail!(
                "--config {}: conflicts with the hyperparameters of {}; drop --config",
                a.config.as_deref().unwrap_or(Path::new("")).display(),
                resumed()
            );
        }
    }
    if let Some(steps) = a.steps {
        let done = steps_done(&ckpt).unwrap_or(0);
        if steps < done {
            bail!(
                "--steps {steps}: the run being resumed has done {done} steps already; give \
                 --steps {done} or more"
            );
        }
        run.steps = steps;
    }
    if let Some(every) = a.checkpoint_every {
        run.checkpoint_every = every;
    }
    Ok(run)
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
    let (base, resumed) = match (&a.resume, &a.out) {
        (Some(dir), _) => (
            Some(dir.clone()),
            Some(resume_settings(&a, task, dir, given_config.as_ref())?),
        ),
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
    let config = match &resumed {
        Some(r) => {
            SanityConfig::from_json(task, &r.config.to_string())
                .with_context(|| format!("--resume: {}", crate::train_driving::RUN_FILE))?
                .0
        }
        None => given_config.unwrap_or_else(|| SanityConfig::default_for(task)),
    };
    let steps = match &resumed {
        Some(r) => r.steps,
        None => a.steps.unwrap_or_else(|| task.default_steps()),
    };
    let checkpoint_every = match &resumed {
        Some(r) => r.checkpoint_every,
        None => a.checkpoint_every.unwrap_or(SANITY_CHECKPOINT_EVERY),
    };
    let multi = MultiProgress::new();
    let run_one = |seed: u64| -> anyhow::Result<SanityResult> {
        let out_dir = base.as_ref().map(|b| {
            if seeds.len() > 1 {
                b.join(format!("seed-{seed}"))
            } else {
                b.clone()
            }
        });
        if let Some(dir) = &out_dir {
            let file = SanityRunFile {
                task,
                seed,
                steps,
                config: config_value(&config)?,
                checkpoint_every,
            };
            write_json(&dir.join(crate::train_driving::RUN_FILE), &file)?;
        }
        let run = SanityRun {
            task,
            seed,
            steps,
            config: config.clone(),
            checkpoint_dir: out_dir.as_ref().map(|d| d.join("checkpoint")),
            checkpoint_every,
            resume: resumed.is_some(),
        };
        let ticker = Ticker::new(
            format!("train {} seed {seed}", task.name()),
            "steps",
            steps as u64,
            (seeds.len() > 1).then_some(&multi),
        );
        let outcome = run_sanity(&run, &mut TrainProgress { ticker: &ticker })
            .with_context(|| format!("{} seed {seed}", task.name()))?;
        ticker.finish(format!(
            "eval mean return {:.1}",
            outcome.result.mean_return
        ));
        if let Some(dir) = &out_dir {
            wisemove_experiments::plot::write_metrics(&outcome.metrics, dir)
                .with_context(|| format!("writing metrics to {}", dir.display()))?;
            write_json(&dir.join("eval.json"), &outcome.eval)?;
        }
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
