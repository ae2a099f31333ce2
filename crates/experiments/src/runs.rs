//! The run-directory protocol of `train low` (DDPG on one option's environment) and
//! `train high` (double DQN over a hierarchy's options), shared by the CLI and the
//! Python bindings.
//!
//! Output directory `DIR` of either:
//! - `policy.safetensors`: the trained network as a policy file ([`wisemove_options::learned`]),
//!   what a hierarchy file's `{"learned": ...}` names;
//! - `hierarchy.json`: a hierarchy using it (`train low`: every option programmed
//!   except the trained one; `train high`: the given hierarchy with the learned high
//!   level);
//! - `checkpoint/` (weights, optimiser, replay; for resumption), `metrics.csv`,
//!   `metrics.json`, `curve.png`, and `run.json` (the run's settings, read back on
//!   resumption).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use wisemove_host::atomic::WriteError;
use wisemove_options::config::{HighLevelEntry, OptionEntry};
use wisemove_options::{
    Hierarchy, HierarchyConfig, HierarchyError, OptionEnv, OptionEnvError, OptionKind,
    OptionLibrary, OptionParams, OptionsSpec, PolicyRef, Profile,
};
use wisemove_policy::PolicyError;
use wisemove_worlds::{Scenario, ScenarioError};

use crate::driving::{HighLevelEnv, OptionContinuousEnv};
use crate::export::{export_ddpg_policy, export_dqn_policy};
use wisemove_rl::greedy::evaluate_ddpg;
use wisemove_rl::noise::NoiseConfig;
use wisemove_rl::renamed::{former_names, Renamed, Settings};

use crate::evaluate::{evaluate_hierarchy, EvalPlan};
use wisemove_rl::metrics::Metrics;
use wisemove_rl::{
    train_ddpg, train_dqn, DdpgConfig, DqnConfig, Event, NoProgress, OffPolicyConfig, Progress,
    TrainError, TrainSettings, Unit,
};

/// Name of the run-settings file in an output directory.
pub const RUN_FILE: &str = "run.json";
/// Name of the hierarchy snippet in an output directory.
pub const HIERARCHY_FILE: &str = "hierarchy.json";
/// The trained network in a run directory: a policy file
/// (`wisemove_options::learned`), what its hierarchy file's `{"learned": ...}` names.
pub const POLICY_FILE: &str = "policy.safetensors";

/// The settings of a `train low` run, kept in `run.json` for resumption.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LowRun {
    /// The option trained (its name).
    pub option: String,
    /// Training steps (environment steps).
    pub steps: usize,
    /// Whether the option's additional LTL is on.
    pub additional_ltl: bool,
    /// Training seed.
    pub seed: u64,
    /// The scenario overrides (the defaults when absent).
    pub scenario: Option<serde_json::Value>,
    /// The options' constants (rewards, timeouts, starts, ...; a hierarchy
    /// file's `params`) the run trains and validates with, and its
    /// `hierarchy.json` carries; [`OptionParams::default`] when absent (a run file
    /// without this field gets the defaults, and a run with them writes none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<OptionParams>,
    /// The options specification the run trains and validates with, and its
    /// `hierarchy.json` carries (inline); the shipped `configs/options.json` when
    /// absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<OptionsSpec>,
    /// The training profile: `shaped` (the shaping reward, the best policy on
    /// validation episodes kept), `verdict` (rewards from verdicts alone, the
    /// last policy kept: `selection.validations` must be 0) or `generic` (the
    /// verdicts' rewards plus the generic per-step penalty, the last policy kept).
    /// Default `shaped`: a run file without this field is a shaped run.
    #[serde(default)]
    pub profile: Profile,
    /// DDPG hyperparameters.
    pub config: DdpgConfig,
    /// Which of the run's policies is kept. Default [`Selection::default`] (a run
    /// file without this field gets the default).
    #[serde(default)]
    pub selection: Selection,
}

/// Training steps of a `train low` run that gives none (the paper's Table 2 budget).
pub const DEFAULT_LOW_STEPS: usize = 100_000;

impl LowRun {
    /// A fresh run of `kind` under `profile` with every default, the one place they
    /// live (the command line and Python set what their user gave over it):
    /// [`DEFAULT_LOW_STEPS`] steps, seed 0, the additional LTL on, the default
    /// scenario, parameters and specification (the world's), the option's DDPG
    /// settings ([`option_ddpg_config`]) and [`Selection::for_profile`].
    pub fn fresh(kind: OptionKind, profile: Profile) -> LowRun {
        LowRun {
            option: kind.name().into(),
            steps: DEFAULT_LOW_STEPS,
            additional_ltl: true,
            seed: 0,
            scenario: None,
            params: None,
            spec: None,
            profile,
            config: option_ddpg_config(kind),
            selection: Selection::for_profile(profile),
        }
    }

    /// Every check of a fresh run, before any work, for the command line and Python
    /// alike: the profile ([`LowRun::check_profile`]), validations that have
    /// episodes to run, and the DDPG settings' ranges and memory for the option's
    /// network sizes (`wisemove_rl::bounds::check_ddpg` against the machine's
    /// budget).
    pub fn check(&self) -> Result<(), RunError> {
        self.check_profile()?;
        if self.selection.validations > 0 && self.selection.episodes == 0 {
            return Err(RunError::Selection(
                "validation episodes 0: give at least 1 (or 0 validations to keep the last policy)"
                    .into(),
            ));
        }
        let kind = OptionKind::from_name(&self.option)?;
        // the option's sizes; they do not depend on the scenario
        let env = OptionEnv::new(kind, Scenario::default(), OptionParams::default(), true)
            .map_err(|source| RunError::Env { kind, source })?;
        let task = OptionContinuousEnv::new(env);
        use wisemove_rl::ContinuousEnv;
        wisemove_rl::bounds::check_ddpg(
            &self.config,
            task.obs_dim(),
            task.act_dim(),
            wisemove_host::memory::memory_budget(),
        )
        .map_err(RunError::Settings)
    }

    /// Refuses a `verdict` or `generic` run that selects among its policies:
    /// those profiles keep the last one (the paper's protocol).
    pub fn check_profile(&self) -> Result<(), RunError> {
        if !self.profile.selects_on_validation() && self.selection.validations > 0 {
            return Err(RunError::Profile(format!(
                "the {} profile keeps the run's last policy: validations must be 0, got {}",
                self.profile, self.selection.validations
            )));
        }
        Ok(())
    }
}

/// Which policy a `train low` run keeps. DDPG's policy can collapse late in a long
/// run (a 10^6-step KeepLane fell from 93–100 % training success to 20–50 % in its
/// last 10^5 steps), so the run is validated at `validations` evenly spaced
/// points (the last one its end): the greedy policy runs `episodes` option
/// episodes on validation seeds (drawn from [`VALIDATION_SEED`], a stream no
/// evaluation protocol uses), and the policy with the highest success rate is the
/// one exported (a tie goes to the later). With `in_hierarchy` a validation is
/// instead `episodes` whole episodes of the programmed hierarchy with only this
/// option learned (seeds from [`VALIDATION_SEED`] on): where a policy meets the
/// states other options hand over, which its own episodes do not show (a KeepLane
/// at 89 % on its own episodes overran the speed limit in 15 of 40 whole
/// episodes). The training itself is the same run, stopped and resumed at each
/// point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Selection {
    /// Validation points; 0: no validation, the last policy is kept. Default 10.
    pub validations: usize,
    /// Episodes per validation. Default 200.
    pub episodes: usize,
    /// Validate on whole episodes of the programmed hierarchy with only this option
    /// learned, not on the option's own episodes. Default false.
    pub in_hierarchy: bool,
}

impl Selection {
    /// The default selection of a `profile`'s run: a profile that keeps the last
    /// policy ([`Profile::selects_on_validation`] false: `verdict`, `generic`)
    /// validates nothing, `shaped` validates as [`Selection::default`].
    pub fn for_profile(profile: Profile) -> Selection {
        if profile.selects_on_validation() {
            Selection::default()
        } else {
            Selection {
                validations: 0,
                ..Selection::default()
            }
        }
    }
}

impl Default for Selection {
    fn default() -> Self {
        Selection {
            validations: 10,
            episodes: 200,
            in_hierarchy: false,
        }
    }
}

/// The DDPG hyperparameters a low-level run of `kind` takes when it is given none
/// (`train low`, both reproduce commands, the Python sweeps): [`DdpgConfig`]'s
/// defaults, but
/// - Stop's actor step is 1e-3, the critic's. The default 1e-4 is what KeepLane
///   needs at 10^6 steps; at 10^5, Table 2's budget, it learns Stop more slowly
///   (own success on seeds 0–3: 91.5 % mean against 95.7 % with 1e-3), and at 10^6
///   in the hierarchy 1e-3 does as well (99.5 against 99.4 %): docs/learners.md,
///   "Fourth round".
/// - ChangeLane discounts 0.95 per step, explores with σ = 0.2, steps its actor
///   at 1e-3 like Stop, and moves its target networks 0.1 of the way each step
///   (τ, 0.005 by default). Its runs last at most 50 steps and end in one success
///   reward, which 0.99 spread over a horizon twice a run's; with σ = 0.1 some
///   seeds never found the change. At 10^5 steps (own success on seeds 0–3, 1000
///   own episodes): 67.1 % mean (38.8 to 81.8) with the defaults, 85.4 % (74.7 to
///   95.5) with the discount and the noise, 91.7 % (89.0 to 96.1) with the actor
///   step too (90.0 % over seeds 0–7), 94.5 % over seeds 0–7 (89.3 to 96.1) with
///   τ = 0.1 as well; 0.95 alone 65.7 %, σ 0.2 alone 70.8 %, 0.9 with σ 0.2 worse,
///   τ 0.01 / 0.02 / 0.05 / 0.2 between: docs/learners.md, "Sixth round" to
///   "Ninth round".
pub fn option_ddpg_config(kind: OptionKind) -> DdpgConfig {
    let mut config = DdpgConfig::default();
    match kind {
        OptionKind::Stop => config.actor_adam.lr = config.critic_adam.lr,
        OptionKind::ChangeLane => {
            config.off_policy.gamma = 0.95;
            config.noise = NoiseConfig::Gaussian { sigma: 0.2 };
            config.actor_adam.lr = config.critic_adam.lr;
            config.off_policy.tau = 0.1;
        }
        OptionKind::KeepLane | OptionKind::Wait | OptionKind::Follow => {}
    }
    config
}

/// `overrides`, a JSON object of [`DdpgConfig`] fields, over
/// [`option_ddpg_config`]`(kind)`, and the former names it used (see
/// [`config_over`]).
pub fn option_ddpg_config_with(
    kind: OptionKind,
    overrides: &str,
) -> Result<(DdpgConfig, Vec<Renamed>), serde_json::Error> {
    config_over(&option_ddpg_config(kind), overrides)
}

/// The DQN hyperparameters of a high level over options when it is given none
/// (`train high`, `reproduce table3`, the Python `train_high`): [`DqnConfig`]'s
/// defaults, but the discount per decision is 0.999, not 0.99. A decision is one
/// whole option, from one to hundreds of world steps, so a discount per decision
/// makes a long option cheaper than the same time in short ones: at 0.99 the DQN
/// took ChangeLane (50 steps) after the intersection, where KeepLane (10 steps)
/// would do, and ran it off the road. Over the same five learned options, three
/// training seeds scored 84.0, 85.1 and 85.2 % at 0.99 and 91.7, 89.8 and 91.5 %
/// at 0.999 (1000 episodes, no MCTS; docs/learners.md, "Fifth round"). The time
/// price is the reward's (`high_level_rewards.time`).
pub fn high_dqn_config() -> DqnConfig {
    DqnConfig {
        off_policy: OffPolicyConfig {
            gamma: 0.999,
            ..DqnConfig::default().off_policy
        },
        ..DqnConfig::default()
    }
}

/// `overrides`, a JSON object of [`DqnConfig`] fields, over [`high_dqn_config`],
/// and the former names it used (see [`config_over`]).
pub fn high_dqn_config_with(
    overrides: &str,
) -> Result<(DqnConfig, Vec<Renamed>), serde_json::Error> {
    config_over(&high_dqn_config(), overrides)
}

/// `overrides`, a JSON object of `T`'s fields, over `base`: the fields it names
/// replace those, nested objects field by field (`{"actor_adam": {"lr": 3e-4}}`
/// keeps the actor's other Adam settings). An unknown field or a wrong type is an
/// error naming it. A field under its former name ([`wisemove_rl::renamed`]) is
/// read as the current one, and returned, for the caller to tell its user.
pub fn config_over<T: Settings + Serialize + serde::de::DeserializeOwned>(
    base: &T,
    overrides: &str,
) -> Result<(T, Vec<Renamed>), serde_json::Error> {
    let overrides: serde_json::Value = serde_json::from_str(overrides)?;
    let renamed = former_names::<T>(&overrides);
    let mut config = serde_json::to_value(base)?;
    if let Some(fields) = config.as_object_mut() {
        // a setting given under its former name replaces the base's current one
        // (the reader refuses the two names given together)
        for r in &renamed {
            fields.remove(r.new);
        }
    }
    wisemove_host::json::merge(&mut config, overrides);
    Ok((serde_json::from_value(config)?, renamed))
}

/// The seed from which validation episodes draw their seeds.
pub const VALIDATION_SEED: u64 = 0x7A11_DA7E_5EED_0001;

/// The file in a `train low` run directory recording its validations.
pub const SELECTION_FILE: &str = "selection.json";

/// One validation of a `train low` run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    /// Environment steps trained when validated.
    pub step: usize,
    /// Success rate of the greedy policy on the validation episodes, 0–1.
    pub success: f32,
}

/// `selection.json`: every validation so far and the one whose policy is kept.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionRecord {
    /// The validations, in order.
    pub validations: Vec<Validation>,
    /// The kept policy's validation (`None` before the first).
    pub kept: Option<Validation>,
}

/// The steps at which a run of `steps` steps is validated: `validations` evenly
/// spaced points, the last one `steps`; just `[steps]` without validation.
pub fn validation_points(steps: usize, validations: usize) -> Vec<usize> {
    if validations == 0 {
        return vec![steps];
    }
    let mut points: Vec<usize> = (1..=validations).map(|k| k * steps / validations).collect();
    points.dedup();
    points.retain(|&p| p > 0);
    if points.is_empty() {
        points.push(steps);
    }
    points
}

/// Progress over a run trained in stages: every stage's steps are reported of
/// the run's total; every other event passes as it is.
struct Staged<'a> {
    inner: &'a dyn Progress,
    total: usize,
}

impl Progress for Staged<'_> {
    fn event(&self, event: Event<'_>) {
        self.inner.event(match event {
            Event::Advanced {
                work,
                unit: Unit::Steps,
                done,
                ..
            } => Event::Advanced {
                work,
                unit: Unit::Steps,
                done,
                total: self.total as u64,
            },
            e => e,
        });
    }
}

/// The settings of a `train high` run, kept in `run.json` for resumption.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HighRun {
    /// The hierarchy file (absolute) whose options the DQN chooses among.
    pub hierarchy: PathBuf,
    /// Training steps (high-level steps: one option execution each).
    pub steps: usize,
    /// Training seed.
    pub seed: u64,
    /// DQN hyperparameters.
    pub config: DqnConfig,
    /// What ends an episode, over the hierarchy's scenario (`None`: the
    /// scenario's own; written only when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminate_on: Option<wisemove_worlds::TerminateOn>,
}

impl HighRun {
    /// Every check of a fresh run, before any work: the DQN settings' ranges and
    /// memory for the high level's sizes (the world's observation, one action per
    /// option) against the machine's budget.
    pub fn check(&self) -> Result<(), RunError> {
        wisemove_rl::bounds::check_dqn(
            &self.config,
            wisemove_worlds::OBSERVATION_LEN,
            wisemove_options::OPTION_COUNT,
            wisemove_host::memory::memory_budget(),
        )
        .map_err(RunError::Settings)
    }
}

/// What every run's `run.json` has: its step budget.
pub trait RunFile: Serialize + serde::de::DeserializeOwned {
    /// Sets the step budget (a resumed run may get a new total).
    fn set_steps(&mut self, steps: usize);
}

impl RunFile for LowRun {
    fn set_steps(&mut self, steps: usize) {
        self.steps = steps;
    }
}

impl RunFile for HighRun {
    fn set_steps(&mut self, steps: usize) {
        self.steps = steps;
    }
}

/// Why a run could not be started, trained or written.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Resumption asked for a directory without a checkpoint.
    #[error("--resume {dir}: no checkpoint in {checkpoint}")]
    NoCheckpoint {
        /// The run directory.
        dir: PathBuf,
        /// Where the checkpoint should be.
        checkpoint: PathBuf,
    },
    /// `run.json` (or another file of the run) cannot be read.
    #[error("--resume {dir}: reading {path}: {source}")]
    ReadRun {
        /// The run directory.
        dir: PathBuf,
        /// The run file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// `run.json` (or another file of the run) does not parse.
    #[error("{path}: {source}")]
    ParseRun {
        /// The run file.
        path: PathBuf,
        /// serde's message.
        source: serde_json::Error,
    },
    /// A directory cannot be created.
    #[error("creating {path}: {source}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// An output file cannot be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The error.
        source: WriteError,
    },
    /// The option name is unknown.
    #[error(transparent)]
    Option(#[from] wisemove_options::UnknownOption),
    /// The run's scenario is unusable.
    #[error("scenario: {0}")]
    Scenario(#[source] ScenarioError),
    /// The option environment cannot be built.
    #[error("option environment of {kind}: {source}")]
    Env {
        /// The option.
        kind: OptionKind,
        /// Why.
        source: OptionEnvError,
    },
    /// The high-level environment cannot be built.
    #[error(transparent)]
    Hierarchy(#[from] HierarchyError),
    /// Training failed.
    #[error("{what}: {source}")]
    Train {
        /// `training Stop`, `training the high-level policy`.
        what: String,
        /// Why.
        source: TrainError,
    },
    /// The trained policy cannot be exported.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The run's profile and its other settings disagree.
    #[error("profile: {0}")]
    Profile(String),
    /// The policy selection cannot run.
    #[error("{0}")]
    Selection(String),
    /// The learner's settings are out of range or too large for the machine.
    #[error(transparent)]
    Settings(TrainError),
    /// A validation failed.
    #[error("validating {what}: {message}")]
    Validate {
        /// The option validated.
        what: String,
        /// Why.
        message: String,
    },
    /// The metrics cannot be written.
    #[error("writing metrics to {dir}: {source}")]
    Metrics {
        /// The run directory.
        dir: PathBuf,
        /// Why.
        source: crate::plot::MetricsError,
    },
    /// A learned policy path of the hierarchy cannot be made absolute.
    #[error("{what}: {path}: {source}")]
    Canonicalize {
        /// `options.Stop.policy`, `high_level.policy`.
        what: String,
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// What a finished run reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Environment steps done.
    pub steps: usize,
    /// Episodes finished.
    pub episodes: usize,
    /// Success rate over the last episodes that define one (the metrics' rolling
    /// rate), `None` if none did.
    pub last_success: Option<f32>,
    /// The policy file written.
    pub policy: PathBuf,
    /// The hierarchy file written.
    pub hierarchy: PathBuf,
    /// The validation of the kept policy (`None` without validation).
    pub kept: Option<Validation>,
}

/// Writes `value` as pretty JSON and a newline to `path`, atomically
/// ([`wisemove_host::json::write_pretty`]), creating its folder if needed.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), RunError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| RunError::CreateDir {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    wisemove_host::json::write_pretty(path, value).map_err(|source| RunError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads the settings of the run in `dir`.
pub fn read_run<T: serde::de::DeserializeOwned>(dir: &Path) -> Result<T, RunError> {
    read_json(dir, RUN_FILE)
}

/// Reads the JSON file `name` of the run directory `dir` being resumed.
fn read_json<T: serde::de::DeserializeOwned>(dir: &Path, name: &str) -> Result<T, RunError> {
    use wisemove_host::json::ReadError;
    wisemove_host::json::read(&dir.join(name)).map_err(|e| match e {
        ReadError::Io { path, source } => RunError::ReadRun {
            dir: dir.to_path_buf(),
            path,
            source,
        },
        ReadError::Parse { path, source } => RunError::ParseRun { path, source },
    })
}

/// Errors unless `dir` holds a checkpoint to resume from.
pub fn check_resumable(dir: &Path) -> Result<(), RunError> {
    let ckpt = dir.join("checkpoint");
    if !wisemove_rl::checkpoint::exists(&ckpt) {
        return Err(RunError::NoCheckpoint {
            dir: dir.to_path_buf(),
            checkpoint: ckpt,
        });
    }
    Ok(())
}

/// The run's directory, its settings and whether it resumes: from `resume` (its
/// `run.json`, with a new step total if given), or a fresh run whose settings
/// `fresh` builds and which is recorded in `out/run.json` before training starts.
pub fn start_or_resume<R: RunFile, E: From<RunError>>(
    resume: Option<&Path>,
    steps: Option<usize>,
    fresh: impl FnOnce() -> Result<(PathBuf, R), E>,
) -> Result<(PathBuf, R, bool), E> {
    if let Some(dir) = resume {
        check_resumable(dir)?;
        let mut run: R = read_run(dir)?;
        if let Some(s) = steps {
            run.set_steps(s);
        }
        return Ok((dir.to_path_buf(), run, true));
    }
    let (out, run) = fresh()?;
    std::fs::create_dir_all(&out).map_err(|source| RunError::CreateDir {
        path: out.clone(),
        source,
    })?;
    write_json(&out.join(RUN_FILE), &run)?;
    Ok((out, run, false))
}

/// Success rate over the last episodes that define one, as the metrics report it.
pub fn last_success(metrics: &Metrics) -> Option<f32> {
    metrics.episodes.iter().rev().find_map(|e| e.success_rate)
}

/// A run's own specification as a hierarchy file's inline `spec` (none when the
/// run uses the shipped one, so its hierarchy file does too).
fn spec_value(run: &LowRun) -> Option<serde_json::Value> {
    run.spec
        .as_ref()
        .map(|s| serde_json::to_value(s).expect("a spec serialises"))
}

/// The success rate (0–1) of the programmed hierarchy with `agent`'s actor as
/// `kind`'s policy, over `run.selection.episodes` whole episodes on validation
/// seeds, on one thread (a run is one job of a parallel reproduction).
fn validate_in_hierarchy(
    run: &LowRun,
    params: &OptionParams,
    kind: OptionKind,
    scenario: &Scenario,
    agent: &wisemove_rl::Ddpg,
) -> Result<f32, RunError> {
    let fail = |message: String| RunError::Validate {
        what: kind.to_string(),
        message,
    };
    let policy = crate::export::ddpg_low_level(agent, kind);
    let mut config = HierarchyConfig::programmed();
    // the run's scenario too: without a spec, the hierarchy takes its world's
    config.scenario = run.scenario.clone();
    config.additional_ltl = run.additional_ltl;
    config.spec = spec_value(run);
    config.params = params.clone();
    let mut hierarchy = Hierarchy::build(&config).map_err(|e| fail(e.to_string()))?;
    hierarchy.low[kind.index()] = Some(Box::new(policy));
    let mut plan = EvalPlan::new(run.selection.episodes as u64, VALIDATION_SEED, 1);
    plan.batch = plan.episodes.clamp(1, 100);
    let report = evaluate_hierarchy(&hierarchy, scenario, &plan, &NoProgress)
        .map_err(|e| fail(e.to_string()))?;
    Ok((report.success / 100.0) as f32)
}

/// Trains the `train low` run `run` in `dir` (resuming from its checkpoint if
/// `resume`), validating it as [`Selection`] says and keeping the selected policy,
/// then writes the metrics and `hierarchy.json`.
pub fn train_low(
    dir: &Path,
    run: &LowRun,
    resume: bool,
    checkpoint_every: usize,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    let kind = OptionKind::from_name(&run.option)?;
    run.check_profile()?;
    let scenario = match &run.scenario {
        None => Scenario::default(),
        Some(v) => Scenario::from_json(&v.to_string()).map_err(RunError::Scenario)?,
    };
    let params = run.params.clone().unwrap_or_default();
    let spec = run
        .spec
        .clone()
        .unwrap_or_else(|| OptionsSpec::standard_for(scenario.world).clone());
    // the run's profile decides the reward the learner sees (and its validations)
    let library = OptionLibrary::with_spec(spec, params.clone(), run.additional_ltl)
        .map_err(|e| RunError::Env {
            kind,
            source: e.into(),
        })?
        .with_profile(run.profile);
    let env = OptionEnv::with_library(kind, scenario.clone(), library)
        .map_err(|source| RunError::Env { kind, source })?;
    let mut validation_env = OptionContinuousEnv::new(env.clone());
    let mut task = OptionContinuousEnv::new(env);
    let selection_path = dir.join(SELECTION_FILE);
    let mut record: SelectionRecord = if resume && selection_path.is_file() {
        read_json(dir, SELECTION_FILE)?
    } else {
        SelectionRecord::default()
    };
    let policy = dir.join(POLICY_FILE);
    let progress = Staged {
        inner: progress,
        total: run.steps,
    };
    // the run trained to `total` steps, resuming its checkpoint if `resume`
    let mut train_to = |total: usize, resume: bool| {
        let opts = TrainSettings {
            total_steps: total,
            seed: run.seed,
            checkpoint_dir: Some(dir.join("checkpoint")),
            checkpoint_every,
            halt_after_checkpoint_at: None,
            schedule_steps: Some(run.steps),
        };
        train_ddpg(&mut task, &run.config, &opts, resume, &progress).map_err(|source| {
            RunError::Train {
                what: format!("training {kind}"),
                source,
            }
        })
    };
    let mut resume = resume;
    let mut trained = None;
    for point in validation_points(run.steps, run.selection.validations) {
        if record.validations.iter().any(|v| v.step >= point) {
            continue;
        }
        let stage = train_to(point, resume)?;
        resume = true;
        let keep = if run.selection.validations == 0 {
            None
        } else {
            let success = if run.selection.in_hierarchy {
                validate_in_hierarchy(run, &params, kind, &scenario, &stage.agent)?
            } else {
                evaluate_ddpg(
                    &stage.agent,
                    &mut validation_env,
                    run.selection.episodes,
                    VALIDATION_SEED,
                )
                .map_err(|source| RunError::Train {
                    what: format!("validating {kind}"),
                    source,
                })?
                .success_rate
                .unwrap_or(0.0)
            };
            let v = Validation {
                step: stage.steps,
                success,
            };
            record.validations.push(v);
            Some(v)
        };
        // the later policy wins a tie: it has trained longer
        if keep.is_none_or(|v| record.kept.is_none_or(|k| v.success >= k.success)) {
            export_ddpg_policy(&stage.agent, kind, &policy)?;
            record.kept = keep;
        }
        if keep.is_some() {
            write_json(&selection_path, &record)?;
        }
        trained = Some(stage);
    }
    // a resumed run whose every point is validated: the metrics are the checkpoint's
    let trained = match trained {
        Some(t) => t,
        None => train_to(run.steps, true)?,
    };
    crate::plot::write_metrics(&trained.metrics, dir).map_err(|source| RunError::Metrics {
        dir: dir.to_path_buf(),
        source,
    })?;
    let mut config = HierarchyConfig::programmed();
    config.scenario = run.scenario.clone();
    config.additional_ltl = run.additional_ltl;
    config.spec = spec_value(run);
    config.profile = run.profile;
    config.params = params;
    *config.options.slot_mut(kind) = Some(OptionEntry {
        policy: PolicyRef::Learned(POLICY_FILE.into()),
    });
    let hierarchy = dir.join(HIERARCHY_FILE);
    write_json(&hierarchy, &config)?;
    Ok(RunSummary {
        steps: trained.steps,
        episodes: trained.metrics.episodes.len(),
        last_success: last_success(&trained.metrics),
        policy,
        hierarchy,
        kept: record.kept,
    })
}

/// Absolute paths for the learned entries (they were resolved against the source
/// file's folder, which may be relative to the working directory).
pub fn absolute_policies(config: &mut HierarchyConfig) -> Result<(), RunError> {
    for (what, policy) in config.policies_mut() {
        if let PolicyRef::Learned(w) = policy {
            *w = std::fs::canonicalize(&*w).map_err(|source| RunError::Canonicalize {
                what,
                path: w.clone(),
                source,
            })?;
        }
    }
    Ok(())
}

/// Trains the `train high` run `run` in `dir` over `hierarchy` (built from
/// `config`, the file `run.hierarchy`) on `scenario`, resuming if `resume`; then
/// writes the policy, the metrics and `hierarchy.json` (the given hierarchy with
/// the learned high level and absolute policy paths).
#[allow(clippy::too_many_arguments)]
pub fn train_high(
    dir: &Path,
    run: &HighRun,
    mut config: HierarchyConfig,
    hierarchy: Hierarchy,
    scenario: Scenario,
    resume: bool,
    checkpoint_every: usize,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    let mut env = HighLevelEnv::new(hierarchy, scenario)?;
    let opts = TrainSettings {
        total_steps: run.steps,
        seed: run.seed,
        checkpoint_dir: Some(dir.join("checkpoint")),
        checkpoint_every,
        halt_after_checkpoint_at: None,
        schedule_steps: None,
    };
    let trained = train_dqn(&mut env, &run.config, &opts, resume, progress).map_err(|source| {
        RunError::Train {
            what: "training the high-level policy".into(),
            source,
        }
    })?;
    let policy = dir.join(POLICY_FILE);
    export_dqn_policy(&trained.agent, &policy)?;
    crate::plot::write_metrics(&trained.metrics, dir).map_err(|source| RunError::Metrics {
        dir: dir.to_path_buf(),
        source,
    })?;
    absolute_policies(&mut config)?;
    config.high_level = HighLevelEntry {
        policy: PolicyRef::Learned(POLICY_FILE.into()),
    };
    let path = dir.join(HIERARCHY_FILE);
    write_json(&path, &config)?;
    Ok(RunSummary {
        steps: trained.steps,
        episodes: trained.metrics.episodes.len(),
        last_success: last_success(&trained.metrics),
        policy,
        hierarchy: path,
        kept: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_option_takes_ddpgs_defaults_but_stop_and_change_lane() {
        let d = DdpgConfig::default();
        assert_ne!(d.actor_adam.lr, d.critic_adam.lr);
        for kind in OptionKind::ALL {
            let c = option_ddpg_config(kind);
            let expected = match kind {
                OptionKind::Stop => DdpgConfig {
                    actor_adam: d.critic_adam,
                    ..d.clone()
                },
                OptionKind::ChangeLane => DdpgConfig {
                    noise: NoiseConfig::Gaussian { sigma: 0.2 },
                    actor_adam: d.critic_adam,
                    off_policy: OffPolicyConfig {
                        gamma: 0.95,
                        tau: 0.1,
                        ..DdpgConfig::default().off_policy
                    },
                    ..d.clone()
                },
                _ => d.clone(),
            };
            assert_eq!(c, expected, "{kind}");
        }
        assert!(d.off_policy.gamma > 0.95);
        assert_eq!(d.noise, NoiseConfig::Gaussian { sigma: 0.1 });
    }

    #[test]
    fn overrides_replace_the_fields_they_name_and_merge_nested_objects() {
        let c = option_ddpg_config_with(
            OptionKind::Stop,
            r#"{"actor_adam": {"beta1": 0.8}, "batch_size": 32, "target_noise": {"sigma": 0.2, "clip": 0.5}}"#,
        )
        .unwrap()
        .0;
        // Stop's own actor step survives an override of another Adam field
        assert_eq!(
            c.actor_adam.lr,
            option_ddpg_config(OptionKind::Stop).actor_adam.lr
        );
        assert_eq!(c.actor_adam.beta1, 0.8);
        assert_eq!(c.off_policy.batch_size, 32);
        let noise = c.target_noise.unwrap();
        assert_eq!((noise.sigma, noise.clip), (0.2, 0.5));
        let c = option_ddpg_config_with(OptionKind::Stop, r#"{"actor_adam": {"lr": 3e-4}}"#)
            .unwrap()
            .0;
        assert_eq!(c.actor_adam.lr, 3e-4);
        // null sets an optional field to none
        let c = option_ddpg_config_with(OptionKind::KeepLane, r#"{"final_layer_init": null}"#)
            .unwrap()
            .0;
        assert_eq!(c.final_layer_init, None);
        let e = option_ddpg_config_with(OptionKind::KeepLane, r#"{"gama": 0.9}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `gama`"), "{e}");
        let e = option_ddpg_config_with(OptionKind::KeepLane, r#"{"actor_adam": {"lr": "x"}}"#)
            .unwrap_err();
        assert!(e.to_string().contains("invalid type"), "{e}");
        // a former name reads as the current one, over the option's default, and
        // is reported
        let (c, renamed) =
            option_ddpg_config_with(OptionKind::Stop, r#"{"warmup_steps": 77}"#).unwrap();
        assert_eq!(c.off_policy.learning_starts, 77);
        assert_eq!(
            renamed.iter().map(|r| (r.old, r.new)).collect::<Vec<_>>(),
            [("warmup_steps", "learning_starts")]
        );
        let (_, renamed) =
            option_ddpg_config_with(OptionKind::Stop, r#"{"learning_starts": 77}"#).unwrap();
        assert!(renamed.is_empty());
    }

    #[test]
    fn the_high_level_discounts_less_per_decision_and_takes_overrides_over_that() {
        let c = high_dqn_config();
        assert_eq!(c.off_policy.gamma, 0.999);
        assert!(DqnConfig::default().off_policy.gamma < c.off_policy.gamma);
        assert_eq!(
            DqnConfig {
                off_policy: OffPolicyConfig {
                    gamma: DqnConfig::default().off_policy.gamma,
                    ..c.off_policy
                },
                ..c
            },
            DqnConfig::default(),
            "only the discount differs"
        );
        let (c, renamed) =
            high_dqn_config_with(r#"{"batch_size": 32, "adam": {"lr": 1e-3}}"#).unwrap();
        assert!(renamed.is_empty());
        assert_eq!(
            (c.off_policy.gamma, c.off_policy.batch_size, c.adam.lr),
            (0.999, 32, 1e-3)
        );
        assert_eq!(c.adam.beta2, DqnConfig::default().adam.beta2);
        let e = high_dqn_config_with(r#"{"gama": 0.9}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `gama`"), "{e}");
        let (c, renamed) = high_dqn_config_with(r#"{"train_every": 4}"#).unwrap();
        assert_eq!((c.train_freq, renamed.len()), (4, 1));
        // DQN's former end rate: the fraction of the rate the merged config has
        let fraction = |text: &str| {
            let (c, renamed) = high_dqn_config_with(text).unwrap();
            assert_eq!(
                renamed.iter().map(|r| r.old).collect::<Vec<_>>(),
                ["lr_end"]
            );
            c.off_policy.lr_end_fraction
        };
        assert_eq!(fraction(r#"{"lr_end": 0}"#), Some(0.0));
        assert_eq!(fraction(r#"{"lr_end": null}"#), None);
        assert_eq!(fraction(r#"{"lr_end": 7.5e-4}"#), Some(7.5e-4f32 / 1.5e-3));
        let partial = r#"{"lr_end": 1e-4, "adam": {"max_grad_norm": 5}}"#;
        assert_eq!(fraction(partial), Some(1e-4f32 / 1.5e-3), "the base's rate");
        let e = high_dqn_config_with(r#"{"lr_end": 0, "lr_end_fraction": 0}"#).unwrap_err();
        assert!(
            e.to_string().contains("duplicate field `lr_end_fraction`"),
            "{e}"
        );
    }
}
