//! `wisemove.compare`: the planner comparison of `wisemove compare`, from Python.

use std::path::PathBuf;

use pyo3::prelude::*;
use wisemove_experiments::compare::{
    check_plan, compare as run_compare, entrant_names, render_table, ComparePlan, CompareReport,
    Entrant, ScenarioSpec,
};
use wisemove_rl::NoProgress;
use wisemove_worlds::{PredictionModel, Scenario};

use crate::convert::{runtime_error, value_error};
use crate::options::load;

/// The grid of planners of `wisemove compare --hierarchy H… --scenario S…` on the
/// same `episodes` (seeds `seed`…): each hierarchy's high level and MCTS at each of
/// `mcts`, the programmed and random baselines, each without and (with
/// `shield_rows`) with the shield, each simulating row under each of `models`
/// (prediction model names; empty: each row's own); returns the report `--json` writes, as a dict.
/// A bad file or plan raises `ValueError` naming it.
#[pyfunction]
#[pyo3(signature = (hierarchies, episodes=300, seed=0, mcts=vec![10, 100, 1000], scenarios=vec![], jobs=1, shield_rows=true, models=vec![]))]
#[allow(clippy::too_many_arguments)]
pub fn compare<'py>(
    py: Python<'py>,
    hierarchies: Vec<String>,
    episodes: u64,
    seed: u64,
    mcts: Vec<u32>,
    scenarios: Vec<String>,
    jobs: usize,
    shield_rows: bool,
    models: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    if hierarchies.is_empty() {
        return Err(value_error("hierarchies: give at least one hierarchy file"));
    }
    let plan = ComparePlan {
        episodes,
        seed,
        jobs,
        mcts,
        shield_rows,
        models: models
            .iter()
            .map(|m| PredictionModel::from_name(m).map_err(|e| value_error(format!("models: {e}"))))
            .collect::<PyResult<_>>()?,
    };
    check_plan(&plan).map_err(value_error)?;
    let paths: Vec<PathBuf> = hierarchies.iter().map(PathBuf::from).collect();
    let mut entrants = Vec::new();
    for (path, name) in hierarchies.iter().zip(entrant_names(&paths)) {
        let loaded = load(Some(path))?;
        entrants.push(Entrant {
            name,
            planning: loaded.config.planning(),
            hierarchy: loaded.hierarchy,
            scenario: loaded.config.scenario,
        });
    }
    let mut specs = Vec::new();
    for path in &scenarios {
        let text = std::fs::read_to_string(path)
            .map_err(|e| value_error(format!("scenarios: reading {path}: {e}")))?;
        let scenario = Scenario::from_json(&text)
            .map_err(|e| value_error(format!("scenarios: {path}: {e}")))?;
        specs.push(ScenarioSpec {
            name: path.clone(),
            scenario,
        });
    }
    let report = py
        .detach(|| run_compare(&entrants, &specs, &plan, &NoProgress))
        .map_err(runtime_error)?;
    pythonize::pythonize(py, &report).map_err(runtime_error)
}

/// The table `wisemove compare` prints for a report `compare` returned.
#[pyfunction]
pub fn compare_table(report: &Bound<'_, PyAny>) -> PyResult<String> {
    let report: CompareReport =
        pythonize::depythonize(report).map_err(|e| value_error(format!("report: {e}")))?;
    Ok(render_table(&report))
}
