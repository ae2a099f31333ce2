//! The options specification from Python: `Spec(path)` reads and checks a file with
//! the same errors as `wisemove spec check`.

use std::path::PathBuf;

use pyo3::prelude::*;
use wisemove_options::OptionsSpec;

use crate::convert::value_error;

/// An options specification (every option's conditions and additional LTL), read
/// and checked: `Spec(path)`; `Spec()` is the shipped `configs/options.json`.
/// A bad file raises `ValueError` naming the option and the field, with a caret
/// under a formula that does not parse.
#[pyclass(module = "wisemove._wisemove", frozen)]
pub struct Spec {
    pub(crate) spec: OptionsSpec,
    path: Option<PathBuf>,
}

#[pymethods]
impl Spec {
    #[new]
    #[pyo3(signature = (path=None))]
    fn new(path: Option<PathBuf>) -> PyResult<Spec> {
        let spec = match &path {
            None => OptionsSpec::standard().clone(),
            Some(p) => OptionsSpec::load(p).map_err(|e| value_error(e.render()))?,
        };
        Ok(Spec { spec, path })
    }

    /// The file it was read from (`None`: the shipped one).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// Every formula as `(field, formula)` pairs, option by option
    /// (`("options.Stop.success", "F(stopped_now and in_stop_region)")`, ...).
    fn formulas(&self) -> Vec<(String, String)> {
        self.spec.formulas()
    }

    /// The specification as JSON text (what a hierarchy file's `spec` holds).
    fn json(&self) -> String {
        serde_json::to_string(&self.spec).expect("a spec serialises")
    }

    fn __repr__(&self) -> String {
        match &self.path {
            None => "Spec(shipped configs/options.json)".into(),
            Some(p) => format!("Spec({:?})", p.display().to_string()),
        }
    }
}

/// The spec an environment or run on `world` is given: a `Spec`, a path, or `None`
/// (the one shipped for `world`).
pub fn spec_arg(
    arg: Option<&Bound<'_, PyAny>>,
    world: wisemove_worlds::WorldKind,
) -> PyResult<OptionsSpec> {
    let Some(arg) = arg.filter(|a| !a.is_none()) else {
        return Ok(OptionsSpec::standard_for(world).clone());
    };
    if let Ok(s) = arg.cast::<Spec>() {
        let s = s.get();
        // a spec written for another world may name an AP this one lacks
        s.spec
            .check_world(world, &s.path.clone().unwrap_or_default())
            .map_err(|e| value_error(e.render()))?;
        return Ok(s.spec.clone());
    }
    let path: PathBuf = arg
        .extract()
        .map_err(|_| value_error("spec: expected a wisemove.Spec, a path or None"))?;
    OptionsSpec::load_for(&path, world).map_err(|e| value_error(e.render()))
}
