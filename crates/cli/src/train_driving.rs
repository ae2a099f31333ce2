//! `wisemove train low` and `wisemove train high`: learning on the driving tasks.
//!
//! Output directory `DIR` of either:
//! - `policy.safetensors`: the trained network as a policy file
//!   (`wisemove_options::learned`), what a hierarchy file's `{"learned": ...}`
//!   names;
//! - `hierarchy.json`: a hierarchy using it (`train low`: every option programmed
//!   except the trained one; `train high`: the given hierarchy with the learned high
//!   level), loadable by `wisemove evaluate --hierarchy` and `wisemove episode
//!   --hierarchy`;
//! - `checkpoint/` (weights, optimiser, replay; for `--resume DIR`), `metrics.csv`,
//!   `metrics.json`, `curve.png`, and `run.json` (the run's arguments, read back by
//!   `--resume`).

//!
//! The protocol itself lives in `wisemove_experiments::runs` (shared with the Python
//! bindings); this module parses the arguments, shows progress and prints.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use wisemove_experiments::runs::{
    self, high_dqn_config, high_dqn_config_with, option_ddpg_config, option_ddpg_config_with,
    start_or_resume, HighRun, LowRun,
};
use wisemove_options::{OptionKind, OptionParams, Profile};
use wisemove_rl::renamed::{former_names, Settings};
use wisemove_rl::{DdpgConfig, DqnConfig, Lagrangian};
use wisemove_worlds::TerminateOn;

use crate::hierarchy_episode::{load_hierarchy, Loaded};
use crate::progress::{Ticker, TrainProgress};

pub(crate) use wisemove_experiments::runs::RUN_FILE;

/// Checkpoint interval of `train low` without --checkpoint-every \[steps\].
const LOW_CHECKPOINT_EVERY: usize = 10_000;
/// Checkpoint interval of `train high` without --checkpoint-every [high-level steps].
const HIGH_CHECKPOINT_EVERY: usize = 2_000;

/// Arguments of `wisemove train low`.
#[derive(clap::Args)]
pub struct LowArgs {
    /// The option (KeepLane, Stop, Wait, Follow, ChangeLane).
    #[arg(long, value_name = "NAME", required_unless_present = "resume")]
    option: Option<String>,
    /// Training steps (environment steps) [default: 100000]; with --resume, the
    /// new total (not below the steps already done).
    #[arg(long)]
    steps: Option<usize>,
    /// Train without the option's additional LTL (the paper's ablation); the
    /// former `--no-additional-ltl` still reads, with a note.
    #[arg(long, alias = "no-additional-ltl")]
    without_additional_ltl: bool,
    /// Training seed [default: 0]; with --resume, must be the run's.
    #[arg(long)]
    seed: Option<u64>,
    /// A scenario file (the defaults otherwise).
    #[arg(long, value_name = "FILE.json")]
    scenario: Option<PathBuf>,
    /// DDPG hyperparameters as JSON (DdpgConfig fields): those it names replace the
    /// option's defaults (DdpgConfig's with a few per option, listed in README.md;
    /// the run's run.json records the whole configuration), nested objects field by
    /// field; unknown fields are an error.
    #[arg(long, value_name = "FILE.json")]
    config: Option<PathBuf>,
    /// The options' constants as JSON, as a hierarchy file's `params` (rewards,
    /// timeouts, starting states, ...): the fields it names replace the defaults,
    /// unknown fields are an error. The run trains and validates with them, and its
    /// hierarchy.json carries them.
    #[arg(long, value_name = "FILE.json")]
    params: Option<PathBuf>,
    /// The options specification (the options' conditions and additional LTL;
    /// default: the shipped configs/options.json). The run trains and validates
    /// with it, and its run.json and hierarchy.json carry it.
    #[arg(long, value_name = "FILE.json")]
    spec: Option<PathBuf>,
    /// Training profile: `shaped` (the hand-written shaping reward, the best policy
    /// on validation episodes kept; the shipped policies'), `verdict` (the paper's
    /// protocol: rewards from verdicts alone, the last policy kept; --validations
    /// defaults to 0 and must be 0) or `generic` (the verdicts' rewards plus one
    /// generic per-step penalty, the params' `rewards.generic`; the last policy
    /// kept, as under verdict) [default: shaped].
    #[arg(long, value_name = "NAME", value_parser = profile_parser())]
    profile: Option<Profile>,
    /// What ends an option episode besides its success and time limits:
    /// `violation` (a collision, a traffic rule or an additional property
    /// becoming FALSE) or `collision` (a collision only; the step's cost carries
    /// the rest). Sets the scenario's `terminate_on`, which run.json records
    /// [default: the scenario's, `violation`].
    #[arg(long, value_name = "WHAT", value_parser = terminate_on_arg)]
    terminate_on: Option<TerminateOn>,
    /// Keep the expected episode cost (the sum of the steps' costs: the rules,
    /// additional properties and collisions violated, weighted) at or below C:
    /// DDPG-Lagrangian, optimising reward − λ·cost with λ ≥ 0 updated by dual
    /// ascent after each episode (the config's `lagrangian`, whose `lambda_lr`
    /// and `lambda_init` a --config file may set) [default: no limit].
    #[arg(long, value_name = "C", value_parser = cost_limit_arg)]
    cost_limit: Option<f32>,
    /// Output directory.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    out: Option<PathBuf>,
    /// Continue the killed run whose output directory is DIR (its run.json gives
    /// the option, seed and settings).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "option", "config", "scenario", "params", "spec", "profile", "without_additional_ltl", "validations", "validation_episodes", "validate_in_hierarchy", "terminate_on", "cost_limit"])]
    resume: Option<PathBuf>,
    /// Validate the policy at this many evenly spaced points of the run (the last
    /// one its end) and keep the best on the validation episodes; 0: keep the last
    /// policy [default: 10].
    #[arg(long, value_name = "N")]
    validations: Option<usize>,
    /// Option episodes per validation (validation seeds, disjoint from the
    /// evaluation ones) [default: 200].
    #[arg(long, value_name = "N")]
    validation_episodes: Option<usize>,
    /// Validate on whole episodes of the programmed hierarchy with only this
    /// option learned, instead of the option's own episodes.
    #[arg(long)]
    validate_in_hierarchy: bool,
    /// Checkpoint interval [environment steps] (at least 1; also on resume)
    /// [default: 10000].
    #[arg(long)]
    checkpoint_every: Option<usize>,
}

/// `--terminate-on`'s value: a [`TerminateOn`] by name.
fn terminate_on_arg(name: &str) -> Result<TerminateOn, String> {
    TerminateOn::from_name(name).ok_or_else(|| format!("must be one of {}", TerminateOn::names()))
}

/// `--cost-limit`'s value: a finite number ≥ 0.
fn cost_limit_arg(text: &str) -> Result<f32, String> {
    match text.parse::<f32>() {
        Ok(c) if c.is_finite() && c >= 0.0 => Ok(c),
        _ => Err("must be a non-negative finite number (an episode's cost)".into()),
    }
}

/// `lagrangian` with its limit set to `cost_limit` (the default update where the
/// config gave none).
fn with_cost_limit(lagrangian: Option<Lagrangian>, cost_limit: f32) -> Option<Lagrangian> {
    Some(Lagrangian {
        cost_limit,
        ..lagrangian.unwrap_or_default()
    })
}

/// The parser of a `--profile` argument: one of [`Profile::NAMES`], which `--help`
/// lists.
pub(crate) fn profile_parser() -> impl clap::builder::TypedValueParser<Value = Profile> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Profile::NAMES).try_map(|n| Profile::from_name(&n))
}

/// Arguments of `wisemove train high`.
#[derive(clap::Args)]
pub struct HighArgs {
    /// The hierarchy whose options (and low-level policies) the DQN chooses among.
    #[arg(long, value_name = "FILE.json", required_unless_present = "resume")]
    hierarchy: Option<PathBuf>,
    /// Training steps (high-level steps: one option execution each) [default:
    /// 20000]; with --resume, the new total (not below the steps already done).
    #[arg(long)]
    steps: Option<usize>,
    /// Training seed [default: 0]; with --resume, must be the run's.
    #[arg(long)]
    seed: Option<u64>,
    /// DQN hyperparameters as JSON (DqnConfig): the fields given replace the high
    /// level's defaults (nested objects field by field), unknown fields are an
    /// error.
    #[arg(long, value_name = "FILE.json")]
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    out: Option<PathBuf>,
    /// Continue the killed run whose output directory is DIR.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "hierarchy", "config", "terminate_on", "cost_limit"])]
    resume: Option<PathBuf>,
    /// What ends an episode besides its goal and step limit: `violation` or
    /// `collision` (see `train low --terminate-on`); overrides the hierarchy's
    /// scenario, and the written hierarchy.json carries it [default: the
    /// hierarchy's scenario's].
    #[arg(long, value_name = "WHAT", value_parser = terminate_on_arg)]
    terminate_on: Option<TerminateOn>,
    /// Keep the expected episode cost at or below C: DQN-Lagrangian (see `train
    /// low --cost-limit`; a high-level step's cost is its option's steps')
    /// [default: no limit].
    #[arg(long, value_name = "C", value_parser = cost_limit_arg)]
    cost_limit: Option<f32>,
    /// Checkpoint interval [high-level steps] (at least 1; also on resume)
    /// [default: 2000].
    #[arg(long)]
    checkpoint_every: Option<usize>,
}

/// A high-level run's DQN hyperparameters: the file's fields over the high
/// level's defaults (`high_dqn_config`).
fn read_high_config(path: Option<&Path>) -> anyhow::Result<DqnConfig> {
    match path {
        None => Ok(high_dqn_config()),
        Some(p) => {
            let text = crate::train::read_object(p, "config")?;
            let (config, renamed) =
                high_dqn_config_with(&text).with_context(|| format!("config {}", p.display()))?;
            crate::train::warn_renamed(p, &renamed);
            Ok(config)
        }
    }
}

/// The options' constants of `--params FILE.json`, range-checked.
pub(crate) fn read_params(path: &Path) -> anyhow::Result<OptionParams> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading params file {}", path.display()))?;
    OptionParams::from_json(&text)
        .map_err(|e| anyhow::anyhow!("params file {}: {e}", path.display()))
}

/// A low-level run's DDPG hyperparameters: the file's fields over the option's own
/// defaults (`option_ddpg_config`).
fn read_low_config(kind: OptionKind, path: Option<&Path>) -> anyhow::Result<DdpgConfig> {
    match path {
        None => Ok(option_ddpg_config(kind)),
        Some(p) => {
            let text = crate::train::read_object(p, "config")?;
            let (config, renamed) = option_ddpg_config_with(kind, &text)
                .with_context(|| format!("config {}", p.display()))?;
            crate::train::warn_renamed(p, &renamed);
            Ok(config)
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

/// Checks before any work: the checkpoint interval, the output folder, and on
/// resume that `--seed` is the run's and `--steps` not below the steps done. A
/// run file whose `config` (a `T`) names a setting by its former name is read
/// as the current one, with a note.
fn check_flags<T: Settings>(
    resume: Option<&Path>,
    out: Option<&Path>,
    seed: Option<u64>,
    steps: Option<usize>,
    checkpoint_every: Option<usize>,
) -> anyhow::Result<()> {
    if checkpoint_every == Some(0) {
        bail!("--checkpoint-every 0: give at least 1 (steps between checkpoints)");
    }
    let Some(dir) = resume else {
        if let Some(out) = out {
            crate::output::check_dir_writable(out, "--out")?;
        }
        return Ok(());
    };
    runs::check_resumable(dir)?;
    crate::output::check_dir_writable(dir, "--resume")?;
    let path = dir.join(RUN_FILE);
    let text = crate::train::read_object(&path, &format!("--resume {}: run file", dir.display()))?;
    let run: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    if let Some(config) = run.get("config") {
        for r in former_names::<T>(config) {
            eprintln!("note: run file {}: config: {r}", path.display());
        }
    }
    let run_seed = run.get("seed").and_then(serde_json::Value::as_u64);
    if let (Some(seed), Some(run_seed)) = (seed, run_seed) {
        if seed != run_seed {
            bail!(
                "--seed {seed}: conflicts with the run being resumed ({}), which has seed \
                 {run_seed}; drop --seed",
                path.display()
            );
        }
    }
    if let Some(s) = steps {
        let done = wisemove_rl::checkpoint::steps_done(&dir.join("checkpoint")).unwrap_or(0);
        if s < done {
            bail!(
                "--steps {s}: the run being resumed has done {done} steps already; give \
                 --steps {done} or more"
            );
        }
    }
    Ok(())
}

/// Success rate over the last episodes that define one, as the metrics report it.
fn success_text(rate: Option<f32>) -> String {
    rate.map_or("n/a".into(), |r| format!("{:.1}%", 100.0 * r))
}

/// `wisemove train low`.
pub fn low(a: LowArgs) -> anyhow::Result<()> {
    if std::env::args().any(|arg| arg == "--no-additional-ltl") {
        eprintln!(
            "note: --no-additional-ltl is the former name of --without-additional-ltl (the name \
             `evaluate` uses too); write --without-additional-ltl"
        );
    }
    check_flags::<DdpgConfig>(
        a.resume.as_deref(),
        a.out.as_deref(),
        a.seed,
        a.steps,
        a.checkpoint_every,
    )?;
    let (dir, run, resume) = start_or_resume(a.resume.as_deref(), a.steps, || {
        let (Some(name), Some(out)) = (&a.option, &a.out) else {
            bail!("give --option NAME and --out DIR (or --resume DIR)");
        };
        let kind = OptionKind::from_name(name)?;
        let mut scenario = a
            .scenario
            .as_deref()
            .map(|p| crate::episode::load_scenario(Some(p)))
            .transpose()?;
        if let Some(t) = a.terminate_on {
            scenario.get_or_insert_with(Default::default).terminate_on = t;
        }
        let world = scenario.as_ref().map(|s| s.world).unwrap_or_default();
        let mut run = LowRun::fresh(kind, a.profile.unwrap_or_default());
        run.additional_ltl = !a.without_additional_ltl;
        run.scenario = scenario;
        run.params = a.params.as_deref().map(read_params).transpose()?;
        run.spec = match a.spec.as_deref() {
            None => None,
            Some(p) => Some(crate::spec::load_for(Some(p), world)?),
        };
        run.config = read_low_config(kind, a.config.as_deref())?;
        if let Some(c) = a.cost_limit {
            run.config.lagrangian = with_cost_limit(run.config.lagrangian, c);
        }
        run.selection.in_hierarchy = a.validate_in_hierarchy;
        if let Some(steps) = a.steps {
            run.steps = steps;
        }
        if let Some(seed) = a.seed {
            run.seed = seed;
        }
        if let Some(v) = a.validations {
            run.selection.validations = v;
        }
        if let Some(e) = a.validation_episodes {
            run.selection.episodes = e;
        }
        run.check().with_context(|| config_name(&a.config))?;
        Ok((out.clone(), run))
    })?;
    let kind = OptionKind::from_name(&run.option)?;
    let ticker = Ticker::new(
        format!("train low {kind} seed {}", run.seed),
        "steps",
        run.steps as u64,
        None,
    );
    let every = a.checkpoint_every.unwrap_or(LOW_CHECKPOINT_EVERY);
    let summary = runs::train_low(
        &dir,
        &run,
        resume,
        every,
        &TrainProgress { ticker: &ticker },
    )?;
    ticker.finish(format!(
        "training success {}",
        success_text(summary.last_success)
    ));
    let h = summary.hierarchy;
    println!(
        "{kind} (additional LTL {}, profile {}) seed {}: {} steps, {} episodes, training success (last 100 episodes) {}",
        if run.additional_ltl { "on" } else { "off" },
        run.profile,
        run.seed,
        summary.steps,
        summary.episodes,
        success_text(summary.last_success)
    );
    if let Some(kept) = summary.kept {
        println!(
            "kept the policy of step {} of {} validations: {:.1} % success on {} validation {}",
            kept.step,
            run.selection.validations,
            100.0 * kept.success,
            run.selection.episodes,
            if run.selection.in_hierarchy {
                "episodes of the programmed hierarchy"
            } else {
                "option episodes"
            }
        );
    }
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
    check_flags::<DqnConfig>(
        a.resume.as_deref(),
        a.out.as_deref(),
        a.seed,
        a.steps,
        a.checkpoint_every,
    )?;
    // a fresh run loads its hierarchy before the output folder is made: a bad file
    // leaves nothing behind
    let mut fresh_hierarchy = None;
    let (dir, run, resume) = start_or_resume(a.resume.as_deref(), a.steps, || {
        let (Some(file), Some(out)) = (&a.hierarchy, &a.out) else {
            bail!("give --hierarchy FILE and --out DIR (or --resume DIR)");
        };
        let run = HighRun {
            hierarchy: std::fs::canonicalize(file)
                .with_context(|| format!("hierarchy file {}", file.display()))?,
            steps: a.steps.unwrap_or(20_000),
            seed: a.seed.unwrap_or(0),
            config: {
                let mut config = read_high_config(a.config.as_deref())?;
                if let Some(c) = a.cost_limit {
                    config.lagrangian = with_cost_limit(config.lagrangian, c);
                }
                config
            },
            terminate_on: a.terminate_on,
        };
        fresh_hierarchy = Some(load_hierarchy(&run.hierarchy)?);
        run.check().with_context(|| config_name(&a.config))?;
        Ok((out.clone(), run))
    })?;
    let Loaded { config, hierarchy } = match fresh_hierarchy {
        Some(loaded) => loaded,
        None => load_hierarchy(&run.hierarchy)?,
    };
    let ticker = Ticker::new(
        format!("train high seed {}", run.seed),
        "steps",
        run.steps as u64,
        None,
    );
    let progress = TrainProgress { ticker: &ticker };
    let summary = runs::train_high(
        &dir,
        &run,
        config,
        hierarchy,
        resume,
        a.checkpoint_every.unwrap_or(HIGH_CHECKPOINT_EVERY),
        &progress,
    )?;
    ticker.finish(format!(
        "training success {}",
        success_text(summary.last_success)
    ));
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
