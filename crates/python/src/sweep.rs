//! The pieces of `wisemove reproduce table2` that a sweep (`python -m
//! wisemove.sweep`, run on Ray) reuses so that a sweep of the Table 2 protocol gives
//! exactly the numbers of the command: the trial seeds, one trial (train, resume,
//! evaluate) in its run directory, the DDPG configuration check, and Table 2's
//! document, its printed text and its chart (all made by the Rust code the
//! command runs, so a sweep prints and writes exactly what the command does).

use std::path::PathBuf;

use pyo3::prelude::*;
use wisemove_experiments::plot::table2_chart;
use wisemove_experiments::reproduce::{
    run_table2_trial, stage_seed as protocol_stage_seed, table2_grid_text as protocol_grid_text,
    table2_scored_cell, table2_trial_seed as protocol_trial_seed, Cells, Table2, TrialScore,
};
use wisemove_experiments::runs::{
    config_over, option_ddpg_config, option_ddpg_config_with, LowRun, PlanDirError,
};
use wisemove_options::Profile;
use wisemove_rl::{DdpgConfig, NoProgress};

use crate::convert::{json_like, json_object, runtime_error, value_error, warn_renamed};
use crate::options::option_kind;

/// The seed derived from `seed` and a place `parts` (splitmix64 folded over
/// them), as every protocol of `wisemove reproduce` derives its runs' seeds.
#[pyfunction]
pub fn stage_seed(seed: u64, parts: Vec<u64>) -> u64 {
    protocol_stage_seed(seed, &parts)
}

/// The training seed of Table 2's trial `trial` of `option` with or without the
/// additional LTL under the protocol seed `seed`; `ValueError` for an unknown
/// option.
#[pyfunction]
pub fn table2_trial_seed(
    seed: u64,
    option: &str,
    additional_ltl: bool,
    trial: usize,
) -> PyResult<u64> {
    Ok(protocol_trial_seed(
        seed,
        option_kind(option)?,
        additional_ltl,
        trial,
    ))
}

/// One trial of [`table2_layout`]: `(additional_ltl, option, trial, seed, name)`.
type TrialTuple = (bool, String, usize, u64, String);

/// Table 2's trials in `reproduce table2`'s order (`table2_layout`): for the rows
/// in `additional_ltl` (without, then with), the `options` in order, `trials` per
/// cell; a list of `(additional_ltl, option, trial, seed, name)`, `name` being
/// `{with|without}/{option}/trial-{t}`. `ValueError` for an unknown option.
#[pyfunction]
pub fn table2_layout(
    options: Vec<String>,
    additional_ltl: Vec<bool>,
    trials: usize,
    seed: u64,
) -> PyResult<Vec<TrialTuple>> {
    let kinds = options
        .iter()
        .map(|o| option_kind(o))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(
        wisemove_experiments::reproduce::table2_layout(&kinds, &additional_ltl, trials, seed)
            .into_iter()
            .map(|p| {
                (
                    p.additional_ltl,
                    p.kind.name().to_string(),
                    p.trial,
                    p.seed,
                    p.name,
                )
            })
            .collect(),
    )
}

/// Makes the folder `dir` ready for the planned run whose plan is the JSON text
/// `wanted` (of `what`, `"sweep"` say), recorded in `dir/plan_file`:
/// `prepare_plan_dir`, with `former` (JSON text) what an older plan file without
/// a field meant. Whether the folder held the plan already; `ValueError` with
/// what is wrong with the folder, ending in `mismatch_hint` when the folder
/// holds another plan.
#[pyfunction]
#[pyo3(signature = (dir, what, plan_file, wanted, former=None, mismatch_hint=None))]
pub fn prepare_plan_dir(
    dir: PathBuf,
    what: &str,
    plan_file: &str,
    wanted: &str,
    former: Option<&str>,
    mismatch_hint: Option<&str>,
) -> PyResult<bool> {
    let parse = |text: &str, name: &str| -> PyResult<serde_json::Value> {
        serde_json::from_str(text).map_err(|e| value_error(format!("{name}: {e}")))
    };
    let wanted = parse(wanted, "wanted")?;
    let former = former.map(|f| parse(f, "former")).transpose()?;
    wisemove_experiments::runs::prepare_plan_dir(&dir, what, plan_file, &wanted, former.as_ref())
        .map_err(|e| match (&e, mismatch_hint) {
            (PlanDirError::Mismatch { .. }, Some(hint)) => value_error(format!("{e}; {hint}")),
            _ => value_error(e.to_string()),
        })
}

/// A DDPG configuration: the dict `config` of `DdpgConfig` fields over the
/// defaults of `option`'s low-level runs (`option_ddpg_config`; without `option`,
/// the plain `DdpgConfig` defaults), checked (an unknown field, an unknown option
/// or an out-of-range value raises `ValueError` naming it); the whole
/// configuration as a dict.
#[pyfunction]
#[pyo3(signature = (config=None, option=None))]
pub fn ddpg_config<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    option: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    let base = match option {
        Some(name) => option_ddpg_config(option_kind(name)?),
        None => DdpgConfig::default(),
    };
    let config = match config.filter(|c| !c.is_none()) {
        None => base,
        Some(c) => {
            // `config_over` merges over the defaults from text (renames included);
            // the dict is written out here, in Rust
            let text = json_object(c, "ddpg")?.to_string();
            let (config, renamed) =
                config_over(&base, &text).map_err(|e| value_error(format!("ddpg: {e}")))?;
            warn_renamed("ddpg", &renamed)?;
            config
        }
    };
    config.validate().map_err(value_error)?;
    json_like(pythonize::pythonize(py, &config))
}

/// One Table 2 trial in the run directory `dir`, as `wisemove reproduce table2`
/// runs each: trains `option` with DDPG for `steps` steps from `seed` (resuming
/// from the checkpoint in `dir` if one is there, skipping training if the policy
/// is), then evaluates it on `episodes` option episodes from `eval_seed` (skipped
/// if `dir` holds its `evaluation.json`), under the training `profile`
/// (`verdict`, the command's default, or `shaped`); `config` is a dict of
/// `DdpgConfig` fields over the option's defaults. The GIL is released meanwhile.
/// Returns the trial's success, %. Bad settings raise `ValueError`, a failed run
/// `RuntimeError`.
#[pyfunction]
#[pyo3(signature = (dir, option, additional_ltl, steps, seed, episodes, eval_seed, config=None, checkpoint_every=10_000, profile="verdict"))]
#[allow(clippy::too_many_arguments)]
pub fn table2_trial(
    py: Python<'_>,
    dir: PathBuf,
    option: &str,
    additional_ltl: bool,
    steps: usize,
    seed: u64,
    episodes: u64,
    eval_seed: u64,
    config: Option<&Bound<'_, PyAny>>,
    checkpoint_every: usize,
    profile: &str,
) -> PyResult<f64> {
    let kind = option_kind(option)?;
    let profile = Profile::from_name(profile).map_err(value_error)?;
    if steps == 0 {
        return Err(value_error("steps must be at least 1"));
    }
    if episodes == 0 {
        return Err(value_error("episodes must be at least 1"));
    }
    if checkpoint_every == 0 {
        return Err(value_error("checkpoint_every must be at least 1"));
    }
    let config = match config.filter(|c| !c.is_none()) {
        None => option_ddpg_config(kind),
        Some(c) => {
            let text = json_object(c, "ddpg")?.to_string();
            let (config, renamed) = option_ddpg_config_with(kind, &text)
                .map_err(|e| value_error(format!("ddpg: {e}")))?;
            warn_renamed("ddpg", &renamed)?;
            config
        }
    };
    config.validate().map_err(value_error)?;
    let run = LowRun {
        steps,
        additional_ltl,
        seed,
        config,
        ..LowRun::fresh(kind, profile)
    };
    let stage = dir.display().to_string();
    py.detach(|| {
        run_table2_trial(
            &dir,
            &stage,
            &run,
            episodes,
            eval_seed,
            checkpoint_every,
            &NoProgress,
        )
        .map(|score| score.success)
        // the message only: the error itself is large to carry out of the closure
        .map_err(|e| e.to_string())
    })
    .map_err(runtime_error)
}

/// One option's trials as Python gives them: its name, then per trial in order its
/// success, its additional-LTL violations and its waited share (%; `None` for an
/// evaluation without failure classes).
type ScoredRow = (String, Vec<f64>, Vec<f64>, Vec<Option<f64>>);

/// A row of Table 2 from [`ScoredRow`]s, each cell as `run_table2` makes it.
fn scored_cells(row: Vec<ScoredRow>) -> PyResult<Cells> {
    row.into_iter()
        .map(|(name, values, violations, waited)| {
            let kind = option_kind(&name)?;
            if values.len() != violations.len() || values.len() != waited.len() {
                return Err(value_error(format!(
                    "{name}: {} success values, {} violation rates, {} waited shares",
                    values.len(),
                    violations.len(),
                    waited.len()
                )));
            }
            let scores: Vec<TrialScore> = values
                .into_iter()
                .zip(violations)
                .zip(waited)
                .map(|((success, additional_ltl_violation), waited)| TrialScore {
                    success,
                    additional_ltl_violation,
                    waited,
                })
                .collect();
            Ok((kind.name().to_string(), table2_scored_cell(&scores)))
        })
        .collect::<PyResult<Vec<_>>>()
        .map(Cells)
}

fn parse_table(doc: &Bound<'_, PyAny>) -> PyResult<Table2> {
    let value = json_object(doc, "a Table 2 document")?;
    serde_json::from_value(value).map_err(|e| value_error(format!("a Table 2 document: {e}")))
}

/// The document of `wisemove reproduce table2` (`table2.json`) as a dict, from the
/// rows `with_ltl` and `without_ltl` (per option, in the paper's order: its name,
/// its trials' success values and their additional-LTL violations, %) and the
/// settings; every cell computed as the command computes it. An unknown option or
/// profile raises `ValueError`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn table2_document<'py>(
    py: Python<'py>,
    with_ltl: Vec<ScoredRow>,
    without_ltl: Vec<ScoredRow>,
    steps: usize,
    episodes: u64,
    trials: usize,
    seed: u64,
    evaluation_seed: u64,
    profile: &str,
    wall_seconds: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let table = Table2 {
        table: 2,
        with: scored_cells(with_ltl)?,
        without: scored_cells(without_ltl)?,
        steps,
        episodes,
        trials,
        seed,
        evaluation_seed,
        profile: Profile::from_name(profile).map_err(value_error)?,
        // the sweep trains on the shipped spec and parameters
        own_setup: false,
        wall_seconds,
    };
    json_like(pythonize::pythonize(py, &table))
}

/// Table 2 as `wisemove reproduce table2` prints it, from its document
/// `doc` (a dict, as `table2_document` makes it; other fields are ignored), with
/// `trained` stages run and `cached` already done. A malformed document raises
/// `ValueError`.
#[pyfunction]
pub fn table2_text(doc: &Bound<'_, PyAny>, trained: u64, cached: u64) -> PyResult<String> {
    Ok(parse_table(doc)?.text(trained, cached))
}

/// Table 2 per grid point, as a sweep with a grid prints it, from `(label,
/// document)` per point (each a `table2_document`), with `trained` stages run and
/// `cached` already done.
#[pyfunction]
pub fn table2_grid_text(
    points: Vec<(String, Bound<'_, PyAny>)>,
    trained: u64,
    cached: u64,
) -> PyResult<String> {
    let points = points
        .into_iter()
        .map(|(label, doc)| Ok((label, parse_table(&doc)?)))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(protocol_grid_text(&points, trained, cached))
}

/// Writes the chart of `wisemove reproduce table2` (`table2.png`) of the document
/// `doc` (a `table2_document` dict) to `path`.
#[pyfunction]
pub fn table2_png(path: PathBuf, doc: &Bound<'_, PyAny>) -> PyResult<()> {
    let table = parse_table(doc)?;
    wisemove_worlds::render::write_png(&table2_chart(&table), &path).map_err(runtime_error)
}

/// Writes `text`, one JSON document (the sweep serialises it), to `path` as it is,
/// atomically, through the workspace's one writer (`wisemove_host::json`: a
/// temporary sibling, fsynced, renamed over `path`, the folder fsynced). A text
/// that is not JSON raises `ValueError`, a failed write `OSError`; either leaves
/// `path` as it was.
///
/// It takes the text, not a dict, because the text is the file: the sweep writes
/// its files as Python's `json.dumps(value, indent=2)` formats them, and this
/// writer keeps them byte for byte; only the atomic write is Rust's.
#[pyfunction]
pub fn write_json_atomic(path: PathBuf, text: &str) -> PyResult<()> {
    wisemove_host::json::write_text(&path, text).map_err(|e| {
        if e.source.kind() == std::io::ErrorKind::InvalidData {
            value_error(e.to_string())
        } else {
            pyo3::exceptions::PyOSError::new_err(e.to_string())
        }
    })
}

/// Registers this module's functions and constants.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(stage_seed, m)?)?;
    m.add_function(wrap_pyfunction!(table2_trial_seed, m)?)?;
    m.add_function(wrap_pyfunction!(table2_layout, m)?)?;
    m.add_function(wrap_pyfunction!(prepare_plan_dir, m)?)?;
    m.add_function(wrap_pyfunction!(ddpg_config, m)?)?;
    m.add_function(wrap_pyfunction!(table2_trial, m)?)?;
    m.add_function(wrap_pyfunction!(table2_document, m)?)?;
    m.add_function(wrap_pyfunction!(table2_text, m)?)?;
    m.add_function(wrap_pyfunction!(table2_grid_text, m)?)?;
    m.add_function(wrap_pyfunction!(table2_png, m)?)?;
    m.add_function(wrap_pyfunction!(write_json_atomic, m)?)?;
    Ok(())
}
