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

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use wisemove_backends::driving::{HighLevelEnv, OptionTask};
use wisemove_backends::learned::{export_ddpg_policy, export_dqn_policy, POLICY_FILE};
use wisemove_backends::{
    bounds, train_ddpg, train_dqn, ContinuousEnv, DdpgConfig, DqnConfig, RunOptions,
};
use wisemove_options::config::{HighLevelEntry, OptionEntry};
use wisemove_options::{HierarchyConfig, OptionEnv, OptionKind, OptionParams, PolicyRef};

use crate::hierarchy_episode::{load_hierarchy, Loaded};
use crate::output::write_json;
use crate::progress::{Ticker, TrainProgress};

/// Name of the run-arguments file in an output directory.
pub(crate) const RUN_FILE: &str = "run.json";
/// Checkpoint interval of `train low` without --checkpoint-every [steps].
const LOW_CHECKPOINT_EVERY: usize = 10_000;
/// Checkpoint interval of `train high` without --checkpoint-every [high-level steps].
const HIGH_CHECKPOINT_EVERY: usize = 2_000;
/// Name of the hierarchy snippet in an output directory.
const HIERARCHY_FILE: &str = "hierarchy.json";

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
    /// Train without the option's additional LTL (the paper's ablation).
    #[arg(long)]
    no_additional_ltl: bool,
    /// Training seed [default: 0]; with --resume, must be the run's.
    #[arg(long)]
    seed: Option<u64>,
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
    /// Checkpoint interval [environment steps] (at least 1) [default: 10000, or the
    /// resumed run's].
    #[arg(long)]
    checkpoint_every: Option<usize>,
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
    /// Checkpoint interval [high-level steps] (at least 1) [default: 2000, or the
    /// resumed run's].
    #[arg(long)]
    checkpoint_every: Option<usize>,
}

/// The arguments of a `train low` run, kept in `run.json` for `--resume`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LowRun {
    option: String,
    steps: usize,
    additional_ltl: bool,
    seed: u64,
    scenario: Option<serde_json::Value>,
    config: DdpgConfig,
    /// Checkpoint interval (absent in run files of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    checkpoint_every: Option<usize>,
}

/// The arguments of a `train high` run, kept in `run.json` for `--resume`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HighRun {
    hierarchy: PathBuf,
    steps: usize,
    seed: u64,
    config: DqnConfig,
    /// Checkpoint interval (absent in run files of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    checkpoint_every: Option<usize>,
}

fn read_config<T: serde::de::DeserializeOwned + Default>(path: Option<&Path>) -> anyhow::Result<T> {
    match path {
        None => Ok(T::default()),
        Some(p) => {
            let text = crate::train::read_object(p, "config")?;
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

fn read_run<T: serde::de::DeserializeOwned>(dir: &Path) -> anyhow::Result<T> {
    let path = dir.join(RUN_FILE);
    let text = crate::train::read_object(&path, &format!("--resume {}: run file", dir.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}", path.display()))
}

/// What every run's `run.json` has: its step budget, seed and checkpoint interval.
trait RunFile: serde::Serialize + serde::de::DeserializeOwned {
    fn set_steps(&mut self, steps: usize);
    fn seed(&self) -> u64;
    fn checkpoint_every(&mut self) -> &mut Option<usize>;
}

impl RunFile for LowRun {
    fn set_steps(&mut self, steps: usize) {
        self.steps = steps;
    }
    fn seed(&self) -> u64 {
        self.seed
    }
    fn checkpoint_every(&mut self) -> &mut Option<usize> {
        &mut self.checkpoint_every
    }
}

impl RunFile for HighRun {
    fn set_steps(&mut self, steps: usize) {
        self.steps = steps;
    }
    fn seed(&self) -> u64 {
        self.seed
    }
    fn checkpoint_every(&mut self) -> &mut Option<usize> {
        &mut self.checkpoint_every
    }
}

/// The flags that a resumed run must agree with or may change.
struct Resumable {
    steps: Option<usize>,
    seed: Option<u64>,
    checkpoint_every: Option<usize>,
}

/// The run's directory, its settings and whether it resumes: from `--resume DIR`
/// (its `run.json`; a `--seed` that differs is an error, a new step total not
/// below the steps done and a new checkpoint interval are honoured and recorded),
/// or a fresh run whose settings `fresh` builds and which is recorded in
/// `out/run.json` before training starts.
fn start_or_resume<R: RunFile>(
    resume: Option<&Path>,
    flags: Resumable,
    fresh: impl FnOnce() -> anyhow::Result<(PathBuf, R)>,
) -> anyhow::Result<(PathBuf, R, bool)> {
    if flags.checkpoint_every == Some(0) {
        bail!("--checkpoint-every 0: give at least 1 (steps between checkpoints)");
    }
    if let Some(dir) = resume {
        check_resumable(dir)?;
        let mut run: R = read_run(dir)?;
        let path = dir.join(RUN_FILE);
        if let Some(seed) = flags.seed.filter(|s| *s != run.seed()) {
            bail!(
                "--seed {seed}: conflicts with the run being resumed ({}), which has seed {}; \
                 drop --seed",
                path.display(),
                run.seed()
            );
        }
        if let Some(s) = flags.steps {
            let done = crate::train::steps_done(&dir.join("checkpoint")).unwrap_or(0);
            if s < done {
                bail!(
                    "--steps {s}: the run being resumed has done {done} steps already; give \
                     --steps {done} or more"
                );
            }
            run.set_steps(s);
        }
        if flags.checkpoint_every.is_some() {
            *run.checkpoint_every() = flags.checkpoint_every;
        }
        crate::output::check_dir_writable(dir, "--resume")?;
        write_json(&path, &run)?;
        return Ok((dir.to_path_buf(), run, true));
    }
    let (out, mut run) = fresh()?;
    crate::output::check_dir_writable(&out, "--out")?;
    *run.checkpoint_every() = flags.checkpoint_every;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    write_json(&out.join(RUN_FILE), &run)?;
    Ok((out, run, false))
}

fn check_resumable(dir: &Path) -> anyhow::Result<()> {
    let ckpt = dir.join("checkpoint");
    if !wisemove_backends::checkpoint::exists(&ckpt) {
        bail!(
            "--resume {}: no checkpoint in {}",
            dir.display(),
            ckpt.display()
        );
    }
    Ok(())
}

fn write_hierarchy(dir: &Path, config: &HierarchyConfig) -> anyhow::Result<PathBuf> {
    let path = dir.join(HIERARCHY_FILE);
    write_json(&path, config)?;
    Ok(path)
}

/// Success rate over the last episodes that define one, as the metrics report it.
fn last_success(metrics: &wisemove_backends::metrics::Metrics) -> String {
    metrics
        .episodes
        .iter()
        .rev()
        .find_map(|e| e.success_rate)
        .map_or("n/a".into(), |r| format!("{:.1}%", 100.0 * r))
}

/// `wisemove train low`.
pub fn low(a: LowArgs) -> anyhow::Result<()> {
    let flags = Resumable {
        steps: a.steps,
        seed: a.seed,
        checkpoint_every: a.checkpoint_every,
    };
    let (dir, mut run, resume) = start_or_resume(a.resume.as_deref(), flags, || {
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
            seed: a.seed.unwrap_or(0),
            scenario,
            config: read_config(a.config.as_deref())?,
            checkpoint_every: None,
        };
        let env = OptionEnv::new(
            kind,
            wisemove_worlds::Scenario::default(),
            OptionParams::default(),
            true,
        )
        .with_context(|| format!("option environment of {kind}"))?;
        let task = OptionTask::new(env);
        bounds::check_ddpg(
            &run.config,
            task.obs_dim(),
            task.act_dim(),
            bounds::memory_budget(),
        )
        .with_context(|| config_name(&a.config))?;
        Ok((out.clone(), run))
    })?;
    let checkpoint_every = *run.checkpoint_every().get_or_insert(LOW_CHECKPOINT_EVERY);
    let kind = OptionKind::from_name(&run.option)?;
    let scenario = match &run.scenario {
        None => wisemove_worlds::Scenario::default(),
        Some(v) => wisemove_worlds::Scenario::from_json(&v.to_string()).context("scenario")?,
    };
    let env = OptionEnv::new(kind, scenario, OptionParams::default(), run.additional_ltl)
        .with_context(|| format!("option environment of {kind}"))?;
    let mut task = OptionTask::new(env);
    let opts = RunOptions {
        total_steps: run.steps,
        seed: run.seed,
        checkpoint_dir: Some(dir.join("checkpoint")),
        checkpoint_every,
        halt_after_checkpoint_at: None,
    };
    let ticker = Ticker::new(
        format!("train low {kind} seed {}", run.seed),
        "steps",
        run.steps as u64,
        None,
    );
    let trained = train_ddpg(
        &mut task,
        &run.config,
        &opts,
        resume,
        &mut TrainProgress { ticker: &ticker },
    )
    .with_context(|| format!("training {kind}"))?;
    ticker.finish(format!(
        "training success {}",
        last_success(&trained.metrics)
    ));
    export_ddpg_policy(&trained.agent, kind, &dir.join(POLICY_FILE))?;
    trained
        .metrics
        .write_all(&dir)
        .with_context(|| format!("writing metrics to {}", dir.display()))?;
    let mut config = HierarchyConfig::programmed();
    config.scenario = run.scenario.clone();
    config.additional_ltl = run.additional_ltl;
    *config.options.slot_mut(kind) = Some(OptionEntry {
        policy: PolicyRef::Learned(POLICY_FILE.into()),
    });
    let h = write_hierarchy(&dir, &config)?;
    println!(
        "{kind} (additional LTL {}) seed {}: {} steps, {} episodes, training success (last 100 episodes) {}",
        if run.additional_ltl { "on" } else { "off" },
        run.seed,
        trained.steps,
        trained.metrics.episodes.len(),
        last_success(&trained.metrics)
    );
    println!(
        "wrote {} and {}; evaluate with: wisemove evaluate --option {kind} --hierarchy {}",
        dir.join(POLICY_FILE).display(),
        h.display(),
        h.display()
    );
    Ok(())
}

/// Absolute paths for the learned entries (they were resolved against the source
/// file's folder, which may be relative to the working directory).
fn absolute_policies(config: &mut HierarchyConfig) -> anyhow::Result<()> {
    for (what, policy) in config.policies_mut() {
        if let PolicyRef::Learned(w) = policy {
            *w = std::fs::canonicalize(&*w).with_context(|| format!("{what}: {}", w.display()))?;
        }
    }
    Ok(())
}

/// `wisemove train high`.
pub fn high(a: HighArgs) -> anyhow::Result<()> {
    let flags = Resumable {
        steps: a.steps,
        seed: a.seed,
        checkpoint_every: a.checkpoint_every,
    };
    let (dir, mut run, resume) = start_or_resume(a.resume.as_deref(), flags, || {
        let (Some(file), Some(out)) = (&a.hierarchy, &a.out) else {
            bail!("give --hierarchy FILE and --out DIR (or --resume DIR)");
        };
        let run = HighRun {
            hierarchy: std::fs::canonicalize(file)
                .with_context(|| format!("hierarchy file {}", file.display()))?,
            steps: a.steps.unwrap_or(20_000),
            seed: a.seed.unwrap_or(0),
            config: read_config(a.config.as_deref())?,
            checkpoint_every: None,
        };
        let (obs, actions) = (
            wisemove_worlds::OBSERVATION_LEN,
            wisemove_options::OPTION_COUNT,
        );
        bounds::check_dqn(&run.config, obs, actions, bounds::memory_budget())
            .with_context(|| config_name(&a.config))?;
        Ok((out.clone(), run))
    })?;
    let checkpoint_every = *run.checkpoint_every().get_or_insert(HIGH_CHECKPOINT_EVERY);
    let Loaded {
        mut config,
        hierarchy,
        scenario,
    } = load_hierarchy(&run.hierarchy)?;
    let mut env = HighLevelEnv::new(hierarchy, scenario)?;
    let opts = RunOptions {
        total_steps: run.steps,
        seed: run.seed,
        checkpoint_dir: Some(dir.join("checkpoint")),
        checkpoint_every,
        halt_after_checkpoint_at: None,
    };
    let ticker = Ticker::new(
        format!("train high seed {}", run.seed),
        "steps",
        run.steps as u64,
        None,
    );
    let trained = train_dqn(
        &mut env,
        &run.config,
        &opts,
        resume,
        &mut TrainProgress { ticker: &ticker },
    )
    .context("training the high-level policy")?;
    ticker.finish(format!(
        "training success {}",
        last_success(&trained.metrics)
    ));
    export_dqn_policy(&trained.agent, &dir.join(POLICY_FILE))?;
    trained
        .metrics
        .write_all(&dir)
        .with_context(|| format!("writing metrics to {}", dir.display()))?;
    absolute_policies(&mut config)?;
    config.high_level = HighLevelEntry {
        policy: PolicyRef::Learned(POLICY_FILE.into()),
    };
    let h = write_hierarchy(&dir, &config)?;
    println!(
        "high level seed {}: {} steps, {} episodes, training success (last 100 episodes) {}",
        run.seed,
        trained.steps,
        trained.metrics.episodes.len(),
        last_success(&trained.metrics)
    );
    println!(
        "wrote {} and {}; evaluate with: wisemove evaluate --hierarchy {}",
        dir.join(POLICY_FILE).display(),
        h.display(),
        h.display()
    );
    Ok(())
}
