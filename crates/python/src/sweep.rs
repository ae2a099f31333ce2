//! The pieces of `wisemove reproduce table2` that a sweep (`python -m
//! wisemove.sweep`, run on Ray) reuses so that a sweep of the Table 2 protocol gives
//! exactly the numbers of the command: the trial seeds, one trial (train, resume,
//! evaluate) in its run directory, the cells' statistics, the DDPG configuration
//! check and the chart.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use wisemove_experiments::reproduce::{
    run_table2_trial, stage_seed as protocol_stage_seed, table2_cell as protocol_cell,
    table2_chart, table2_trial_seed as protocol_trial_seed, Cells, Table2, PAPER_TABLE2_WITH,
    PAPER_TABLE2_WITHOUT,
};
use wisemove_experiments::runs::{
    config_over, option_ddpg_config, option_ddpg_config_with, LowRun, Selection,
};
use wisemove_options::Profile;
use wisemove_rl::DdpgConfig;

use crate::convert::{runtime_error, value_error, warn_renamed};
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

/// A DDPG configuration: the JSON object `config_json` over the defaults of
/// `option`'s low-level runs (`option_ddpg_config`; without `option`, the plain
/// `DdpgConfig` defaults), checked (an unknown field, an unknown option or an
/// out-of-range value raises `ValueError` naming it); the whole configuration as
/// JSON.
#[pyfunction]
#[pyo3(signature = (config_json=None, option=None))]
pub fn ddpg_config_json(config_json: Option<&str>, option: Option<&str>) -> PyResult<String> {
    let base = match option {
        Some(name) => option_ddpg_config(option_kind(name)?),
        None => DdpgConfig::default(),
    };
    let config = match config_json {
        None => base,
        Some(t) => {
            let (config, renamed) =
                config_over(&base, t).map_err(|e| value_error(format!("ddpg: {e}")))?;
            warn_renamed("ddpg", &renamed)?;
            config
        }
    };
    config.validate().map_err(value_error)?;
    serde_json::to_string(&config).map_err(runtime_error)
}

/// One Table 2 trial in the run directory `dir`, as `wisemove reproduce table2`
/// runs each: trains `option` with DDPG for `steps` steps from `seed` (resuming
/// from the checkpoint in `dir` if one is there, skipping training if the policy
/// is), then evaluates it on `episodes` option episodes from `eval_seed` (skipped
/// if `dir` holds its `evaluation.json`). The GIL is released meanwhile. Returns
/// the trial's success, %. Bad settings raise `ValueError`, a failed run
/// `RuntimeError`.
#[pyfunction]
#[pyo3(signature = (dir, option, additional_ltl, steps, seed, episodes, eval_seed, config_json=None, checkpoint_every=10_000, profile="shaped"))]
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
    config_json: Option<&str>,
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
    let config = match config_json {
        None => option_ddpg_config(kind),
        Some(t) => {
            let (config, renamed) =
                option_ddpg_config_with(kind, t).map_err(|e| value_error(format!("ddpg: {e}")))?;
            warn_renamed("ddpg", &renamed)?;
            config
        }
    };
    config.validate().map_err(value_error)?;
    let run = LowRun {
        option: kind.name().into(),
        steps,
        additional_ltl,
        seed,
        scenario: None,
        params: None,
        spec: None,
        profile,
        config,
        // the verdict profile keeps the last policy; shaped trials select as
        // reproduce does
        selection: match profile {
            Profile::Verdict => Selection {
                validations: 0,
                ..Selection::default()
            },
            Profile::Shaped => Selection::default(),
        },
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
            &|_| {},
        )
        .map(|score| score.success)
        // the message only: the error itself is large to carry out of the closure
        .map_err(|e| e.to_string())
    })
    .map_err(runtime_error)
}

/// A Table 2 cell from its trials' success values (%, in trial order) and,
/// optionally, each trial's additional-LTL violations (%): a dict of `mean`, `std`
/// (population), `trials`, `values`, `interval95` and (with violations)
/// `additional_ltl_violation` (their mean), computed as `wisemove reproduce
/// table2` computes them.
#[pyfunction]
#[pyo3(signature = (values, violations=None))]
pub fn table2_cell<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    violations: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = protocol_cell(values);
    let d = PyDict::new(py);
    d.set_item("mean", c.mean)?;
    d.set_item("std", c.std)?;
    d.set_item("trials", c.trials)?;
    d.set_item("values", c.values)?;
    d.set_item("interval95", c.interval95.to_vec())?;
    if let Some(v) = violations.filter(|v| !v.is_empty()) {
        d.set_item(
            "additional_ltl_violation",
            v.iter().sum::<f64>() / v.len() as f64,
        )?;
    }
    Ok(d)
}

/// The paper's Table 2: `{"with": {option: (mean, std)}, "without": {...}}`, %.
#[pyfunction]
pub fn paper_table2<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (row, values) in [
        ("with", PAPER_TABLE2_WITH),
        ("without", PAPER_TABLE2_WITHOUT),
    ] {
        let cells = PyDict::new(py);
        for kind in wisemove_options::OptionKind::ALL {
            cells.set_item(kind.name(), values[kind.index()])?;
        }
        d.set_item(row, cells)?;
    }
    Ok(d)
}

/// Writes the chart of `wisemove reproduce table2` (`table2.png`) to `path` for
/// the cells `with_ltl` and `without_ltl` (option name to its trials' success values, %,
/// in the paper's option order), `trials` per cell and `steps` per trial.
#[pyfunction]
pub fn table2_png(
    path: PathBuf,
    with_ltl: Vec<(String, Vec<f64>)>,
    without_ltl: Vec<(String, Vec<f64>)>,
    trials: usize,
    steps: usize,
) -> PyResult<()> {
    let cells = |row: Vec<(String, Vec<f64>)>| -> PyResult<Cells> {
        row.into_iter()
            .map(|(name, values)| {
                let kind = option_kind(&name)?;
                Ok((kind.name().to_string(), protocol_cell(values)))
            })
            .collect::<PyResult<Vec<_>>>()
            .map(Cells)
    };
    let table = Table2 {
        table: 2,
        with: cells(with_ltl)?,
        without: cells(without_ltl)?,
        steps,
        episodes: 0,
        trials,
        seed: 0,
        profile: Profile::default(),
        wall_seconds: 0.0,
    };
    let bytes = wisemove_experiments::plot::png_bytes(&table2_chart(&table))
        .map_err(|e| runtime_error(format!("encoding {}: {e}", path.display())))?;
    wisemove_rl::checkpoint::atomic_write(&path, &bytes).map_err(runtime_error)
}

/// Registers this module's functions and constants.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(stage_seed, m)?)?;
    m.add_function(wrap_pyfunction!(table2_trial_seed, m)?)?;
    m.add_function(wrap_pyfunction!(ddpg_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(table2_trial, m)?)?;
    m.add_function(wrap_pyfunction!(table2_cell, m)?)?;
    m.add_function(wrap_pyfunction!(paper_table2, m)?)?;
    m.add_function(wrap_pyfunction!(table2_png, m)?)?;
    Ok(())
}
