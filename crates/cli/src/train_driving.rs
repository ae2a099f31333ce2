//! `wisemove train low` and `wisemove train high`: learning on the driving tasks.
//!
//! Output directory `DIR` of either:
//! - `policy.safetensors`: the trained network as a policy file
//!   (`wisemove_backends::learned`), what a hierarchy file's `{"learned": ...}`
//!   names;
//! - `hierarchy.json`: a hierarchy using it (`train low`: every option programmed
//!   except the trained one; `train high`: the given hierarchy with the learned high
//!   level), loadable by `wisemove evaluate --hierarchy` and `wisemove episode
//!   --hierarchy`;
//! - `checkpoint/` (weights, optimiser, replay; for `--resume DIR`), `metrics.csv`,
//!   `metrics.json`, `curve.png`, and `run.json` (the run's arguments, read back by
//!   `--resume`).

//!
//! The protocol itself lives in `wisemove_backends::runs` (shared with the Python
//! bindings); this module parses the arguments, shows progress and prints.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use wisemove_backends::runs::{self, start_or_resume, HighRun, LowRun};
use wisemove_options::OptionKind;

use crate::hierarchy_episode::{load_hierarchy, Loaded};
use crate::train::Bar;

/// Arguments of `wisemove train low`.
#[derive(clap::Args)]
pub struct LowArgs {
    /// The option (KeepLane, Stop, Wait, Follow, ChangeLane).
    #[arg(long, value_name = "NAME", required_unless_present = "resume")]
    option: Option<String>,
    /// Training steps (environment steps); with --resume, the new total.
    #[arg(long)]
    steps: Option<usize>,
    /// Train without the option's additional LTL (the paper's ablation).
    #[arg(long)]
    no_additional_ltl: bool,
    /// Training seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A scenario file (the defaults otherwise).
    #[arg(long, value_name = "FILE.json")]
    scenario: Option<PathBuf>,
    /// DDPG hyperparameters as JSON (DdpgConfig); missing fields take their
    /// defaults, unknown fields are an error.
    #[arg(long, value_name = "FILE.json")]
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    out: Option<PathBuf>,
    /// Continue the killed run whose output directory is DIR (its run.json gives
    /// the option, seed and settings).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "option", "config", "scenario", "no_additional_ltl"])]
    resume: Option<PathBuf>,
    /// Checkpoint interval [environment steps].
    #[arg(long, default_value_t = 10_000)]
    checkpoint_every: usize,
}

/// Arguments of `wisemove train high`.
#[derive(clap::Args)]
pub struct HighArgs {
    /// The hierarchy whose options (and low-level policies) the DQN chooses among.
    #[arg(long, value_name = "FILE.json", required_unless_present = "resume")]
    hierarchy: Option<PathBuf>,
    /// Training steps (high-level steps: one option execution each); with
    /// --resume, the new total.
    #[arg(long)]
    steps: Option<usize>,
    /// Training seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// DQN hyperparameters as JSON (DqnConfig); missing fields take their defaults,
    /// unknown fields are an error.
    #[arg(long, value_name = "FILE.json")]
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    out: Option<PathBuf>,
    /// Continue the killed run whose output directory is DIR.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "hierarchy", "config"])]
    resume: Option<PathBuf>,
    /// Checkpoint interval [high-level steps].
    #[arg(long, default_value_t = 2_000)]
    checkpoint_every: usize,
}

fn read_config<T: serde::de::DeserializeOwned + Default>(path: Option<&Path>) -> anyhow::Result<T> {
    match path {
        None => Ok(T::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("reading config {}", p.display()))?;
            serde_json::from_str(&text).with_context(|| format!("config {}", p.display()))
        }
    }
}

/// How a hyperparameter error names its source.
fn config_name(config: &Option<PathBuf>) -> String {
    match config {
        Some(p) => format!("config file {}", p.display()),
        None => "the default hyperparameters".into(),
    }
}

fn bar(prefix: String, steps: usize) -> Bar {
    let bar = ProgressBar::new(steps as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{bar:30}] {pos}/{len} steps {per_sec} ETA {eta} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(prefix);
    Bar {
        bar,
        last_return: None,
    }
}

/// Success rate over the last episodes that define one, as the metrics report it.
fn success_text(rate: Option<f32>) -> String {
    rate.map_or("n/a".into(), |r| format!("{:.1}%", 100.0 * r))
}

/// `wisemove train low`.
pub fn low(a: LowArgs) -> anyhow::Result<()> {
    let (dir, run, resume) = start_or_resume(a.resume.as_deref(), a.steps, || {
        let (Some(name), Some(out)) = (&a.option, &a.out) else {
            bail!("give --option NAME and --out DIR (or --resume DIR)");
        };
        let kind = OptionKind::from_name(name)?;
        let scenario = match &a.scenario {
            None => None,
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading scenario file {}", p.display()))?;
                wisemove_worlds::Scenario::from_json(&text)
                    .with_context(|| format!("scenario file {}", p.display()))?;
                Some(serde_json::from_str(&text).with_context(|| p.display().to_string())?)
            }
        };
        let run = LowRun {
            option: kind.name().into(),
            steps: a.steps.unwrap_or(100_000),
            additional_ltl: !a.no_additional_ltl,
            seed: a.seed,
            scenario,
            config: read_config(a.config.as_deref())?,
        };
        run.config
            .validate()
            .with_context(|| config_name(&a.config))?;
        Ok((out.clone(), run))
    })?;
    let kind = OptionKind::from_name(&run.option)?;
    let mut progress = bar(format!("{kind} seed {}", run.seed), run.steps);
    let summary = runs::train_low(&dir, &run, resume, a.checkpoint_every, &mut progress)?;
    progress.bar.finish();
    let h = summary.hierarchy;
    println!(
        "{kind} (additional LTL {}) seed {}: {} steps, {} episodes, training success (last 100 episodes) {}",
        if run.additional_ltl { "on" } else { "off" },
        run.seed,
        summary.steps,
        summary.episodes,
        success_text(summary.last_success)
    );
    println!(
        "wrote {} and {}; evaluate with: wisemove evaluate --option {kind} --hierarchy {}",
        summary.policy.display(),
        h.display(),
        h.display()
    );
    Ok(())
}

/// `wisemove train high`.
pub fn high(a: HighArgs) -> anyhow::Result<()> {
    let (dir, run, resume) = start_or_resume(a.resume.as_deref(), a.steps, || {
        let (Some(file), Some(out)) = (&a.hierarchy, &a.out) else {
            bail!("give --hierarchy FILE and --out DIR (or --resume DIR)");
        };
        let run = HighRun {
            hierarchy: std::fs::canonicalize(file)
                .with_context(|| format!("hierarchy file {}", file.display()))?,
            steps: a.steps.unwrap_or(20_000),
            seed: a.seed,
            config: read_config(a.config.as_deref())?,
        };
        run.config
            .validate()
            .with_context(|| config_name(&a.config))?;
        Ok((out.clone(), run))
    })?;
    let Loaded {
        config,
        hierarchy,
        scenario,
    } = load_hierarchy(&run.hierarchy)?;
    let mut progress = bar(format!("high level seed {}", run.seed), run.steps);
    let summary = runs::train_high(
        &dir,
        &run,
        config,
        hierarchy,
        scenario,
        resume,
        a.checkpoint_every,
        &mut progress,
    )?;
    progress.bar.finish();
    let h = summary.hierarchy;
    println!(
        "high level seed {}: {} steps, {} episodes, training success (last 100 episodes) {}",
        run.seed,
        summary.steps,
        summary.episodes,
        success_text(summary.last_success)
    );
    println!(
        "wrote {} and {}; evaluate with: wisemove evaluate --hierarchy {}",
        summary.policy.display(),
        h.display(),
        h.display()
    );
    Ok(())
}
