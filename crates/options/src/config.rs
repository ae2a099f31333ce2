//! The hierarchy in JSON: [`HierarchyConfig`].
//!
//! ```json
//! {
//!   "scenario": "scenario.json",
//!   "options": {
//!     "KeepLane": {"policy": "programmed"},
//!     "Stop": {"policy": {"learned": "weights/stop.safetensors"}},
//!     "Wait": {"policy": "programmed"},
//!     "Follow": {"policy": "programmed"}
//!   },
//!   "high_level": {"policy": "programmed"},
//!   "planner": {"kind": "none"},
//!   "additional_ltl": true,
//!   "spec": "options.json",
//!   "params": {"timeouts": {"keep_lane": 10}}
//! }
//! ```
//!
//! - `scenario` (optional): a scenario file (path relative to this file) or an inline
//!   scenario object; the defaults when absent.
//! - `options` (required): the options the hierarchy has, by name (`KeepLane`,
//!   `Stop`, `Wait`, `Follow`, `ChangeLane`); a missing option is never chosen
//!   ([`HierarchyConfig::missing_options`]; the command line warns about it). Each
//!   has a `policy`: `"programmed"`, `"random"` (a baseline) or `{"learned": "path"}`
//!   (weights, relative to this file; the file must exist).
//! - `high_level` (required): `{"policy": "programmed"}`, `{"policy": "random"}`
//!   (uniform over the available options, seeded from the episode seed: a baseline)
//!   or `{"policy": {"learned": "path"}}`.
//! - `planner` (optional, default none): `{"kind": "none"}` or
//!   `{"kind": "mcts", "iterations": 100, "max_depth": 5, "exploration": 1.4,
//!   "model": "believed"}`; `model` is the prediction model the search simulates
//!   (`oracle`, `believed`, `constant_velocity`; default `believed`) and
//!   `believed_scenario` (optional) the scenario file (relative to this file) whose
//!   traffic the rebuilding models believe ([`MctsParams`]).
//! - `shield` (optional, default off): `{"kind": "none"}` or `{"kind": "option",
//!   "copies": 8, "horizon_steps": 30, "max_unsafe_fraction": 0.0, "fallback":
//!   "Stop", "action": {"copies": 4, "horizon_steps": 20}}` ([`OptionShieldParams`];
//!   `action` is the per-step check [`ActionShieldParams`], `null` for none;
//!   `model` and `believed_scenario` as the planner's; run by
//!   `wisemove-planning`'s shield).
//! - `additional_ltl` (optional, default true): whether the options' additional LTL
//!   terminates them.
//! - `spec` (optional): the options specification ([`crate::spec`]), a file (path
//!   relative to this file) or an inline object; when absent, the one shipped for
//!   the scenario's world ([`HierarchyConfig::options_spec`]). A given spec may
//!   name only that world's APs. A file is read once and kept inline, so the
//!   config is self-contained.
//! - `profile` (optional, default `shaped`): the training profile of its learned
//!   options ([`crate::Profile`]), recorded by `train low`.
//! - `params` (optional): any subset of [`crate::OptionParams`].
//!
//! Loading is strict: an unknown field or option, a malformed value or a missing
//! weights file is an error that names it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use wisemove_host::json::ObjectError;
use wisemove_worlds::{PredictionModel, Scenario};

use crate::kind::OptionKind;
use crate::params::OptionParams;
use crate::spec::OptionsSpec;

/// Where a policy comes from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyRef {
    /// The programmed (hand-written) policy.
    Programmed,
    /// A uniformly random policy, a baseline: for the high level, uniform over the
    /// available options; for an option, uniform inputs within their bounds; both
    /// seeded from the episode seed and step.
    Random,
    /// A learned policy's weights file (resolved against the config file's folder
    /// by [`HierarchyConfig::load`]).
    Learned(PathBuf),
}

/// One option of the hierarchy.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptionEntry {
    /// Its low-level policy.
    pub policy: PolicyRef,
}

/// The options of a hierarchy, by name.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct OptionEntries {
    /// KeepLane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub KeepLane: Option<OptionEntry>,
    /// Stop.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub Stop: Option<OptionEntry>,
    /// Wait.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub Wait: Option<OptionEntry>,
    /// Follow.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub Follow: Option<OptionEntry>,
    /// ChangeLane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ChangeLane: Option<OptionEntry>,
}

impl OptionEntries {
    /// The entry of `kind`.
    pub fn get(&self, kind: OptionKind) -> Option<&OptionEntry> {
        match kind {
            OptionKind::KeepLane => self.KeepLane.as_ref(),
            OptionKind::Stop => self.Stop.as_ref(),
            OptionKind::Wait => self.Wait.as_ref(),
            OptionKind::Follow => self.Follow.as_ref(),
            OptionKind::ChangeLane => self.ChangeLane.as_ref(),
        }
    }

    /// The place of `kind`'s entry (`None`: the option is not in the hierarchy).
    pub fn slot_mut(&mut self, kind: OptionKind) -> &mut Option<OptionEntry> {
        match kind {
            OptionKind::KeepLane => &mut self.KeepLane,
            OptionKind::Stop => &mut self.Stop,
            OptionKind::Wait => &mut self.Wait,
            OptionKind::Follow => &mut self.Follow,
            OptionKind::ChangeLane => &mut self.ChangeLane,
        }
    }

    /// Every option programmed.
    pub fn all_programmed() -> OptionEntries {
        let p = || {
            Some(OptionEntry {
                policy: PolicyRef::Programmed,
            })
        };
        OptionEntries {
            KeepLane: p(),
            Stop: p(),
            Wait: p(),
            Follow: p(),
            ChangeLane: p(),
        }
    }
}

/// The high-level policy entry.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HighLevelEntry {
    /// Its policy.
    pub policy: PolicyRef,
}

/// The planner over options.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum PlannerConfig {
    /// No planner: the high-level policy decides.
    #[default]
    None,
    /// Monte Carlo tree search over options (run by `wisemove-planning`).
    Mcts(MctsParams),
}

impl PlannerConfig {
    /// MCTS with every budget and constant at its default.
    pub fn default_mcts() -> PlannerConfig {
        PlannerConfig::Mcts(MctsParams::default())
    }
}

/// Monte Carlo tree search's budget and constants: a hierarchy file's
/// `{"kind": "mcts", ...}` planner, missing fields at their defaults. The planner
/// (`wisemove-planning`) checks the ranges when it is built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MctsParams {
    /// Simulations per decision; 0: no search (the high-level policy's choice).
    /// At most what the search tree (about 100 bytes a node) lets fit in half the
    /// available memory (`wisemove_host::memory::memory_budget`). Default 100.
    pub iterations: u32,
    /// Options per simulated path at most, tree and rollout together (at least 1).
    /// Default 5.
    pub max_depth: u32,
    /// PUCT exploration constant `c` (≥ 0), in units of the high-level reward.
    /// Default 1.4.
    pub exploration: f64,
    /// Discount per option (edge), in (0, 1]. Default 0.95.
    pub gamma: f64,
    /// Weight `ε` of the uniform prior mixed into the high-level policy's prior, in
    /// \[0, 1\] (so a programmed policy's one-hot prior still lets the other options
    /// be tried). Default 0.25.
    pub prior_epsilon: f64,
    /// How the search predicts the world it simulates
    /// ([`wisemove_worlds::PredictionModel`]): `oracle` (a re-seeded copy of the
    /// true world), `believed` (rebuilt from what the ego observes, the hidden rest
    /// drawn from the believed scenario) or `constant_velocity`. Default `believed`.
    pub model: PredictionModel,
    /// The believed scenario of the `believed` and `constant_velocity` models: a
    /// scenario file (relative to the hierarchy file; kept inline once loaded) or an
    /// inline scenario of the same world; of it only the other road users' side is
    /// used ([`wisemove_worlds::prediction_scenario`]). Absent: the world's default
    /// scenario.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub believed_scenario: Option<BelievedScenario>,
}

impl Default for MctsParams {
    fn default() -> Self {
        MctsParams {
            iterations: 100,
            max_depth: 5,
            exploration: 1.4,
            gamma: 0.95,
            prior_epsilon: 0.25,
            model: PredictionModel::default(),
            believed_scenario: None,
        }
    }
}

/// The runtime shield over options: a hierarchy file's `shield` block. Off
/// (`{"kind": "none"}`) by default. `wisemove-planning` runs it and checks the
/// ranges when it is built.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ShieldConfig {
    /// No shield: the decider's choice runs as it is.
    #[default]
    None,
    /// Before an option starts, simulate each available option on re-seeded world
    /// copies and veto those that break a traffic rule or collide too often.
    Option(OptionShieldParams),
}

impl ShieldConfig {
    /// The option shield with every field at its default.
    pub fn default_option() -> ShieldConfig {
        ShieldConfig::Option(OptionShieldParams::default())
    }

    /// Whether the shield is on.
    pub fn is_on(&self) -> bool {
        !matches!(self, ShieldConfig::None)
    }
}

/// The option shield's budget and threshold: a hierarchy file's
/// `{"kind": "option", ...}` shield, missing fields at their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptionShieldParams {
    /// Re-seeded world copies each candidate option is simulated on (at least 1).
    /// Default 8.
    pub copies: u32,
    /// World steps simulated per copy (at least 1): the option, then, if it ends
    /// first, the high-level policy's next options. Default 30 (3 s).
    pub horizon_steps: u32,
    /// An option is vetoed when more than this fraction of its copies break a
    /// traffic rule, leave the road or collide, in \[0, 1\]. Default 0 (any
    /// unsafe copy vetoes).
    pub max_unsafe_fraction: f64,
    /// The option run when every available option is vetoed, if it is available
    /// then (it must be in the hierarchy); otherwise the least unsafe options are
    /// left to the decider. Default `Stop`.
    pub fallback: OptionKind,
    /// The per-step action check while an option runs; `null` turns it off.
    /// Default on, with its defaults.
    pub action: Option<ActionShieldParams>,
    /// How the shield predicts the copies it simulates (as the planner's `model`).
    /// Default `believed`.
    pub model: PredictionModel,
    /// The believed scenario of the rebuilding models (as the planner's
    /// `believed_scenario`). Absent: the world's default scenario.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub believed_scenario: Option<BelievedScenario>,
}

/// The action shield: before each world step of a running option, the policy's
/// action is simulated on re-seeded copies (that action, then the option's policy)
/// and, when more than the shield's `max_unsafe_fraction` of them break a rule or
/// collide and braking hard in the lane is safer on the same copies, replaced by
/// that braking.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActionShieldParams {
    /// Re-seeded copies per step (at least 1). Default 4.
    pub copies: u32,
    /// World steps simulated per copy (at least 1). Default 20 (2 s).
    pub horizon_steps: u32,
}

impl Default for ActionShieldParams {
    fn default() -> Self {
        ActionShieldParams {
            copies: 4,
            horizon_steps: 20,
        }
    }
}

impl Default for OptionShieldParams {
    fn default() -> Self {
        OptionShieldParams {
            copies: 8,
            horizon_steps: 30,
            max_unsafe_fraction: 0.0,
            fallback: OptionKind::Stop,
            action: Some(ActionShieldParams::default()),
            model: PredictionModel::default(),
            believed_scenario: None,
        }
    }
}

/// Who decides the next option: the planner and the shield over it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Planning {
    /// The planner (none: the high-level policy).
    pub planner: PlannerConfig,
    /// The shield (none: off).
    pub shield: ShieldConfig,
}

impl From<PlannerConfig> for Planning {
    /// That planner, no shield.
    fn from(planner: PlannerConfig) -> Planning {
        Planning {
            planner,
            shield: ShieldConfig::None,
        }
    }
}

fn yes() -> bool {
    true
}

fn is_off(s: &ShieldConfig) -> bool {
    !s.is_on()
}

fn is_shaped(p: &crate::spec::Profile) -> bool {
    *p == crate::spec::Profile::Shaped
}

/// A planner's or shield's `believed_scenario` as its block gives it: a scenario
/// file's name or an inline scenario object (read over its world's defaults and
/// checked when the block is parsed). Loading a hierarchy reads the file and keeps
/// the scenario ([`BelievedScenario::resolve`]), so a loaded hierarchy holds only
/// [`BelievedScenario::Given`], and a written one carries it inline.
#[derive(Clone, Debug, PartialEq)]
pub enum BelievedScenario {
    /// A scenario file, relative to the hierarchy file, not read yet.
    File(PathBuf),
    /// The scenario.
    Given(Box<Scenario>),
}

impl Serialize for BelievedScenario {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            BelievedScenario::File(path) => path.serialize(s),
            BelievedScenario::Given(scenario) => scenario.overrides().serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for BelievedScenario {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::String(file) => Ok(BelievedScenario::File(file.into())),
            v @ serde_json::Value::Object(_) => Scenario::from_value(v)
                .map(|s| BelievedScenario::Given(Box::new(s)))
                .map_err(serde::de::Error::custom),
            other => Err(serde::de::Error::custom(format!(
                "expected a file name or a scenario object, found {other}"
            ))),
        }
    }
}

impl BelievedScenario {
    /// Reads a file setting (relative to `dir`) and checks the setting: the
    /// scenario must load and be of `world`, and only a rebuilding `model` takes
    /// one.
    pub fn resolve(
        &mut self,
        model: PredictionModel,
        dir: &Path,
        world: wisemove_worlds::WorldKind,
    ) -> Result<(), String> {
        if let BelievedScenario::File(file) = self {
            *self = BelievedScenario::Given(Box::new(read_scenario_file(&dir.join(&*file))?));
        }
        let Some(scenario) = belief_of(model, Some(self))? else {
            return Ok(());
        };
        if scenario.world != world {
            return Err(format!(
                "the believed scenario is of the {} world, the hierarchy's of {}",
                scenario.world.as_str(),
                world.as_str()
            ));
        }
        Ok(())
    }
}

/// Reads the scenario file `path` (a hierarchy's or a believed one); the error
/// names the file.
fn read_scenario_file(path: &Path) -> Result<Scenario, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    Scenario::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The believed scenario of a planner or shield block, `None` when absent; an
/// error when it comes with a model that does not rebuild the world (`oracle`)
/// or is a file not read yet (a block that did not come through
/// [`HierarchyConfig::load`] or [`BelievedScenario::resolve`]).
pub fn belief_of(
    model: PredictionModel,
    setting: Option<&BelievedScenario>,
) -> Result<Option<&Scenario>, String> {
    match setting {
        None => Ok(None),
        Some(_) if !model.rebuilds() => Err(format!(
            "the {model} model simulates the true world; only the believed and \
             constant_velocity models take a believed scenario"
        )),
        Some(BelievedScenario::Given(scenario)) => Ok(Some(scenario)),
        Some(BelievedScenario::File(file)) => Err(format!(
            "the believed scenario file {} was not read (a hierarchy's files are read \
             when it is loaded)",
            file.display()
        )),
    }
}

/// A hierarchy, loaded: what a hierarchy file says, every setting read and
/// checked once ([`HierarchyConfig::load`]): the scenario typed and checked, the
/// specification read and checked against the scenario's world, weights paths
/// resolved, believed scenarios read. Serialising it writes a self-contained
/// hierarchy file (the scenario as its overrides, the spec and believed scenarios
/// inline).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HierarchyConfig {
    /// The scenario (see the module docs); the default world's defaults when the
    /// file gives none.
    #[serde(
        serialize_with = "wisemove_worlds::scenario::as_overrides::serialize",
        skip_serializing_if = "Scenario::is_default"
    )]
    pub scenario: Scenario,
    /// The options and their low-level policies.
    pub options: OptionEntries,
    /// The high-level policy.
    pub high_level: HighLevelEntry,
    /// The planner.
    pub planner: PlannerConfig,
    /// The runtime shield over the planner's choices (off when absent).
    #[serde(skip_serializing_if = "is_off")]
    pub shield: ShieldConfig,
    /// Whether the additional LTL is on. Default true.
    pub additional_ltl: bool,
    /// The file's own options specification, checked against the scenario's
    /// world; `None`: the world's shipped one ([`HierarchyConfig::options_spec`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spec: Option<OptionsSpec>,
    /// The training profile its learned options were trained under (`shaped` or
    /// `verdict`; see [`crate::Profile`]): what an option environment built from
    /// this file pays as low-level reward. Default `shaped` (not written then).
    #[serde(skip_serializing_if = "is_shaped")]
    pub profile: crate::spec::Profile,
    /// The option parameters.
    pub params: OptionParams,
}

/// A hierarchy file as its JSON gives it, before [`HierarchyConfig::from_json`]
/// reads the files it names and checks it (its fields are
/// [`HierarchyConfig`]'s).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HierarchyFile {
    #[serde(default)]
    scenario: Option<serde_json::Value>,
    options: OptionEntries,
    high_level: HighLevelEntry,
    #[serde(default)]
    planner: PlannerConfig,
    #[serde(default)]
    shield: ShieldConfig,
    #[serde(default = "yes")]
    additional_ltl: bool,
    #[serde(default)]
    spec: Option<serde_json::Value>,
    #[serde(default)]
    profile: crate::spec::Profile,
    #[serde(default)]
    params: OptionParams,
}

/// Why a hierarchy file is unusable.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("reading hierarchy file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The JSON is malformed, has an unknown field or option, or a bad value.
    #[error("hierarchy file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde's message (it names the field, line and column).
        message: String,
    },
    /// No option is listed.
    #[error("hierarchy file {path}: `options` lists no option")]
    NoOptions {
        /// The file.
        path: PathBuf,
    },
    /// A weights file does not exist.
    #[error("hierarchy file {path}: {what}: weights file {weights} not found")]
    MissingWeights {
        /// The file.
        path: PathBuf,
        /// `options.Stop.policy` or `high_level.policy`.
        what: String,
        /// The resolved weights path.
        weights: PathBuf,
    },
    /// The scenario is unusable.
    #[error("hierarchy file {path}: scenario: {message}")]
    Scenario {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The options specification is unusable.
    #[error("hierarchy file {path}: spec: {}", .source.render())]
    Spec {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: crate::spec::SpecError,
    },
    /// A prediction model's setting is unusable (`planner.believed_scenario`, …).
    #[error("hierarchy file {path}: {field}: {message}")]
    Prediction {
        /// The file.
        path: PathBuf,
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An option parameter is out of range.
    #[error("hierarchy file {path}: params: {source}")]
    Param {
        /// The file.
        path: PathBuf,
        /// The range error.
        source: crate::params::ParamError,
    },
}

impl HierarchyConfig {
    /// Every option programmed, programmed high level, no planner, additional LTL on,
    /// default scenario and parameters.
    pub fn programmed() -> HierarchyConfig {
        HierarchyConfig {
            scenario: Scenario::default(),
            options: OptionEntries::all_programmed(),
            high_level: HighLevelEntry {
                policy: PolicyRef::Programmed,
            },
            planner: PlannerConfig::None,
            shield: ShieldConfig::None,
            additional_ltl: true,
            spec: None,
            profile: crate::spec::Profile::Shaped,
            params: OptionParams::default(),
        }
    }

    /// The all-programmed hierarchy on `world`'s default scenario; its
    /// specification is then the world's shipped one
    /// ([`HierarchyConfig::options_spec`]).
    pub fn programmed_on(world: wisemove_worlds::WorldKind) -> HierarchyConfig {
        HierarchyConfig {
            scenario: Scenario::for_world(world),
            ..HierarchyConfig::programmed()
        }
    }

    /// Reads and checks a hierarchy file; weights and scenario paths are resolved
    /// against its folder and must exist; the scenario is loaded and checked.
    pub fn load(path: &Path) -> Result<HierarchyConfig, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        HierarchyConfig::from_json(&text, path, dir)
    }

    /// Parses `text` (named `path` in errors), resolving relative paths against
    /// `dir`, and checks it: the one reading of a hierarchy file.
    pub fn from_json(text: &str, path: &Path, dir: &Path) -> Result<HierarchyConfig, ConfigError> {
        let p = || path.to_path_buf();
        let file: HierarchyFile =
            wisemove_host::json::from_object_str(text).map_err(|e| ConfigError::Parse {
                path: p(),
                message: match e {
                    ObjectError::NotAnObject => {
                        "a hierarchy is a JSON object (see the shipped configs/programmed.json)"
                            .into()
                    }
                    ObjectError::Parse(e) => e.to_string(),
                },
            })?;
        if OptionKind::ALL
            .iter()
            .all(|k| file.options.get(*k).is_none())
        {
            return Err(ConfigError::NoOptions { path: p() });
        }
        file.params
            .validate()
            .map_err(|source| ConfigError::Param { path: p(), source })?;
        let scenario_error = |message: String| ConfigError::Scenario { path: p(), message };
        let scenario = match file.scenario {
            None => Scenario::default(),
            Some(serde_json::Value::String(name)) => {
                read_scenario_file(&dir.join(name)).map_err(scenario_error)?
            }
            Some(v @ serde_json::Value::Object(_)) => {
                Scenario::from_value(v).map_err(|e| scenario_error(e.to_string()))?
            }
            Some(other) => {
                return Err(scenario_error(format!(
                    "expected a file name or a scenario object, found {other}"
                )))
            }
        };
        let world = scenario.world;
        // the spec: read once (a file's or the inline one) and checked over the
        // scenario's world's APs
        let spec_error = |source| ConfigError::Spec { path: p(), source };
        let spec = match file.spec {
            None => None,
            Some(serde_json::Value::String(name)) => {
                Some(OptionsSpec::load_for(&dir.join(name), world).map_err(spec_error)?)
            }
            Some(v) => {
                let inline = Path::new("(inline)");
                let spec = OptionsSpec::from_value(&v, inline).map_err(spec_error)?;
                spec.check_world(world, inline).map_err(spec_error)?;
                Some(spec)
            }
        };
        let mut c = HierarchyConfig {
            scenario,
            options: file.options,
            high_level: file.high_level,
            planner: file.planner,
            shield: file.shield,
            additional_ltl: file.additional_ltl,
            spec,
            profile: file.profile,
            params: file.params,
        };
        for (what, policy) in c.policies_mut() {
            if let PolicyRef::Learned(w) = policy {
                let full = dir.join(&*w);
                if !full.is_file() {
                    return Err(ConfigError::MissingWeights {
                        path: p(),
                        what,
                        weights: full,
                    });
                }
                *w = full;
            }
        }
        let mut believed = Vec::new();
        if let PlannerConfig::Mcts(m) = &mut c.planner {
            believed.push((
                "planner.believed_scenario",
                m.model,
                &mut m.believed_scenario,
            ));
        }
        if let ShieldConfig::Option(o) = &mut c.shield {
            believed.push((
                "shield.believed_scenario",
                o.model,
                &mut o.believed_scenario,
            ));
        }
        for (field, model, setting) in believed {
            if let Some(setting) = setting {
                setting
                    .resolve(model, dir, world)
                    .map_err(|message| ConfigError::Prediction {
                        path: p(),
                        field,
                        message,
                    })?;
            }
        }
        Ok(c)
    }

    /// The file's planner and shield.
    pub fn planning(&self) -> Planning {
        Planning {
            planner: self.planner.clone(),
            shield: self.shield.clone(),
        }
    }

    /// The options specification: the file's own, or the one shipped for the
    /// scenario's world (the one place that choice is made).
    pub fn options_spec(&self) -> &OptionsSpec {
        self.spec
            .as_ref()
            .unwrap_or_else(|| OptionsSpec::standard_for(self.scenario.world))
    }

    /// Every policy of the file with its place (`options.Stop.policy`,
    /// `high_level.policy`), the listed options first, for rewriting them (weights
    /// paths, say).
    pub fn policies_mut(&mut self) -> impl Iterator<Item = (String, &mut PolicyRef)> {
        let HierarchyConfig {
            options,
            high_level,
            ..
        } = self;
        let OptionEntries {
            KeepLane,
            Stop,
            Wait,
            Follow,
            ChangeLane,
        } = options;
        OptionKind::ALL
            .into_iter()
            .zip([KeepLane, Stop, Wait, Follow, ChangeLane])
            .filter_map(|(kind, slot)| {
                slot.as_mut()
                    .map(|e| (format!("options.{kind}.policy"), &mut e.policy))
            })
            .chain(std::iter::once((
                "high_level.policy".to_string(),
                &mut high_level.policy,
            )))
    }

    /// The options the file leaves out, in option order. They are never chosen; a
    /// hierarchy without some options is a legitimate ablation, so loading accepts
    /// it and the command line warns about it on stderr.
    pub fn missing_options(&self) -> Vec<OptionKind> {
        OptionKind::ALL
            .into_iter()
            .filter(|k| self.options.get(*k).is_none())
            .collect()
    }

    /// The options listed, and their policies.
    pub fn option_policies(&self) -> impl Iterator<Item = (OptionKind, &PolicyRef)> {
        OptionKind::ALL
            .into_iter()
            .filter_map(|k| self.options.get(k).map(|e| (k, &e.policy)))
    }
}
