//! # wisemove-python
//!
//! The Python extension module `wisemove._wisemove`, built by maturin from the
//! `python/` project beside this crate. It wraps the public APIs of the other crates
//! and adds no driving logic of its own:
//!
//! - [`world`]: a world (either kind) with continuous ego control
//!   (`World`) and N worlds stepped in one call with autoreset (`VecWorld`);
//! - [`options`]: one option's environment as `train low` trains it (`OptionEnv`)
//!   and the high-level environment over options (`HighLevelEnv`);
//! - [`verifier`]: formulas compiled into monitors (`Monitor`);
//! - [`spec`]: the options specification (`Spec`), read and checked;
//! - [`hierarchy`]: hierarchy files (`Hierarchy`): act, run and evaluate episodes,
//!   with or without MCTS; and `train low` / `train high` (`train_low`,
//!   `train_high`) through [`wisemove_experiments::runs`];
//! - [`sweep`]: one Table 2 trial, its seeds, and Table 2's document, text and chart,
//!   for the sweeps on Ray (`python -m wisemove.sweep`).
//!
//! The Gymnasium classes are written in Python on top of these (`python/wisemove`).
//!
//! Errors: bad input (a malformed action, a NaN, an unknown scenario field, a
//! malformed formula, a missing file) raises `ValueError` with the library's message;
//! a call in the wrong state (a step after the episode ended) raises `RuntimeError`.
//! Nothing here panics on input.

use pyo3::prelude::*;

pub mod compare;
mod convert;
pub mod hierarchy;
pub mod options;
pub mod spec;
pub mod sweep;
pub mod verifier;
pub mod world;

/// The extension module.
#[pymodule]
fn _wisemove(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<world::World>()?;
    m.add_class::<world::VecWorld>()?;
    m.add_class::<options::OptionEnv>()?;
    m.add_class::<options::HighLevelEnv>()?;
    m.add_class::<verifier::Monitor>()?;
    m.add_class::<spec::Spec>()?;
    m.add_class::<hierarchy::Hierarchy>()?;
    m.add_function(wrap_pyfunction!(world::next_seed, m)?)?;
    m.add_function(wrap_pyfunction!(world::scenario_json, m)?)?;
    m.add_function(wrap_pyfunction!(world::merge_json, m)?)?;
    m.add_function(wrap_pyfunction!(world::episode_trace, m)?)?;
    m.add_function(wrap_pyfunction!(verifier::check_formula, m)?)?;
    verifier::register(m)?;
    sweep::register(m)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare_table, m)?)?;
    m.add_function(wrap_pyfunction!(hierarchy::train_low, m)?)?;
    m.add_function(wrap_pyfunction!(hierarchy::train_high, m)?)?;
    m.add(
        "OBSERVATION_NAMES",
        wisemove_worlds::OBSERVATION_NAMES.to_vec(),
    )?;
    m.add(
        "OPTION_OBSERVATION_NAMES",
        wisemove_options::OPTION_OBSERVATION_NAMES.to_vec(),
    )?;
    m.add(
        "AP_NAMES",
        wisemove_worlds::AP_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>(),
    )?;
    // the Python package registers one Gymnasium environment per world from these
    m.add(
        "WORLDS",
        wisemove_worlds::WorldKind::ALL
            .iter()
            .map(|w| (w.as_str(), w.definition().gym_id))
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "DEFAULT_WORLD",
        wisemove_worlds::WorldKind::default().as_str(),
    )?;
    m.add("PROFILES", wisemove_options::Profile::NAMES.to_vec())?;
    m.add(
        "OUTCOMES",
        wisemove_worlds::OutcomeKind::ALL
            .iter()
            .map(|k| k.as_str())
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "OPTION_NAMES",
        wisemove_options::OptionKind::ALL
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}
