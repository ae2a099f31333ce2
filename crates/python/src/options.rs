//! The option environments: one option as `train low` trains it (`OptionEnv`), and
//! the high level over a hierarchy's options (`HighLevelEnv`).

use std::path::Path;

use numpy::{PyArray1, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use wisemove_experiments::driving::HighLevelEnv as RustHighLevelEnv;
use wisemove_options::learned::scale_action;
use wisemove_options::{
    OptionEnvError, OptionKind, OptionLibrary, OptionParams, OPTION_COUNT, OPTION_OBS_LEN,
};
use wisemove_rl::env::{DiscreteEnv, EnvError};
use wisemove_worlds::OBSERVATION_LEN;

use crate::convert::{
    action_components, array, json_object, runtime_error, value_error, InfoNames, StepTuple,
    Violated,
};
use crate::world::{parse_scenario, render_world};

/// The option of a name (KeepLane, Stop, Wait, Follow, ChangeLane).
pub fn option_kind(name: &str) -> PyResult<OptionKind> {
    OptionKind::from_name(name).map_err(value_error)
}

/// Option parameters from a dict of their fields over the defaults (`None`: the
/// defaults), range-checked; an unknown field or a bad value raises `ValueError`
/// naming it.
pub fn parse_params(params: Option<&Bound<'_, PyAny>>) -> PyResult<OptionParams> {
    let Some(params) = params.filter(|p| !p.is_none()) else {
        return Ok(OptionParams::default());
    };
    let value = json_object(params, "params")?;
    let p: OptionParams =
        serde_json::from_value(value).map_err(|e| value_error(format!("params: {e}")))?;
    p.validate()
        .map_err(|e| value_error(format!("params: {e}")))?;
    Ok(p)
}

/// One option's environment, as `wisemove train low` trains it.
///
/// `OptionEnv(option, scenario=None, additional_ltl=True, params=None, spec=None,
/// profile="shaped")` (`scenario`: a dict of scenario overrides; `params`: a dict
/// of `OptionParams` fields; `spec`: a `Spec`, a path, or `None` for the one
/// shipped for the scenario's world).
/// `reset(seed)` places one of the option's own starting states; `step(action)`
/// takes the normalised action `[acc, psi_dot]` in `[-1, 1]²` (clamped, mapped
/// affinely onto the scenario's input bounds as `train low` does) and returns
/// `(obs, reward, terminated, truncated, info)` with the option's low-level reward
/// (its additional LTL included unless switched off); `truncated` is the option's
/// timeout. `info` is the world's plus `termination` (why the option ended) and
/// `success`.
#[pyclass(module = "wisemove._wisemove")]
pub struct OptionEnv {
    env: wisemove_options::OptionEnv,
    names: InfoNames,
    running: bool,
    /// The option's additional properties' names (interned) and cost weights.
    properties: (Vec<Py<PyString>>, Vec<f64>),
}

#[pymethods]
impl OptionEnv {
    #[new]
    #[pyo3(signature = (option, scenario=None, additional_ltl=true, params=None, spec=None, profile="shaped"))]
    fn new(
        py: Python<'_>,
        option: &str,
        scenario: Option<&Bound<'_, PyAny>>,
        additional_ltl: bool,
        params: Option<&Bound<'_, PyAny>>,
        spec: Option<&Bound<'_, PyAny>>,
        profile: &str,
    ) -> PyResult<OptionEnv> {
        let kind = option_kind(option)?;
        let profile = wisemove_options::Profile::from_name(profile)
            .map_err(|e| value_error(format!("profile: {e}")))?;
        let scenario = parse_scenario(scenario)?;
        let library = OptionLibrary::with_spec(
            crate::spec::spec_arg(spec, scenario.world)?,
            parse_params(params)?,
            additional_ltl,
        )
        .map_err(value_error)?
        .with_profile(profile);
        let env = wisemove_options::OptionEnv::with_library(kind, scenario, library)
            .map_err(value_error)?;
        let names = InfoNames::new(py, env.world());
        let properties = (
            env.property_names()
                .iter()
                .map(|n| PyString::intern(py, n).unbind())
                .collect(),
            env.property_costs().to_vec(),
        );
        Ok(OptionEnv {
            env,
            names,
            running: false,
            properties,
        })
    }

    /// Starts an option episode from a start drawn with `seed`; returns the
    /// option's observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = self.env.reset(seed).map_err(runtime_error)?;
        self.running = true;
        Ok(array(py, &obs))
    }

    /// One step with the normalised `action`; see the class docs.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let [acc, psi_dot] = action_components::<2>(action)?;
        if !self.running {
            return Err(runtime_error(
                "the option episode is over (or was never started): call reset() before step()",
            ));
        }
        let a = scale_action(self.env.world().scenario(), [acc as f32, psi_dot as f32]);
        let s = self.env.step(a).map_err(|e| match e {
            OptionEnvError::Action(e) => value_error(e),
            e => runtime_error(e),
        })?;
        self.running = s.termination.is_none();
        let info = self.names.world_info(py, self.env.world(), None)?;
        self.names.set_costs(
            py,
            &info,
            &Violated {
                rules: s.rules_fired,
                collided: s.collided,
                additional: s.additional_fired,
                names: &self.properties.0,
                weights: &self.properties.1,
                cost: s.cost,
            },
        )?;
        info.set_item("termination", s.termination.as_ref().map(|t| t.reason()))?;
        info.set_item("success", s.success)?;
        Ok((array(py, &s.obs), s.reward, s.terminated, s.truncated, info))
    }

    /// The option's name.
    #[getter]
    fn option(&self) -> &'static str {
        self.env.kind().name()
    }

    /// Whether the option's additional LTL is on.
    #[getter]
    fn additional_ltl(&self) -> bool {
        self.env.library().additional_ltl()
    }

    /// The seed of the world's current episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.env.world().seed()
    }

    /// The `info` dict of the current state.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.names.world_info(py, self.env.world(), None)
    }

    /// An RGB frame of the current state (height × width × 3, uint8).
    #[pyo3(signature = (pixels_per_metre=6.0))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        pixels_per_metre: f64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        render_world(
            py,
            self.env.world(),
            pixels_per_metre,
            Some(self.env.kind().name()),
        )
    }

    /// Length of the observation.
    #[classattr]
    fn obs_len() -> usize {
        OPTION_OBS_LEN
    }
}

/// A hierarchy file loaded: its configuration, its policies and its scenario.
pub use wisemove_options::LoadedHierarchy as Loaded;

/// Loads the hierarchy file `path` (`None`: the all-programmed hierarchy); errors
/// name the file and the entry.
pub fn load(path: Option<&str>) -> PyResult<Loaded> {
    Loaded::load(path.map(Path::new)).map_err(value_error)
}

/// [`load`], or without a file the all-programmed hierarchy on `world`.
pub fn load_on(path: Option<&str>, world: wisemove_worlds::WorldKind) -> PyResult<Loaded> {
    Loaded::load_on(path.map(Path::new), world).map_err(value_error)
}

/// The high-level environment: `Discrete(5)` over the options (index order
/// KeepLane, Stop, Wait, Follow, ChangeLane), one step one whole option execution
/// by the hierarchy's low-level policies, as `wisemove train high` trains on.
///
/// `HighLevelEnv(hierarchy=None, scenario=None, shield=None)`: the hierarchy
/// file (without one, the all-programmed hierarchy on the scenario's world), the
/// scenario overrides (a dict; the file's scenario without), the shield as `Hierarchy`'s `shield=` (the file's without;
/// with one, the mask leaves out the options it vetoes and the options' actions
/// pass its action check). `action_mask()` gives the available options; a masked option raises
/// `ValueError`. `step` returns `(obs, reward, terminated, truncated, info)` with
/// the world's observation and the high-level reward; `info` is the world's plus
/// `option` (the option run), `success` and `action_mask`.
#[pyclass(module = "wisemove._wisemove")]
pub struct HighLevelEnv {
    env: RustHighLevelEnv,
    names: InfoNames,
    violation_reward: f64,
    obs: [f32; OBSERVATION_LEN],
}

impl HighLevelEnv {
    fn mask_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        let m = self.env.action_mask();
        let bits: Vec<i8> = (0..OPTION_COUNT).map(|i| i8::from(m.contains(i))).collect();
        PyArray1::from_vec(py, bits)
    }

    /// The world of the environment.
    pub fn world(&self) -> &wisemove_worlds::World {
        self.env.world()
    }

    /// The hierarchy running the options.
    pub fn hierarchy(&self) -> &wisemove_options::Hierarchy {
        self.env.hierarchy()
    }
}

#[pymethods]
impl HighLevelEnv {
    #[new]
    #[pyo3(signature = (hierarchy=None, scenario=None, shield=None))]
    fn new(
        py: Python<'_>,
        hierarchy: Option<&str>,
        scenario: Option<&Bound<'_, PyAny>>,
        shield: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<HighLevelEnv> {
        let overrides = scenario
            .filter(|s| !s.is_none())
            .map(|s| parse_scenario(Some(s)))
            .transpose()?;
        let world = overrides.as_ref().map(|s| s.world).unwrap_or_default();
        let mut loaded = load_on(hierarchy, world)?;
        crate::hierarchy::apply_planning_args(&mut loaded, shield, None)?;
        let shield = match &loaded.config.shield {
            wisemove_options::ShieldConfig::Option(params) => Some(
                wisemove_planning::OptionShield::new(params.clone(), loaded.hierarchy.options())
                    .map_err(value_error)?,
            ),
            wisemove_options::ShieldConfig::None => None,
        };
        let scenario = overrides.unwrap_or(loaded.config.scenario);
        let violation_reward = loaded.config.params.high_level_rewards.violation;
        let mut env = RustHighLevelEnv::new(loaded.hierarchy, scenario).map_err(value_error)?;
        if let Some(shield) = shield {
            env = env.with_shield(shield);
        }
        let names = InfoNames::new(py, env.world());
        Ok(HighLevelEnv {
            env,
            names,
            violation_reward,
            obs: [0.0; OBSERVATION_LEN],
        })
    }

    /// Starts the episode of `seed`; returns the world's observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.env.reset(seed, &mut self.obs).map_err(runtime_error)?;
        Ok(array(py, &self.obs))
    }

    /// Runs option `action` (an index) until it terminates; see the class docs.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let a: i64 = action.extract().map_err(|_| {
            value_error(format!(
                "action must be an option index (an int in 0..{OPTION_COUNT}), got {}",
                action.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))
        })?;
        if !(0..OPTION_COUNT as i64).contains(&a) {
            return Err(value_error(format!(
                "action {a} is out of range: there are {OPTION_COUNT} options (0..{OPTION_COUNT})"
            )));
        }
        let env = &mut self.env;
        let obs = &mut self.obs;
        let s = py
            .detach(|| env.step(a as usize, obs))
            .map_err(|e| match e {
                EnvError::EpisodeOver => runtime_error(e),
                e => value_error(e),
            })?;
        let info = self.names.world_info(py, self.env.world(), None)?;
        if let Some(exec) = self.env.last_execution() {
            let set = &self.env.hierarchy().library.def(exec.kind).additional;
            let names: Vec<Py<PyString>> = (0..set.len())
                .map(|i| PyString::intern(py, set.name(i)).unbind())
                .collect();
            self.names.set_costs(
                py,
                &info,
                &Violated {
                    rules: exec.rules_fired,
                    collided: self
                        .env
                        .world()
                        .outcome()
                        .is_some_and(|o| o.kind() == wisemove_worlds::OutcomeKind::Collision),
                    additional: exec.additional_fired,
                    names: &names,
                    weights: &self.env.hierarchy().library.def(exec.kind).costs,
                    cost: exec.cost,
                },
            )?;
        }
        let kind = OptionKind::from_index(a as usize).map(|k| k.name());
        info.set_item("option", kind)?;
        info.set_item("success", s.success)?;
        info.set_item("action_mask", self.mask_array(py))?;
        Ok((
            array(py, &self.obs),
            f64::from(s.reward),
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The world's observation of the current state.
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        array(py, self.env.world().observation().as_slice())
    }

    /// The available options (1) of the current state, in index order (int8, 5).
    fn action_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        self.mask_array(py)
    }

    /// The `info` dict of the current state, with `action_mask`.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let info = self.names.world_info(py, self.env.world(), None)?;
        info.set_item("action_mask", self.mask_array(py))?;
        Ok(info)
    }

    /// The high-level reward of a violation (`params.high_level_rewards.violation`).
    #[getter]
    fn violation_reward(&self) -> f64 {
        self.violation_reward
    }

    /// The seed of the world's current episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.env.world().seed()
    }

    /// An RGB frame of the current state (height × width × 3, uint8).
    #[pyo3(signature = (pixels_per_metre=6.0))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        pixels_per_metre: f64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        render_world(py, self.env.world(), pixels_per_metre, None)
    }
}
