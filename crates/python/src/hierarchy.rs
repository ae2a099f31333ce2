//! Hierarchies from Python: load a hierarchy file, act, run and evaluate episodes
//! (with or without MCTS), and train (`train low` / `train high`).

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::PyDict;
use wisemove_experiments::evaluate::{
    evaluate_hierarchy_records, evaluate_option_with, write_jsonl_file, EvalPlan,
};
use wisemove_experiments::runs::{
    self, start_or_resume, HighRun, LowRun, RunError, RunSummary, Selection,
};
use wisemove_options::{
    run_hierarchy_episode_with, Decide, HierarchyConfig, OptionKind, OptionMask, PlannerConfig,
    Planning, ShieldConfig,
};
use wisemove_planning::planner::{Override, OverrideError, Overrides, ShieldOverride};
use wisemove_planning::Planner;
use wisemove_rl::NoProgress;
use wisemove_worlds::{PredictionModel, World};

use crate::convert::{json_like, json_object, runtime_error, value_error, warn_renamed};
use crate::options::{load, option_kind, HighLevelEnv, Loaded};

/// The planning of `config` with overrides, as `wisemove evaluate --mcts-*
/// --shield` combines them ([`Overrides`]); an error names the keyword argument.
fn planning(
    config: &HierarchyConfig,
    options: OptionMask,
    iterations: Option<u32>,
    depth: Option<u32>,
    exploration: Option<f64>,
) -> PyResult<Planning> {
    let overrides = Overrides {
        iterations,
        depth,
        exploration,
        shield: None,
        model: None,
    };
    overrides
        .apply(&config.planning(), options)
        .map_err(|e| match e {
            OverrideError::Value { which, message } => {
                let name = match which {
                    Override::Iterations => "mcts_iterations",
                    Override::Depth => "mcts_depth",
                    Override::Exploration => "mcts_exploration",
                };
                value_error(format!("{name}: {message}"))
            }
            OverrideError::NoMcts => value_error(
                "mcts_depth/mcts_exploration: the hierarchy has no MCTS planner; give mcts_iterations",
            ),
            OverrideError::File(e) => value_error(e),
        })
}

/// A `shield=` keyword argument as an override: `True` keeps the file's shield or
/// turns the default one on, `False` turns it off, a dict is a shield block (its
/// `kind` `"option"` when left out; a `believed_scenario` file is read relative to
/// the working directory, and checked against `world`).
fn shield_override(
    shield: &Bound<'_, PyAny>,
    world: wisemove_worlds::WorldKind,
) -> PyResult<ShieldOverride> {
    if let Ok(on) = shield.extract::<bool>() {
        return Ok(if on {
            ShieldOverride::On
        } else {
            ShieldOverride::Off
        });
    }
    let mut block: serde_json::Value =
        pythonize::depythonize(shield).map_err(|e| value_error(format!("shield: {e}")))?;
    if let Some(map) = block.as_object_mut() {
        map.entry("kind").or_insert_with(|| "option".into());
    }
    let mut parsed: ShieldConfig =
        serde_json::from_value(block).map_err(|e| value_error(format!("shield: {e}")))?;
    if let ShieldConfig::Option(o) = &mut parsed {
        if let Some(setting) = &mut o.believed_scenario {
            setting
                .resolve(o.model, Path::new("."), world)
                .map_err(|e| value_error(format!("shield.believed_scenario: {e}")))?;
        }
    }
    Ok(ShieldOverride::Block(parsed))
}

/// Applies the `shield=` and `model=` keyword arguments (`None`: the file's) to a
/// loaded hierarchy's planner and shield, as `--shield`/`--no-shield` and
/// `--model` do: one [`Overrides`], checked against the hierarchy's options; an
/// error names the keyword or the field.
pub fn apply_planning_args(
    loaded: &mut Loaded,
    shield: Option<&Bound<'_, PyAny>>,
    model: Option<&str>,
) -> PyResult<()> {
    let overrides = Overrides {
        shield: shield
            .map(|s| shield_override(s, loaded.config.scenario.world))
            .transpose()?,
        model: model
            .map(|name| {
                PredictionModel::from_name(name).map_err(|e| value_error(format!("model: {e}")))
            })
            .transpose()?,
        ..Overrides::default()
    };
    let planning = overrides
        .apply(&loaded.config.planning(), loaded.hierarchy.options())
        .map_err(value_error)?;
    loaded.config.planner = planning.planner;
    loaded.config.shield = planning.shield;
    Ok(())
}

/// A hierarchy of options: its low-level policies (programmed or learned), its
/// high-level policy, its planner, scenario and parameters.
///
/// `Hierarchy(path=None)` loads a hierarchy JSON file (`None`: every policy
/// programmed, as `configs/programmed.json`); a malformed file, an unknown field or
/// option, or a missing or corrupt weights file raises `ValueError` naming the
/// file and the entry.
#[pyclass(module = "wisemove._wisemove")]
pub struct Hierarchy {
    loaded: Loaded,
    path: Option<String>,
}

#[pymethods]
impl Hierarchy {
    #[new]
    #[pyo3(signature = (path=None, shield=None, model=None))]
    fn new(
        path: Option<&str>,
        shield: Option<&Bound<'_, PyAny>>,
        model: Option<&str>,
    ) -> PyResult<Hierarchy> {
        let mut loaded = load(path)?;
        apply_planning_args(&mut loaded, shield, model)?;
        Ok(Hierarchy {
            loaded,
            path: path.map(str::to_string),
        })
    }

    /// The option (its name) the high-level policy, or the planner with
    /// `mcts_iterations`, chooses on the current state of `env` (a high-level
    /// environment). With MCTS the search is seeded from the world's episode seed
    /// and step, so it is deterministic.
    #[pyo3(signature = (env, mcts_iterations=None, mcts_depth=None, mcts_exploration=None))]
    fn act(
        &self,
        py: Python<'_>,
        env: PyRef<'_, HighLevelEnv>,
        mcts_iterations: Option<u32>,
        mcts_depth: Option<u32>,
        mcts_exploration: Option<f64>,
    ) -> PyResult<&'static str> {
        let base = HierarchyConfig {
            planner: PlannerConfig::None,
            ..self.loaded.config.clone()
        };
        let p = planning(
            &base,
            self.loaded.hierarchy.options(),
            mcts_iterations,
            mcts_depth,
            mcts_exploration,
        )?;
        let world = env.world();
        if world.is_over() {
            return Err(runtime_error(
                "the episode is over: reset the environment first",
            ));
        }
        let h = &self.loaded.hierarchy;
        let available = h.available(world);
        if available.is_empty() {
            return Err(runtime_error("no option is available on this state"));
        }
        let seed = world.seed() ^ u64::from(world.step_count()).rotate_left(32);
        let kind = py.detach(|| -> Result<OptionKind, String> {
            let mut d = Planner::new(&p, h.options()).map_err(|e| e.to_string())?;
            d.start_episode(seed);
            d.decide(h, world, available)
                .map(|(k, _)| k)
                .map_err(|e| e.to_string())
        });
        kind.map(|k| k.name()).map_err(runtime_error)
    }

    /// One episode from `seed`, the options chosen by the file's planner (or MCTS
    /// with `mcts_iterations`; 0: the high-level policy); returns a dict with
    /// `outcome`, `reason`, `steps`, `options_run`, `terminations` (option, reason)
    /// and, with `trace=True`, `trace` (the JSON Lines text `wisemove episode
    /// --hierarchy FILE --trace` writes).
    #[pyo3(signature = (seed=0, mcts_iterations=None, mcts_depth=None, mcts_exploration=None, trace=false))]
    fn episode<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        mcts_iterations: Option<u32>,
        mcts_depth: Option<u32>,
        mcts_exploration: Option<f64>,
        trace: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = planning(
            &self.loaded.config,
            self.loaded.hierarchy.options(),
            mcts_iterations,
            mcts_depth,
            mcts_exploration,
        )?;
        let l = &self.loaded;
        let result = py.detach(|| -> Result<_, String> {
            let mut d = Planner::new(&p, l.hierarchy.options()).map_err(|e| e.to_string())?;
            let mut world = World::new(l.config.scenario.clone()).map_err(|e| e.to_string())?;
            let r = run_hierarchy_episode_with(&l.hierarchy, &mut world, seed, trace, &mut d)
                .map_err(|e| e.to_string())?;
            let text = match &r.trace {
                Some(t) => {
                    let mut out = Vec::new();
                    t.write_jsonl(&mut out).map_err(|e| e.to_string())?;
                    Some(String::from_utf8(out).map_err(|e| e.to_string())?)
                }
                None => None,
            };
            Ok((r, text))
        });
        let (r, text) = result.map_err(runtime_error)?;
        let d = PyDict::new(py);
        d.set_item("outcome", r.outcome.kind().as_str())?;
        d.set_item("reason", &r.outcome.reason)?;
        d.set_item("steps", r.steps)?;
        d.set_item("options_run", r.options_run)?;
        let terms: Vec<(&str, &str)> = r
            .terminations
            .iter()
            .map(|(k, t)| (k.name(), t.reason()))
            .collect();
        d.set_item("terminations", terms)?;
        if let Some(t) = text {
            d.set_item("trace", t)?;
        }
        Ok(d)
    }

    /// Evaluates `episodes` episodes (seeds `seed`, `seed + 1`, …) on `jobs`
    /// threads with the GIL released; returns, as a dict, the report
    /// `wisemove evaluate --hierarchy FILE --json` writes (the results do not
    /// depend on `jobs`). With `records`, the report gains `records`: every
    /// episode's record, the lines `--episodes-out` writes; `episodes_out` writes
    /// those lines to that file (its folder must exist; checked before the work).
    #[pyo3(signature = (episodes=1000, seed=0, jobs=1, mcts_iterations=None, mcts_depth=None, mcts_exploration=None, records=false, episodes_out=None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        episodes: u64,
        seed: u64,
        jobs: usize,
        mcts_iterations: Option<u32>,
        mcts_depth: Option<u32>,
        mcts_exploration: Option<f64>,
        records: bool,
        episodes_out: Option<PathBuf>,
    ) -> PyResult<Bound<'py, PyAny>> {
        check_plan(episodes, jobs)?;
        if let Some(out) = &episodes_out {
            check_output_file(out, "episodes_out")?;
        }
        let p = planning(
            &self.loaded.config,
            self.loaded.hierarchy.options(),
            mcts_iterations,
            mcts_depth,
            mcts_exploration,
        )?;
        let plan = EvalPlan::new(episodes, seed, jobs);
        let l = &self.loaded;
        let e = py
            .detach(|| {
                evaluate_hierarchy_records(&l.hierarchy, &l.config.scenario, &plan, &p, &NoProgress)
            })
            .map_err(runtime_error)?;
        if let Some(out) = &episodes_out {
            write_jsonl_file(out, &e.episodes)
                .map_err(|err| runtime_error(format!("episodes_out {}: {err}", out.display())))?;
        }
        let report = json_like(pythonize::pythonize(py, &e.report))?;
        if records {
            report.set_item("records", json_like(pythonize::pythonize(py, &e.episodes))?)?;
        }
        Ok(report)
    }

    /// Evaluates `option` in its own environment with this hierarchy's policy for
    /// it (and its scenario, parameters and additional-LTL setting); returns, as a
    /// dict, the report `wisemove evaluate --option NAME --hierarchy FILE --json`
    /// writes.
    #[pyo3(signature = (option, episodes=1000, seed=0, jobs=1))]
    fn evaluate_option<'py>(
        &self,
        py: Python<'py>,
        option: &str,
        episodes: u64,
        seed: u64,
        jobs: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        check_plan(episodes, jobs)?;
        let kind = option_kind(option)?;
        let l = &self.loaded;
        let policy = l.hierarchy.low[kind.index()]
            .as_deref()
            .ok_or_else(|| value_error(format!("option {kind} is not in the hierarchy")))?;
        let plan = EvalPlan::new(episodes, seed, jobs);
        let r = py
            .detach(|| {
                evaluate_option_with(
                    kind,
                    policy,
                    &l.config.scenario,
                    &l.hierarchy.library,
                    &plan,
                    &NoProgress,
                )
            })
            .map_err(runtime_error)?;
        json_like(pythonize::pythonize(py, &r))
    }

    /// The names of the options in the hierarchy.
    #[getter]
    fn options(&self) -> Vec<&'static str> {
        self.loaded
            .hierarchy
            .options()
            .iter()
            .map(|k| k.name())
            .collect()
    }

    /// The hierarchy file's path (`None` for the programmed one).
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.clone()
    }

    /// The parsed hierarchy file as a dict (paths resolved).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_like(pythonize::pythonize(py, &self.loaded.config))
    }

    /// The hierarchy's scenario, every field, as a dict.
    #[getter]
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::world::scenario_dict(py, &self.loaded.config.scenario)
    }
}

/// Refuses, before any work, an output file path that is a folder or whose folder
/// does not exist (`what` names the argument).
fn check_output_file(path: &Path, what: &str) -> PyResult<()> {
    if path.is_dir() {
        return Err(value_error(format!(
            "{what} {}: is a folder, not a file",
            path.display()
        )));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        return Err(value_error(format!(
            "{what} {}: {} is not a folder",
            path.display(),
            folder.display()
        )));
    }
    Ok(())
}

fn check_plan(episodes: u64, jobs: usize) -> PyResult<()> {
    if episodes == 0 {
        return Err(value_error("episodes must be at least 1"));
    }
    if jobs == 0 {
        return Err(value_error("jobs must be at least 1"));
    }
    Ok(())
}

/// A `RunError` as a Python exception: bad settings are `ValueError`, training and
/// file failures `RuntimeError`.
fn run_error(e: RunError) -> PyErr {
    match e {
        RunError::Option(_) | RunError::NoCheckpoint { .. } | RunError::ParseRun { .. } => {
            value_error(e)
        }
        e => runtime_error(e),
    }
}

fn summary<'py>(py: Python<'py>, dir: &Path, s: &RunSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("dir", dir.display().to_string())?;
    d.set_item("steps", s.steps)?;
    d.set_item("episodes", s.episodes)?;
    d.set_item("success_rate", s.last_success)?;
    d.set_item("policy", s.policy.display().to_string())?;
    d.set_item("hierarchy", s.hierarchy.display().to_string())?;
    match s.kept {
        Some(k) => {
            let kept = PyDict::new(py);
            kept.set_item("step", k.step)?;
            kept.set_item("success", k.success)?;
            d.set_item("kept", kept)?;
        }
        None => d.set_item("kept", py.None())?,
    }
    Ok(d)
}

/// `wisemove train low`: trains `option`'s low-level policy with DDPG in its own
/// environment into `out` (or continues the run in `resume`), with the GIL
/// released; returns a summary dict (`dir`, `steps`, `episodes`, `success_rate`,
/// `policy`, `hierarchy`, `kept`). The directory holds what the CLI writes.
/// `scenario`: a dict of scenario overrides; `config`: a dict of `DdpgConfig`
/// fields over the option's defaults (nested dicts field by field); `params`: a
/// dict of the options' constants over their defaults (`--params`).
#[pyfunction]
#[pyo3(signature = (option=None, out=None, steps=None, seed=0, additional_ltl=true, scenario=None, config=None, resume=None, checkpoint_every=10_000, validations=None, validation_episodes=200, validate_in_hierarchy=false, params=None, spec=None, profile="shaped"))]
#[allow(clippy::too_many_arguments)]
pub fn train_low<'py>(
    py: Python<'py>,
    option: Option<&str>,
    out: Option<PathBuf>,
    steps: Option<usize>,
    seed: u64,
    additional_ltl: bool,
    scenario: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    resume: Option<PathBuf>,
    checkpoint_every: usize,
    validations: Option<usize>,
    validation_episodes: usize,
    validate_in_hierarchy: bool,
    params: Option<&Bound<'py, PyAny>>,
    spec: Option<&Bound<'py, PyAny>>,
    profile: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let profile = wisemove_options::Profile::from_name(profile).map_err(value_error)?;
    // the profile's default selection (the verdict profile keeps the last policy)
    let validations = validations.unwrap_or(Selection::for_profile(profile).validations);
    if validations > 0 && validation_episodes == 0 {
        return Err(value_error(
            "validation_episodes=0: give at least 1 (or validations=0 to keep the last policy)",
        ));
    }
    let fresh = || -> PyResult<(PathBuf, LowRun)> {
        let (Some(name), Some(out)) = (option, out.as_ref()) else {
            return Err(value_error(
                "give option and out (or resume=DIR to continue a run)",
            ));
        };
        let kind = option_kind(name)?;
        let scenario = match scenario.filter(|s| !s.is_none()) {
            None => None,
            Some(s) => Some(crate::world::scenario_of(json_object(s, "scenario")?)?),
        };
        let world = scenario.as_ref().map(|s| s.world).unwrap_or_default();
        let params = match params.filter(|p| !p.is_none()) {
            None => None,
            Some(p) => Some(crate::options::parse_params(Some(p))?),
        };
        let mut run = LowRun::fresh(kind, profile);
        if let Some(steps) = steps {
            run.steps = steps;
        }
        run.additional_ltl = additional_ltl;
        run.seed = seed;
        run.scenario = scenario;
        run.params = params;
        run.spec = match spec {
            Some(s) if !s.is_none() => Some(crate::spec::spec_arg(Some(s), world)?),
            _ => None,
        };
        if let Some(c) = config.filter(|c| !c.is_none()) {
            // the library merges the fields over the defaults from text (renames
            // included); the dict is written out here, in Rust
            let text = json_object(c, "config")?.to_string();
            let (config, renamed) = runs::option_ddpg_config_with(kind, &text)
                .map_err(|e| value_error(format!("DDPG config: {e}")))?;
            warn_renamed("DDPG config", &renamed)?;
            run.config = config;
        }
        run.selection = Selection {
            validations,
            episodes: validation_episodes,
            in_hierarchy: validate_in_hierarchy,
        };
        run.check().map_err(value_error)?;
        Ok((out.clone(), run))
    };
    let (dir, run, resumed) =
        start_or_resume(resume.as_deref(), steps, || fresh().map_err(PyErrWrap))
            .map_err(|e| e.0)?;
    let s = py
        .detach(|| runs::train_low(&dir, &run, resumed, checkpoint_every, &NoProgress))
        .map_err(run_error)?;
    summary(py, &dir, &s)
}

impl From<RunError> for PyErrWrap {
    fn from(e: RunError) -> Self {
        PyErrWrap(run_error(e))
    }
}

/// A Python error that `start_or_resume` can produce from a `RunError`.
pub struct PyErrWrap(pub PyErr);

/// `wisemove train high`: trains the high-level policy with double DQN over the
/// options of the hierarchy file `hierarchy` into `out` (or continues `resume`),
/// with the GIL released; returns a summary dict as `train_low` does. `config`: a
/// dict of `DqnConfig` fields over the high level's defaults.
#[pyfunction]
#[pyo3(signature = (hierarchy=None, out=None, steps=None, seed=0, config=None, resume=None, checkpoint_every=2_000))]
#[allow(clippy::too_many_arguments)]
pub fn train_high<'py>(
    py: Python<'py>,
    hierarchy: Option<PathBuf>,
    out: Option<PathBuf>,
    steps: Option<usize>,
    seed: u64,
    config: Option<&Bound<'py, PyAny>>,
    resume: Option<PathBuf>,
    checkpoint_every: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let fresh = || -> PyResult<(PathBuf, HighRun)> {
        let (Some(file), Some(out)) = (hierarchy.as_ref(), out.as_ref()) else {
            return Err(value_error(
                "give hierarchy and out (or resume=DIR to continue a run)",
            ));
        };
        let file = std::fs::canonicalize(file)
            .map_err(|e| value_error(format!("hierarchy file {}: {e}", file.display())))?;
        let run = HighRun {
            hierarchy: file,
            steps: steps.unwrap_or(20_000),
            seed,
            config: match config.filter(|c| !c.is_none()) {
                None => runs::high_dqn_config(),
                Some(c) => {
                    let text = json_object(c, "config")?.to_string();
                    let (config, renamed) = runs::high_dqn_config_with(&text)
                        .map_err(|e| value_error(format!("DQN config: {e}")))?;
                    warn_renamed("DQN config", &renamed)?;
                    config
                }
            },
            terminate_on: None,
        };
        run.check().map_err(value_error)?;
        Ok((out.clone(), run))
    };
    // a fresh run loads its hierarchy before the output folder is made
    let mut fresh_hierarchy = None;
    let (dir, run, resumed) = start_or_resume(resume.as_deref(), steps, || {
        let (out, run) = fresh().map_err(PyErrWrap)?;
        let path = run.hierarchy.display().to_string();
        fresh_hierarchy = Some(load(Some(&path)).map_err(PyErrWrap)?);
        Ok((out, run))
    })
    .map_err(|e: PyErrWrap| e.0)?;
    let loaded = match fresh_hierarchy {
        Some(loaded) => loaded,
        None => load(Some(&run.hierarchy.display().to_string()))?,
    };
    let s = py
        .detach(|| {
            runs::train_high(
                &dir,
                &run,
                loaded.config,
                loaded.hierarchy,
                resumed,
                checkpoint_every,
                &NoProgress,
            )
        })
        .map_err(run_error)?;
    summary(py, &dir, &s)
}
