//! The world with continuous ego control, one (`World`) or N stepped in one call
//! (`VecWorld`), and helpers: scenario overrides, the episode-seed sequence, and
//! the CLI's episode trace for comparisons.

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wisemove_worlds::episode::{record_episode, step_line, trace_header, EgoDriverKind};
use wisemove_worlds::render::{render_frame, RenderOptions};
use wisemove_worlds::trace::Trace;
use wisemove_worlds::{Action, OutcomeKind, Scenario, OBSERVATION_LEN};

use crate::convert::{
    action_components, array, json_like, json_object, runtime_error, value_error, InfoNames,
    StepTuple,
};

/// Components of the world's action: acceleration (m/s²) and steering-angle rate
/// (rad/s).
pub const ACTION_LEN: usize = 2;

/// The scenario of an overrides JSON text (`None` or `""`: the defaults); the
/// same parsing and range checks as a scenario file.
pub fn parse_scenario_text(json: Option<&str>) -> PyResult<Scenario> {
    match json {
        None => Ok(Scenario::default()),
        Some(t) if t.trim().is_empty() => Ok(Scenario::default()),
        Some(t) => Scenario::from_json(t).map_err(value_error),
    }
}

/// The scenario of an overrides dict (the fields of a scenario file; `None` or
/// `{}`: the defaults), parsed and range-checked exactly as a scenario file: an
/// unknown field or an out-of-range value raises `ValueError` naming it.
pub fn parse_scenario(overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Scenario> {
    match overrides.filter(|o| !o.is_none()) {
        None => Ok(Scenario::default()),
        Some(o) => scenario_of(json_object(o, "scenario")?),
    }
}

/// The scenario of an overrides JSON object.
pub fn scenario_of(overrides: serde_json::Value) -> PyResult<Scenario> {
    // the one reader of scenario objects (the world's defaults, the blocks of other
    // worlds refused, the range checks)
    Scenario::from_value(overrides).map_err(value_error)
}

/// The complete scenario (every field) for the overrides `json` (JSON text, as a
/// scenario file), as JSON text; raises `ValueError` naming an unknown field or an
/// out-of-range value. (A public function of the package, `wisemove.scenario_json`,
/// whose text in and out is its purpose: it shows a scenario file's full form.)
#[pyfunction]
#[pyo3(signature = (json=None))]
pub fn scenario_json(json: Option<&str>) -> PyResult<String> {
    Ok(parse_scenario_text(json)?.to_json())
}

/// `overrides` (a dict of plain JSON values) written over `base` as every
/// configuration merges (`wisemove_host::json::merge`: dicts key by key, anything
/// else replaced whole), as a new dict; `base` is not changed. A NaN, an infinite
/// float or a value JSON has no form for raises `ValueError` naming `what` and its
/// place.
#[pyfunction]
#[pyo3(signature = (base, overrides, what="scenario"))]
pub fn merge_json<'py>(
    base: &Bound<'py, PyAny>,
    overrides: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let mut merged = json_object(base, what)?;
    wisemove_host::json::merge(&mut merged, json_object(overrides, what)?);
    json_like(pythonize::pythonize(base.py(), &merged))
}

/// The seed of the episode after one of seed `seed` when `reset` is called without
/// a seed (SplitMix64 of `seed`): single and vector environments follow the same
/// sequence, so a vector environment's autoresets equal a single environment's
/// unseeded resets.
#[pyfunction]
pub fn next_seed(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One episode of the world driven by the built-in ego driver (`"programmed"` or
/// `"random"`) from `seed`, as the JSON Lines trace `wisemove episode --driver D
/// --seed S --trace FILE` writes (header, one line per state, outcome).
#[pyfunction]
#[pyo3(signature = (driver, seed, scenario=None))]
pub fn episode_trace(driver: &str, seed: u64, scenario: Option<&str>) -> PyResult<String> {
    let kind: EgoDriverKind = driver.parse().map_err(value_error)?;
    let mut world =
        wisemove_worlds::World::new(parse_scenario_text(scenario)?).map_err(value_error)?;
    let trace = record_episode(&mut world, kind, seed).map_err(runtime_error)?;
    let mut out = Vec::new();
    trace.write_jsonl(&mut out).map_err(runtime_error)?;
    String::from_utf8(out).map_err(runtime_error)
}

/// `scenario`, every field, as a dict (the JSON object of a scenario file).
pub fn scenario_dict<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Bound<'py, PyAny>> {
    json_like(pythonize::pythonize(py, scenario))
}

/// An RGB frame (height × width × 3, uint8) of the world's current state, drawn by
/// the project's renderer.
pub fn render_world<'py>(
    py: Python<'py>,
    world: &wisemove_worlds::World,
    pixels_per_metre: f64,
    option: Option<&str>,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let mut line = step_line(world, world.last_action());
    line.option = option.map(str::to_string);
    let trace = Trace {
        header: trace_header(world),
        steps: vec![line],
        outcome: None,
    };
    let opts = RenderOptions {
        pixels_per_metre,
        ..RenderOptions::default()
    };
    let frame = render_frame(&trace, 0, &opts).map_err(value_error)?;
    let flat = PyArray1::from_vec(py, frame.data);
    flat.reshape([frame.height as usize, frame.width as usize, 3])
}

/// The world's action bounds: (`[-max_braking, -max_steering_rate]`,
/// `[max_acceleration, max_steering_rate]`).
fn bounds(sc: &Scenario) -> ([f64; ACTION_LEN], [f64; ACTION_LEN]) {
    let v = &sc.vehicle;
    (
        [-v.max_braking, -v.max_steering_rate],
        [v.max_acceleration, v.max_steering_rate],
    )
}

/// A world (either kind, by its scenario's `world`) with continuous ego control.
///
/// `World(scenario=None)`: a world of the scenario overrides (a dict of the fields
/// of a scenario file). `reset(seed)` returns the observation (float32,
/// length 82); `step(action)` applies `[acc, psi_dot]` (m/s², rad/s; clipped to the
/// bounds) and returns `(obs, reward, terminated, truncated, info)` exactly as the
/// Rust `World::step`: `terminated` on success, collision or violation,
/// `truncated` on the step limit (timeout).
#[pyclass(module = "wisemove._wisemove")]
pub struct World {
    world: wisemove_worlds::World,
    names: InfoNames,
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (scenario=None))]
    fn new(py: Python<'_>, scenario: Option<&Bound<'_, PyAny>>) -> PyResult<World> {
        let world = wisemove_worlds::World::new(parse_scenario(scenario)?).map_err(value_error)?;
        let names = InfoNames::new(py, &world);
        Ok(World { world, names })
    }

    /// Starts the episode of `seed`; returns the first observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f32>> {
        let obs = self.world.reset(seed);
        array(py, obs.as_slice())
    }

    /// One step with `action` = `[acc, psi_dot]`; returns `(obs, reward,
    /// terminated, truncated, info)`. A wrong shape or a NaN raises `ValueError`; a
    /// step after the episode ended raises `RuntimeError`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let [acc, psi_dot] = action_components::<ACTION_LEN>(action)?;
        if self.world.is_over() {
            return Err(runtime_error(
                "the episode is over: call reset() before step()",
            ));
        }
        let s = self
            .world
            .step(Action { acc, psi_dot })
            .map_err(value_error)?;
        let info = self.names.world_info(py, &self.world, Some(&s.info))?;
        Ok((
            array(py, s.obs.as_slice()),
            s.reward,
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The `info` dict of the current state (as `step` returns it, without the
    /// rules that fired).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.names.world_info(py, &self.world, None)
    }

    /// The observation of the current state.
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        array(py, self.world.observation().as_slice())
    }

    /// An RGB frame of the current state (height × width × 3, uint8).
    #[pyo3(signature = (pixels_per_metre=6.0))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        pixels_per_metre: f64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        render_world(py, &self.world, pixels_per_metre, None)
    }

    /// The lower action bounds `[-max_braking, -max_steering_rate]`.
    #[getter]
    fn action_low(&self) -> [f64; ACTION_LEN] {
        bounds(self.world.scenario()).0
    }

    /// The upper action bounds `[max_acceleration, max_steering_rate]`.
    #[getter]
    fn action_high(&self) -> [f64; ACTION_LEN] {
        bounds(self.world.scenario()).1
    }

    /// The seed of the current episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.world.seed()
    }

    /// The ego's state `(x, y, theta, v, psi)` (m, m, rad, m/s, rad; `(x, y)` is
    /// the rear axle, as in a trace).
    #[getter]
    fn ego(&self) -> (f64, f64, f64, f64, f64) {
        let e = self.world.ego();
        (e.x, e.y, e.theta, e.v, e.psi)
    }

    /// Steps taken since reset.
    #[getter]
    fn step_count(&self) -> u32 {
        self.world.step_count()
    }

    /// Whether the episode has ended.
    #[getter]
    fn is_over(&self) -> bool {
        self.world.is_over()
    }

    /// The scenario in use, every field, as a dict (the JSON object of a scenario
    /// file).
    #[getter]
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        scenario_dict(py, self.world.scenario())
    }

    /// The traffic rules' names, in verdict order.
    #[getter]
    fn rule_names(&self) -> Vec<String> {
        let r = self.world.rules();
        (0..r.len()).map(|i| r.name(i).to_string()).collect()
    }
}

/// Outcome codes of [`VecWorld::step`]: -1 while running, then the outcome's
/// [`OutcomeKind::index`] (the order of the module's `OUTCOMES`).
fn outcome_code(k: Option<OutcomeKind>) -> i8 {
    k.map_or(-1, |k| k.index() as i8)
}

/// N worlds stepped inside Rust in one call, with the GIL released, and reset
/// automatically the step after their episode ends (Gymnasium's "next step"
/// autoreset: that step returns the new episode's first observation, reward 0 and
/// neither flag, and ignores its action). World `i` of `reset(seed)` plays the
/// episode of seed `seed + i`; an autoreset plays `next_seed` of the last one.
#[pyclass(module = "wisemove._wisemove")]
pub struct VecWorld {
    worlds: Vec<wisemove_worlds::World>,
    needs_reset: Vec<bool>,
}

/// What a [`VecWorld`] step writes for one world.
struct Slot<'a> {
    obs: &'a mut [f32],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    outcome: &'a mut i8,
    seed: &'a mut u64,
    cost: &'a mut f64,
}

#[pymethods]
impl VecWorld {
    #[new]
    #[pyo3(signature = (num_envs, scenario=None))]
    fn new(num_envs: usize, scenario: Option<&Bound<'_, PyAny>>) -> PyResult<VecWorld> {
        if num_envs == 0 {
            return Err(value_error("num_envs must be at least 1"));
        }
        if num_envs > 1 << 20 {
            return Err(value_error(format!(
                "num_envs = {num_envs} is more worlds than this vector environment holds (at most 1048576)"
            )));
        }
        let world = wisemove_worlds::World::new(parse_scenario(scenario)?).map_err(value_error)?;
        Ok(VecWorld {
            worlds: vec![world; num_envs],
            needs_reset: vec![false; num_envs],
        })
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.worlds.len()
    }

    /// The episode seed of each world.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.worlds.iter().map(|w| w.seed()).collect()
    }

    /// Resets world `i` with `seed + i`; returns the observations (N × 82).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray2<f32>> {
        let n = self.worlds.len();
        let out = PyArray2::<f32>::zeros(py, [n, OBSERVATION_LEN], false);
        {
            // SAFETY: `out` was just created here and no other reference to it exists.
            let buf = unsafe { out.as_slice_mut() }.expect("a new array is contiguous");
            let worlds = &mut self.worlds;
            py.detach(|| {
                for (i, (w, o)) in worlds
                    .iter_mut()
                    .zip(buf.chunks_exact_mut(OBSERVATION_LEN))
                    .enumerate()
                {
                    let obs = w.reset(seed.wrapping_add(i as u64));
                    o.copy_from_slice(obs.as_slice());
                }
            });
        }
        self.needs_reset.fill(false);
        out
    }

    /// One step of every world with `actions` (N × 2, float32 or float64); returns
    /// `(obs, rewards, terminated, truncated, outcomes, seeds)`: observations
    /// (N × 82), rewards (float64), the flags, each world's outcome code on the
    /// step its episode ended (-1 otherwise; 0 success, 1 collision, 2 violation,
    /// 3 timeout) and each world's episode seed. The actions are all checked
    /// before any world steps: a wrong shape or a NaN raises `ValueError` and
    /// changes nothing.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<i8>>,
        Bound<'py, PyArray1<u64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let n = self.worlds.len();
        let acts = actions_matrix(actions, n)?;
        let obs = PyArray2::<f32>::zeros(py, [n, OBSERVATION_LEN], false);
        let rewards = PyArray1::<f64>::zeros(py, n, false);
        let terminated = PyArray1::<bool>::zeros(py, n, false);
        let truncated = PyArray1::<bool>::zeros(py, n, false);
        let outcomes = PyArray1::<i8>::zeros(py, n, false);
        let seeds = PyArray1::<u64>::zeros(py, n, false);
        let costs = PyArray1::<f64>::zeros(py, n, false);
        {
            // SAFETY: the arrays were just created here; no other reference exists.
            let (o, r, te, tr, oc, se, co) = unsafe {
                (
                    obs.as_slice_mut(),
                    rewards.as_slice_mut(),
                    terminated.as_slice_mut(),
                    truncated.as_slice_mut(),
                    outcomes.as_slice_mut(),
                    seeds.as_slice_mut(),
                    costs.as_slice_mut(),
                )
            };
            let (o, r, te, tr, oc, se, co) = (
                o.map_err(runtime_error)?,
                r.map_err(runtime_error)?,
                te.map_err(runtime_error)?,
                tr.map_err(runtime_error)?,
                oc.map_err(runtime_error)?,
                se.map_err(runtime_error)?,
                co.map_err(runtime_error)?,
            );
            let worlds = &mut self.worlds;
            let needs_reset = &mut self.needs_reset;
            py.detach(|| -> PyResult<()> {
                let slots = o
                    .chunks_exact_mut(OBSERVATION_LEN)
                    .zip(r.iter_mut())
                    .zip(te.iter_mut().zip(tr.iter_mut()))
                    .zip(oc.iter_mut().zip(se.iter_mut()))
                    .zip(co.iter_mut());
                for (i, ((((obs, reward), (terminated, truncated)), (outcome, seed)), cost)) in
                    slots.enumerate()
                {
                    let slot = Slot {
                        obs,
                        reward,
                        terminated,
                        truncated,
                        outcome,
                        seed,
                        cost,
                    };
                    step_one(&mut worlds[i], &mut needs_reset[i], acts[i], slot)?;
                }
                Ok(())
            })?;
        }
        Ok((obs, rewards, terminated, truncated, outcomes, seeds, costs))
    }

    /// An RGB frame of world `index` (height × width × 3, uint8).
    #[pyo3(signature = (index=0, pixels_per_metre=6.0))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        pixels_per_metre: f64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let w = self.worlds.get(index).ok_or_else(|| {
            value_error(format!(
                "world index {index} out of range: {} worlds",
                self.worlds.len()
            ))
        })?;
        render_world(py, w, pixels_per_metre, None)
    }
}

/// Steps (or autoresets) one world into its slot.
fn step_one(
    world: &mut wisemove_worlds::World,
    needs_reset: &mut bool,
    action: [f64; ACTION_LEN],
    slot: Slot<'_>,
) -> PyResult<()> {
    if *needs_reset {
        let obs = world.reset(next_seed(world.seed()));
        slot.obs.copy_from_slice(obs.as_slice());
        *needs_reset = false;
    } else {
        let s = world
            .step(Action {
                acc: action[0],
                psi_dot: action[1],
            })
            .map_err(runtime_error)?;
        slot.obs.copy_from_slice(s.obs.as_slice());
        *slot.reward = s.reward;
        *slot.terminated = s.terminated;
        *slot.truncated = s.truncated;
        *slot.outcome = outcome_code(s.info.outcome.as_ref().map(|o| o.kind()));
        *slot.cost = s.info.cost;
        *needs_reset = s.terminated || s.truncated;
    }
    *slot.seed = world.seed();
    Ok(())
}

/// The rows of an N × 2 action matrix (float32 or float64), checked.
fn actions_matrix(actions: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[f64; ACTION_LEN]>> {
    let rows: Vec<[f64; ACTION_LEN]> = if let Ok(a) = actions.extract::<PyReadonlyArray2<f32>>() {
        check_shape(a.shape(), n)?;
        a.as_array()
            .rows()
            .into_iter()
            .map(|r| [f64::from(r[0]), f64::from(r[1])])
            .collect()
    } else if let Ok(a) = actions.extract::<PyReadonlyArray2<f64>>() {
        check_shape(a.shape(), n)?;
        a.as_array()
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1]])
            .collect()
    } else {
        let shape = actions
            .getattr("shape")
            .map(|s| s.to_string())
            .unwrap_or_else(|_| actions.get_type().to_string());
        return Err(value_error(format!(
            "actions must be a float32 or float64 array of shape ({n}, {ACTION_LEN}), got {shape}"
        )));
    };
    for (i, r) in rows.iter().enumerate() {
        if let Some((j, v)) = r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(value_error(format!(
                "actions[{i}, {j}] is {v}, not a finite number"
            )));
        }
    }
    Ok(rows)
}

fn check_shape(shape: &[usize], n: usize) -> PyResult<()> {
    if shape == [n, ACTION_LEN] {
        Ok(())
    } else {
        Err(value_error(format!(
            "actions must have shape ({n}, {ACTION_LEN}), got {shape:?}"
        )))
    }
}
