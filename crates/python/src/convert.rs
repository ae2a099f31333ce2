//! Conversions shared by the classes: actions from Python objects, errors to
//! Python exceptions, observations to numpy arrays, and the `info` dicts.

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use std::ffi::CString;

use pyo3::exceptions::{PyDeprecationWarning, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use wisemove_rl::renamed::Renamed;
use wisemove_verifier::{PropertySet, Verdict};
use wisemove_worlds::{Info, OutcomeKind, World};

/// A `ValueError` with `e`'s message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A `RuntimeError` with `e`'s message.
pub fn runtime_error(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// A `DeprecationWarning` for each setting of `what` (`ddpg`, `dqn`) given under
/// a former name ([`wisemove_rl::renamed`]); an error if warnings are errors.
pub fn warn_renamed(what: &str, renamed: &[Renamed]) -> PyResult<()> {
    if renamed.is_empty() {
        return Ok(());
    }
    Python::attach(|py| {
        let category = py.get_type::<PyDeprecationWarning>();
        for r in renamed {
            let message = CString::new(format!("{what}: {r}")).map_err(runtime_error)?;
            PyErr::warn(py, &category, &message, 1)?;
        }
        Ok(())
    })
}

/// The components of a 1-D action of length `N`, from a numpy array (float32 or
/// float64) or any sequence of numbers; a wrong shape, a non-number or a NaN or
/// infinite component is a `ValueError` that says which.
pub fn action_components<const N: usize>(action: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    let mut out = [0.0f64; N];
    if let Ok(a) = action.cast::<PyArray1<f32>>() {
        check_len::<N>(a.len(), || format!("{:?}", a.shape()))?;
        let r = a.readonly();
        for (o, x) in out.iter_mut().zip(r.as_array().iter()) {
            *o = f64::from(*x);
        }
    } else if let Ok(a) = action.cast::<PyArray1<f64>>() {
        check_len::<N>(a.len(), || format!("{:?}", a.shape()))?;
        let r = a.readonly();
        for (o, x) in out.iter_mut().zip(r.as_array().iter()) {
            *o = *x;
        }
    } else {
        let values: Vec<f64> = match action.extract() {
            Ok(v) => v,
            Err(_) => {
                // a numpy array of another dtype or shape, or not a sequence
                let shape = action
                    .getattr("shape")
                    .map(|s| s.to_string())
                    .unwrap_or_else(|_| action.get_type().to_string());
                return Err(PyValueError::new_err(format!(
                    "action must be a 1-D sequence of {N} numbers (shape ({N},)), got {shape}"
                )));
            }
        };
        check_len::<N>(values.len(), || format!("({},)", values.len()))?;
        out.copy_from_slice(&values);
    }
    if let Some((i, v)) = out.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "action component {i} is {v}, not a finite number"
        )));
    }
    Ok(out)
}

fn check_len<const N: usize>(len: usize, shape: impl FnOnce() -> String) -> PyResult<()> {
    if len == N {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "action must have shape ({N},), got {}",
            shape()
        )))
    }
}

/// What a single environment's `step` returns: `(obs, reward, terminated,
/// truncated, info)`.
pub type StepTuple<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// A float32 numpy array holding a copy of `values`.
pub fn array<'py>(py: Python<'py>, values: &[f32]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_slice(py, values)
}

/// Interned names for the `info` dicts, made once per environment so that a step
/// allocates no Python string.
pub struct InfoNames {
    /// The world's APs: bit and name.
    aps: Vec<(usize, Py<PyString>)>,
    rules: Vec<Py<PyString>>,
    verdicts: [Py<PyString>; 3],
    outcomes: [Py<PyString>; 4],
    keys: [Py<PyString>; 10],
    rule_costs: Vec<f64>,
    collision: Py<PyString>,
    collision_cost: f64,
}

/// What was violated on one step (or one option execution), for `info["cost"]`
/// and `info["costs"]`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Violated<'a> {
    /// The world's rules that became FALSE (bit i: rule i).
    pub rules: u64,
    /// The ego collided.
    pub collided: bool,
    /// An option's additional properties that became FALSE (bit i: property i of
    /// `names`, weighted by `weights`).
    pub additional: u64,
    /// The names of the additional properties.
    pub names: &'a [Py<PyString>],
    /// Their cost weights.
    pub weights: &'a [f64],
    /// The cost the Rust environment computed (`info["cost"]`).
    pub cost: f64,
}

impl InfoNames {
    /// The names of `world`'s APs (its world's, with their bits) and traffic rules.
    pub fn new(py: Python<'_>, world: &World) -> InfoNames {
        let s = |t: &str| PyString::intern(py, t).unbind();
        let rules: &PropertySet = world.rules();
        let scenario = world.scenario();
        InfoNames {
            rule_costs: scenario.rules.properties.iter().map(|p| p.cost).collect(),
            collision: s("collision"),
            collision_cost: scenario.costs.collision,
            aps: world
                .kind()
                .definition()
                .aps
                .iter()
                .map(|ap| (ap.bit(), s(ap.name())))
                .collect(),
            rules: (0..rules.len()).map(|i| s(rules.name(i))).collect(),
            verdicts: [s("true"), s("false"), s("undecided")],
            outcomes: OutcomeKind::ALL.map(|k| s(k.as_str())),
            keys: [
                s("outcome"),
                s("reason"),
                s("aps"),
                s("verdicts"),
                s("fired"),
                s("step"),
                s("cost"),
                s("costs"),
                s("perceived"),
                s("true_others"),
            ],
        }
    }

    /// The interned name of a verdict.
    pub fn verdict(&self, py: Python<'_>, v: Verdict) -> Py<PyString> {
        match v {
            Verdict::True => self.verdicts[0].clone_ref(py),
            Verdict::False => self.verdicts[1].clone_ref(py),
            Verdict::Undecided => self.verdicts[2].clone_ref(py),
        }
    }

    /// The interned name of an outcome.
    pub fn outcome(&self, py: Python<'_>, k: OutcomeKind) -> Py<PyString> {
        self.outcomes[k.index()].clone_ref(py)
    }

    /// The `info` dict of a world step: `outcome` (`None` while the episode runs),
    /// `reason` (why it ended, or `None`), `aps` (the names of the true APs),
    /// `verdicts` (rule name → `"true"`/`"false"`/`"undecided"`), `fired` (the rules
    /// that acted on this step), `step`, `cost` (the step's cost) and `costs` (by
    /// rule and `collision`, [`InfoNames::set_costs`]), `perceived` (the number of
    /// vehicles in the ego's perceived object list) and `true_others` (the number
    /// of other vehicles present in truth; equal under perfect perception).
    pub fn world_info<'py>(
        &self,
        py: Python<'py>,
        world: &World,
        info: Option<&Info>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let k = &self.keys;
        match world.outcome() {
            Some(o) => {
                d.set_item(k[0].bind(py), self.outcome(py, o.kind()))?;
                d.set_item(k[1].bind(py), &o.reason)?;
            }
            None => {
                d.set_item(k[0].bind(py), py.None())?;
                d.set_item(k[1].bind(py), py.None())?;
            }
        }
        let aps = world.true_aps();
        let true_aps = self
            .aps
            .iter()
            .filter(|(bit, _)| aps.get(*bit))
            .map(|(_, n)| n.bind(py))
            .collect::<Vec<_>>();
        d.set_item(k[2].bind(py), PyTuple::new(py, true_aps)?)?;
        let verdicts = PyDict::new(py);
        let rules = world.rules();
        for (i, name) in self.rules.iter().enumerate() {
            verdicts.set_item(name.bind(py), self.verdict(py, rules.verdict(i)))?;
        }
        d.set_item(k[3].bind(py), verdicts)?;
        let fired = info.map_or(0, |i| i.fired);
        let fired = self
            .rules
            .iter()
            .enumerate()
            .filter(|(i, _)| fired >> i & 1 == 1)
            .map(|(_, n)| n.bind(py))
            .collect::<Vec<_>>();
        d.set_item(k[4].bind(py), PyTuple::new(py, fired)?)?;
        d.set_item(k[5].bind(py), world.step_count())?;
        d.set_item(k[8].bind(py), world.others().len())?;
        d.set_item(k[9].bind(py), world.true_others().len())?;
        let collided = info.is_some_and(|i| {
            i.outcome
                .as_ref()
                .is_some_and(|o| o.kind() == OutcomeKind::Collision)
        });
        self.set_costs(
            py,
            &d,
            &Violated {
                rules: info.map_or(0, |i| i.fired),
                collided,
                cost: info.map_or(0.0, |i| i.cost),
                ..Violated::default()
            },
        )?;
        Ok(d)
    }

    /// Sets `info["cost"]` (`what.cost`) and `info["costs"]`: the cost of each
    /// traffic rule, of `collision` and of each additional property of `what`
    /// (0.0 where not violated; a name shared by a rule and a property sums).
    pub fn set_costs(
        &self,
        py: Python<'_>,
        d: &Bound<'_, PyDict>,
        what: &Violated,
    ) -> PyResult<()> {
        let costs = PyDict::new(py);
        for (i, name) in self.rules.iter().enumerate() {
            let c = if what.rules >> i & 1 == 1 {
                self.rule_costs[i]
            } else {
                0.0
            };
            costs.set_item(name.bind(py), c)?;
        }
        let collision = if what.collided {
            self.collision_cost
        } else {
            0.0
        };
        costs.set_item(self.collision.bind(py), collision)?;
        for (i, (name, w)) in what.names.iter().zip(what.weights).enumerate() {
            let c = if what.additional >> i & 1 == 1 {
                *w
            } else {
                0.0
            };
            let before: f64 = match costs.get_item(name.bind(py))? {
                Some(v) => v.extract()?,
                None => 0.0,
            };
            costs.set_item(name.bind(py), before + c)?;
        }
        d.set_item(self.keys[6].bind(py), what.cost)?;
        d.set_item(self.keys[7].bind(py), costs)?;
        Ok(())
    }
}

/// The JSON value of `obj`, a Python value made of plain JSON values (dicts with
/// string keys, lists and tuples, strings, ints, finite floats, booleans, `None`),
/// converted by `pythonize`. `what` names the argument in errors: a NaN or infinite
/// float raises `ValueError` naming where it is (`params.timeouts.stop`), as does a
/// value JSON has no form for (a set, a non-string key, an object).
pub fn json_value(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<serde_json::Value> {
    check_finite(obj, what)?;
    pythonize::depythonize::<serde_json::Value>(obj)
        .map_err(|e| value_error(format!("{what}: not plain JSON values: {e}")))
}

/// The JSON object `obj` (a dict) as [`json_value`] converts it; anything else
/// raises `ValueError` naming `what`.
pub fn json_object(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<serde_json::Value> {
    if !obj.is_instance_of::<PyDict>() {
        return Err(value_error(format!(
            "{what}: expected a dict of named fields, got {}",
            obj.get_type()
        )));
    }
    json_value(obj, what)
}

/// Refuses a NaN or infinite float anywhere in `obj` (JSON has no form for them,
/// and `pythonize` would turn them into `null`), naming its place under `path`.
fn check_finite(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<()> {
    if let Ok(f) = obj.cast::<pyo3::types::PyFloat>() {
        let v = f.value();
        if !v.is_finite() {
            return Err(value_error(format!("{path}: {v} is not a finite number")));
        }
    } else if let Ok(d) = obj.cast::<PyDict>() {
        for (k, v) in d.iter() {
            check_finite(&v, &format!("{path}.{k}"))?;
        }
    } else if obj.is_instance_of::<pyo3::types::PyList>() || obj.is_instance_of::<PyTuple>() {
        for (i, v) in obj.try_iter()?.enumerate() {
            check_finite(&v?, &format!("{path}[{i}]"))?;
        }
    }
    Ok(())
}

/// `value` (a report, a configuration, a document) as `pythonize` made it, made
/// into what `json.loads` gives for its JSON text: tuples (`pythonize`'s form of
/// Rust tuples and arrays) become lists, integer dict keys strings, and NaN or
/// infinite floats `None` (JSON's `null`), all the way down. The field order is
/// `value`'s own, as in the text the command line writes.
pub fn json_like<'py>(
    value: Result<Bound<'py, PyAny>, pythonize::PythonizeError>,
) -> PyResult<Bound<'py, PyAny>> {
    let value = value.map_err(runtime_error)?;
    plain(&value)
}

fn plain<'py>(v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = v.py();
    if let Ok(d) = v.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, x) in d.iter() {
            let k = if k.is_instance_of::<pyo3::types::PyInt>() {
                k.str()?.into_any()
            } else {
                k
            };
            out.set_item(k, plain(&x)?)?;
        }
        Ok(out.into_any())
    } else if v.is_instance_of::<pyo3::types::PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .map(|x| plain(&x?))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(pyo3::types::PyList::new(py, items)?.into_any())
    } else if let Ok(f) = v.cast::<pyo3::types::PyFloat>() {
        if f.value().is_finite() {
            Ok(v.clone())
        } else {
            Ok(py.None().into_bound(py))
        }
    } else {
        Ok(v.clone())
    }
}
