//! The verifier from Python: a formula over named APs compiled into an exact LTL3
//! monitor, fed one state at a time.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use wisemove_verifier::{parse, parse_open, ApRegistry, ParseError, Valuation, Verdict};

use crate::convert::value_error;

create_exception!(
    _wisemove,
    FormulaError,
    PyValueError,
    "A formula that does not parse: the message shows the formula with a caret line \
     under the error (as the CLI prints it); `span` is the byte range, `expected` what \
     the parser expected and `suggestions` the closest AP names."
);

/// The `FormulaError` (a `ValueError`) of a parse error of `src`.
fn formula_error(py: Python<'_>, src: &str, e: &ParseError) -> PyErr {
    let err = FormulaError::new_err(format!("formula does not parse:\n{}", e.render(src)));
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail in practice; if
    // it did, the exception still carries the full message.
    let _ = value.setattr("span", (e.span.start, e.span.end));
    let _ = value.setattr("expected", e.expected.as_str());
    let _ = value.setattr("suggestions", e.suggestions.clone());
    let _ = value.setattr("formula", src);
    err
}

/// The registry of `aps`, or of the formula's own APs.
fn compile(
    py: Python<'_>,
    src: &str,
    aps: Option<Vec<String>>,
) -> PyResult<(wisemove_verifier::Monitor, ApRegistry, String)> {
    let (formula, reg) = match aps {
        Some(names) => {
            let reg = ApRegistry::new(names.iter().map(|s| s.as_str())).map_err(value_error)?;
            let f = parse(src, &reg).map_err(|e| formula_error(py, src, &e))?;
            (f, reg)
        }
        None => parse_open(src).map_err(|e| formula_error(py, src, &e))?,
    };
    let monitor = wisemove_verifier::Monitor::from_formula(&formula, &reg)
        .map_err(|e| value_error(e.render()))?;
    Ok((monitor, reg, formula.to_string()))
}

/// Parses `formula` (over `aps`, or any identifiers) and returns it fully
/// parenthesised, as `wisemove verify --check` prints it; raises `FormulaError`
/// (a `ValueError`) with the caret message otherwise.
#[pyfunction]
#[pyo3(signature = (formula, aps=None))]
pub fn check_formula(py: Python<'_>, formula: &str, aps: Option<Vec<String>>) -> PyResult<String> {
    let f = match aps {
        Some(names) => {
            let reg = ApRegistry::new(names.iter().map(|s| s.as_str())).map_err(value_error)?;
            parse(formula, &reg)
        }
        None => parse_open(formula).map(|(f, _)| f),
    }
    .map_err(|e| formula_error(py, formula, &e))?;
    Ok(f.to_string())
}

/// An exact incremental LTL3 monitor of one formula.
///
/// `Monitor(formula, aps=None)`: `aps` lists the AP names (a state's bit `i` is
/// `aps[i]`); without it, the formula's own APs in order of first appearance.
/// `step(state)` feeds the next state and returns the verdict, `"true"` (every
/// infinite continuation satisfies the formula), `"false"` (none does) or
/// `"undecided"`. A state is an `int` bit set over `aps` (the fast path), a dict
/// `{name: bool}` (missing names are false) or an iterable of the true names.
/// `finite_verdict()` is the LTLf verdict of the trace so far taken as complete.
#[pyclass(module = "wisemove._wisemove")]
pub struct Monitor {
    monitor: wisemove_verifier::Monitor,
    reg: ApRegistry,
    formula: String,
    verdicts: [Py<PyString>; 3],
    mask: u64,
}

impl Monitor {
    fn valuation(&self, state: &Bound<'_, PyAny>) -> PyResult<Valuation> {
        if let Ok(bits) = state.extract::<u64>() {
            if bits & !self.mask != 0 {
                return Err(value_error(format!(
                    "state {bits:#b} sets bits beyond the monitor's {} APs",
                    self.reg.len()
                )));
            }
            return Ok(Valuation(bits));
        }
        let mut v = Valuation(0);
        if let Ok(d) = state.cast::<PyDict>() {
            for (k, on) in d.iter() {
                let name: String = k.extract()?;
                let i = self.index(&name)?;
                v.set(i, on.is_truthy()?);
            }
            return Ok(v);
        }
        let items = state.try_iter().map_err(|_| {
            value_error(format!(
                "a state is an int bit set, a dict of AP booleans or an iterable of true AP names, not {}",
                state.get_type()
            ))
        })?;
        for item in items {
            let name: String = item?.extract()?;
            let i = self.index(&name)?;
            v.set(i, true);
        }
        Ok(v)
    }

    fn index(&self, name: &str) -> PyResult<usize> {
        self.reg.index(name).ok_or_else(|| {
            let close = self.reg.closest(name, 3);
            let hint = if close.is_empty() {
                String::new()
            } else {
                format!("; did you mean {}?", close.join(", "))
            };
            value_error(format!(
                "unknown atomic proposition `{name}` (the monitor's APs: {}){hint}",
                self.reg.names().join(", ")
            ))
        })
    }

    fn name(&self, py: Python<'_>, v: Verdict) -> Py<PyString> {
        let i = match v {
            Verdict::True => 0,
            Verdict::False => 1,
            Verdict::Undecided => 2,
        };
        self.verdicts[i].clone_ref(py)
    }
}

#[pymethods]
impl Monitor {
    #[new]
    #[pyo3(signature = (formula, aps=None))]
    fn new(py: Python<'_>, formula: &str, aps: Option<Vec<String>>) -> PyResult<Monitor> {
        let (monitor, reg, _) = compile(py, formula, aps)?;
        let s = |t: &str| PyString::intern(py, t).unbind();
        let mask = if reg.len() >= 64 {
            u64::MAX
        } else {
            (1u64 << reg.len()) - 1
        };
        Ok(Monitor {
            monitor,
            reg,
            formula: formula.to_string(),
            verdicts: [s("true"), s("false"), s("undecided")],
            mask,
        })
    }

    /// Feeds the next state; returns the verdict after it.
    fn step(&mut self, py: Python<'_>, state: &Bound<'_, PyAny>) -> PyResult<Py<PyString>> {
        let v = self.valuation(state)?;
        let verdict = self.monitor.step(v);
        Ok(self.name(py, verdict))
    }

    /// Feeds every state of `states` in order; returns the verdict after each.
    fn run(&mut self, py: Python<'_>, states: &Bound<'_, PyAny>) -> PyResult<Vec<Py<PyString>>> {
        let mut out = Vec::new();
        for s in states.try_iter()? {
            let v = self.valuation(&s?)?;
            let verdict = self.monitor.step(v);
            out.push(self.name(py, verdict));
        }
        Ok(out)
    }

    /// The verdict after the states fed so far (`"undecided"` before any).
    #[getter]
    fn verdict(&self, py: Python<'_>) -> Py<PyString> {
        self.name(py, self.monitor.verdict())
    }

    /// The finite-trace (LTLf) verdict of the states fed so far, taken as a
    /// complete trace.
    fn finite_verdict(&self) -> bool {
        self.monitor.finite_verdict()
    }

    /// Forgets the states fed; the next `step` is the first state again.
    fn reset(&mut self) {
        self.monitor.reset();
    }

    /// The AP names, in bit order.
    #[getter]
    fn aps(&self) -> Vec<String> {
        self.reg.names().to_vec()
    }

    /// The formula as given.
    #[getter]
    fn formula(&self) -> String {
        self.formula.clone()
    }

    /// The bit set of a state given as a dict or an iterable of true names.
    fn bits(&self, state: &Bound<'_, PyAny>) -> PyResult<u64> {
        Ok(self.valuation(state)?.0)
    }

    fn __repr__(&self) -> String {
        format!("Monitor({:?}, aps={:?})", self.formula, self.reg.names())
    }
}

/// Registers the exception type on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FormulaError", m.py().get_type::<FormulaError>())
}
