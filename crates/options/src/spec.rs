//! The options specification: every option's conditions and constraints as LTL,
//! read from a JSON file ([`OptionsSpec`]), so that a researcher changes a
//! precondition, a success condition or an additional property by editing a file,
//! never Rust. The shipped default is `configs/options.json` (built into the crate:
//! [`OptionsSpec::standard`]).
//!
//! ```json
//! {
//!   "options": {
//!     "Stop": {
//!       "precondition": "G(not has_stopped_in_stop_region)",
//!       "success": "F(stopped_now and in_stop_region)",
//!       "success_at_timeout": "false",
//!       "success_at_goal": "true",
//!       "additional": [
//!         {"name": "keep_distance", "formula": "G(not veh_ahead_too_close)",
//!          "reward": -1.0, "terminates": true, "meaning": "safety: ..."}
//!       ]
//!     },
//!     "KeepLane": {"...": "..."}, "Wait": {"...": "..."},
//!     "Follow": {"...": "..."}, "ChangeLane": {"...": "..."}
//!   }
//! }
//! ```
//!
//! Every option must be given, with every field but `additional` (which may be an
//! empty list). What each field means, as [`crate::RunningOption`] reads it:
//! - `precondition`: monitored from the option's start state on; the option may
//!   start only where a fresh monitor fed that one state does not answer FALSE, and
//!   it ends (as a failure) when the verdict becomes FALSE.
//! - `success`: monitored over the states the option's steps reach (the start state
//!   is not fed); the option succeeds when the verdict becomes TRUE.
//! - `success_at_timeout`: a *state formula* (no temporal operator) judged on the
//!   state in which the option's timeout is reached: TRUE makes the timeout a
//!   success, FALSE a failure (options with no natural end succeed by ending in a
//!   state the next option could start from).
//! - `success_at_goal`: a state formula judged when the ego reaches the world's goal
//!   during the run: TRUE counts it as the option's success.
//! - `additional`: the option's additional LTL (the group [`ADDITIONAL_GROUP`],
//!   switched on or off as one for the paper's Table 2 ablation); each a
//!   violation-mode property: `name` (unique within the option), `formula`,
//!   `reward` added on the step it becomes FALSE (optional; the parameters'
//!   `rewards.additional_ltl` when absent), `terminates` (whether it ends the
//!   option; default true, and none does under the scenario's `terminate_on:
//!   collision`), `cost` (its weight in the step's cost; default 1) and
//!   `meaning` (free text for people).
//!
//! The numbers that are not logic (timeouts, shaping weights, starts) stay in
//! [`crate::OptionParams`], the one home of the options' constants.
//!
//! Formulas are in the verifier's grammar over the worlds' APs
//! (`wisemove_worlds::AP_NAMES`; [`OptionsSpec::check_world`] narrows them to one
//! world's); a formula that does not parse, or names an unknown AP, is an error
//! naming the option and the field, with the formula and a caret under the error
//! ([`SpecError::render`]).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};
use wisemove_verifier::{parse, Formula, Monitor, Valuation, Verdict, VerifierError};
use wisemove_worlds::{ap_registry, ap_registry_for, WorldKind};

use crate::kind::OptionKind;

/// The group name of the additional-LTL properties.
pub const ADDITIONAL_GROUP: &str = "additional";

/// The shipped specification's text (`configs/options.json`): the
/// `simple_intersection` world's; every world's is its definition's
/// ([`wisemove_worlds::WorldDefinition::options_spec`]).
pub const STANDARD_SPEC_JSON: &str = wisemove_worlds::kind::SIMPLE_INTERSECTION.options_spec.text;

/// The shipped specification's name in errors and reports.
pub const STANDARD_SPEC_NAME: &str = wisemove_worlds::kind::SIMPLE_INTERSECTION.options_spec.path;

fn yes() -> bool {
    true
}

/// How the low-level reward and the kept policy of a training run are made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// Hand-written reward shaping on every step (speed against a reference, lane,
    /// heading, steering, comfort: `OptionParams::rewards`) on top of the verdicts'
    /// rewards, and by default the run's best policy on validation episodes kept.
    /// What the shipped policies were trained with.
    #[default]
    Shaped,
    /// The paper's protocol: rewards from verdicts alone (the success and failure
    /// rewards, each additional property's reward), no shaping term, and the
    /// run's last policy kept (no selection on validation episodes).
    Verdict,
    /// The verdicts' rewards plus one generic per-step penalty, the same for every
    /// option (control effort, jerk, steering, lane offset, heading error:
    /// `OptionParams::rewards.generic`), no reference speed; the last policy kept,
    /// as under `verdict`. A car standing still pays no penalty, so waiting is the
    /// safe local optimum the paper's liveness constraints are there to break.
    Generic,
}

impl Profile {
    /// Every profile, in the order the CLI and the docs list them.
    pub const ALL: [Profile; 3] = [Profile::Verdict, Profile::Shaped, Profile::Generic];

    /// Every profile's name, in [`Profile::ALL`]'s order.
    pub const NAMES: [&'static str; 3] = ["verdict", "shaped", "generic"];

    /// `shaped`, `verdict` or `generic`.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Verdict => Self::NAMES[0],
            Profile::Shaped => Self::NAMES[1],
            Profile::Generic => Self::NAMES[2],
        }
    }

    /// The profile called `name`.
    pub fn from_name(name: &str) -> Result<Profile, String> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                format!(
                    "unknown training profile `{name}`: expected one of {}",
                    Self::NAMES.join(", ")
                )
            })
    }

    /// Whether a run under this profile keeps its best policy on validation
    /// episodes (`shaped`) rather than its last one (`verdict`, `generic`: the
    /// paper's protocol selects nothing).
    pub fn selects_on_validation(self) -> bool {
        match self {
            Profile::Shaped => true,
            Profile::Verdict | Profile::Generic => false,
        }
    }
}

impl std::fmt::Display for Profile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One additional-LTL property of an option, as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdditionalProperty {
    /// Its name, unique within its option; reports and traces use it.
    pub name: String,
    /// The LTL formula (violation mode: it acts when its verdict becomes FALSE).
    pub formula: String,
    /// The reward added on the step it becomes FALSE; absent: the parameters'
    /// `rewards.additional_ltl`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<f64>,
    /// Whether its violation ends the option. Default true (and none does under
    /// the scenario's `terminate_on: collision`).
    #[serde(default = "yes")]
    pub terminates: bool,
    /// What it asks for, in words (documentation only).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub meaning: String,
    /// Its weight in the step's cost when it is violated (finite, ≥ 0). Default
    /// 1.0 (written only when not the default).
    #[serde(default = "unit_cost", skip_serializing_if = "is_unit_cost")]
    pub cost: f64,
}

fn unit_cost() -> f64 {
    wisemove_worlds::rules::UNIT_COST
}

fn is_unit_cost(cost: &f64) -> bool {
    *cost == wisemove_worlds::rules::UNIT_COST
}

/// One option's conditions and constraints (see the module docs for each field).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptionSpec {
    /// The precondition (the paper's Table 1 by default).
    pub precondition: String,
    /// The success condition, satisfaction mode, over the states after each step.
    pub success: String,
    /// A state formula: whether reaching the option's timeout is a success.
    pub success_at_timeout: String,
    /// A state formula: whether the ego reaching the world's goal is the option's
    /// success.
    pub success_at_goal: String,
    /// The additional LTL.
    #[serde(default)]
    pub additional: Vec<AdditionalProperty>,
}

/// Every option's specification, by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SpecOptions {
    /// KeepLane.
    pub KeepLane: OptionSpec,
    /// Stop.
    pub Stop: OptionSpec,
    /// Wait.
    pub Wait: OptionSpec,
    /// Follow.
    pub Follow: OptionSpec,
    /// ChangeLane.
    pub ChangeLane: OptionSpec,
}

/// An options specification file (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptionsSpec {
    /// The options' conditions.
    pub options: SpecOptions,
}

/// Why a specification is unusable. Every variant names the file and, where it is
/// one field's fault, the field (`options.Stop.additional[1].formula`).
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The file cannot be read.
    #[error("reading options spec {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The JSON is malformed, lacks a field or has an unknown one.
    #[error("options spec {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde's message (it names the field, line and column).
        message: String,
    },
    /// A formula does not parse or names an unknown AP.
    #[error("options spec {path}: {field}: {source}")]
    Formula {
        /// The file.
        path: PathBuf,
        /// The field (`options.Stop.success`).
        field: String,
        /// The formula as written.
        formula: String,
        /// The verifier's error.
        source: Box<VerifierError>,
    },
    /// A field that must be a state formula uses a temporal operator.
    #[error(
        "options spec {path}: {field}: `{formula}` must be a state formula \
         (no F, G, X or U: it is judged on one state)"
    )]
    NotAStateFormula {
        /// The file.
        path: PathBuf,
        /// The field.
        field: String,
        /// The formula as written.
        formula: String,
    },
    /// Two additional properties of one option share a name.
    #[error("options spec {path}: {field}: property name `{name}` is used twice")]
    DuplicateProperty {
        /// The file.
        path: PathBuf,
        /// The option's `additional` field.
        field: String,
        /// The repeated name.
        name: String,
    },
    /// A property has an empty name.
    #[error("options spec {path}: {field}: a property needs a name")]
    EmptyName {
        /// The file.
        path: PathBuf,
        /// The property's `name` field.
        field: String,
    },
    /// A reward is not a finite number.
    #[error("options spec {path}: {field}: reward {value} is not finite")]
    Reward {
        /// The file.
        path: PathBuf,
        /// The `reward` field.
        field: String,
        /// The value given.
        value: f64,
    },
    /// A cost weight is negative or not finite.
    #[error("options spec {path}: {field}: cost {value} must be a non-negative finite number")]
    Cost {
        /// The file.
        path: PathBuf,
        /// The `cost` field.
        field: String,
        /// The value given.
        value: f64,
    },
    /// More additional properties than a property set holds.
    #[error("options spec {path}: {field}: at most {max} properties, got {count}")]
    TooManyProperties {
        /// The file.
        path: PathBuf,
        /// The option's `additional` field.
        field: String,
        /// Properties given.
        count: usize,
        /// The limit.
        max: usize,
    },
}

impl SpecError {
    /// The message for a person: like `Display`, but a formula that does not parse
    /// is shown with a caret line under the error.
    pub fn render(&self) -> String {
        if let SpecError::Formula {
            path,
            field,
            formula,
            source,
        } = self
        {
            if let VerifierError::Parse(e) = source.as_ref() {
                return format!(
                    "options spec {}: {field}: formula does not parse:\n{}",
                    path.display(),
                    e.render(formula)
                );
            }
        }
        self.to_string()
    }
}

impl SpecOptions {
    /// The specification of `kind`.
    pub fn get(&self, kind: OptionKind) -> &OptionSpec {
        match kind {
            OptionKind::KeepLane => &self.KeepLane,
            OptionKind::Stop => &self.Stop,
            OptionKind::Wait => &self.Wait,
            OptionKind::Follow => &self.Follow,
            OptionKind::ChangeLane => &self.ChangeLane,
        }
    }

    /// The specification of `kind`, to edit.
    pub fn get_mut(&mut self, kind: OptionKind) -> &mut OptionSpec {
        match kind {
            OptionKind::KeepLane => &mut self.KeepLane,
            OptionKind::Stop => &mut self.Stop,
            OptionKind::Wait => &mut self.Wait,
            OptionKind::Follow => &mut self.Follow,
            OptionKind::ChangeLane => &mut self.ChangeLane,
        }
    }
}

/// One option's formulas, compiled (monitors reset).
#[derive(Clone)]
pub struct CompiledOption {
    /// The precondition's monitor.
    pub precondition: Monitor,
    /// The success condition's monitor.
    pub success: Monitor,
    /// The timeout's state condition.
    pub success_at_timeout: StateCondition,
    /// The goal's state condition.
    pub success_at_goal: StateCondition,
}

/// A state formula, compiled: judged on one valuation.
#[derive(Clone)]
pub struct StateCondition(Monitor);

impl StateCondition {
    /// Whether the formula holds on the state `aps`.
    pub fn holds(&self, aps: Valuation) -> bool {
        let mut m = self.0.clone();
        m.reset();
        m.step(aps) == Verdict::True
    }
}

/// Whether `f` has no temporal operator.
fn is_state_formula(f: &Formula) -> bool {
    match f {
        Formula::True | Formula::False | Formula::Ap { .. } => true,
        Formula::Not(a) => is_state_formula(a),
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Implies(a, b) => {
            is_state_formula(a) && is_state_formula(b)
        }
        _ => false,
    }
}

impl OptionsSpec {
    /// The shipped specification of the default world (`configs/options.json`),
    /// parsed and checked once.
    pub fn standard() -> &'static OptionsSpec {
        OptionsSpec::standard_for(WorldKind::default())
    }

    /// The shipped specification of `world` (its definition's
    /// [`wisemove_worlds::WorldDefinition::options_spec`]: `configs/options.json`,
    /// `configs/two_way_stop/options.json`), parsed and checked once.
    pub fn standard_for(world: WorldKind) -> &'static OptionsSpec {
        static SHIPPED: [OnceLock<OptionsSpec>; WorldKind::ALL.len()] =
            [const { OnceLock::new() }; WorldKind::ALL.len()];
        SHIPPED[world.index()].get_or_init(|| {
            let file = &world.definition().options_spec;
            OptionsSpec::from_json(file.text, Path::new(file.path))
                .unwrap_or_else(|e| panic!("the shipped {} is valid: {e}", file.path))
        })
    }

    /// Reads and checks a specification file.
    pub fn load(path: &Path) -> Result<OptionsSpec, SpecError> {
        let text = std::fs::read_to_string(path).map_err(|source| SpecError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        OptionsSpec::from_json(&text, path)
    }

    /// Reads and checks a specification file for `world`: [`OptionsSpec::load`],
    /// then [`OptionsSpec::check_world`] (a spec written for another world may
    /// name an AP this one lacks). Every entry point that takes a spec file reads
    /// it through this.
    pub fn load_for(path: &Path, world: WorldKind) -> Result<OptionsSpec, SpecError> {
        let spec = OptionsSpec::load(path)?;
        spec.check_world(world, path)?;
        Ok(spec)
    }

    /// Parses and checks `text` (named `path` in errors).
    pub fn from_json(text: &str, path: &Path) -> Result<OptionsSpec, SpecError> {
        let spec: OptionsSpec =
            wisemove_host::json::from_object_str(text).map_err(|e| SpecError::Parse {
                path: path.to_path_buf(),
                message: match e {
                    wisemove_host::json::ObjectError::NotAnObject => {
                        "an options spec is a JSON object (see the shipped configs/options.json)"
                            .into()
                    }
                    other => other.to_string(),
                },
            })?;
        spec.check(path)?;
        Ok(spec)
    }

    /// Reads a specification given as a JSON value (an inline object of a hierarchy
    /// file, say); `path` names it in errors.
    pub fn from_value(value: &serde_json::Value, path: &Path) -> Result<OptionsSpec, SpecError> {
        OptionsSpec::from_json(&value.to_string(), path)
    }

    /// Checks every formula, name and reward (what [`crate::OptionLibrary::with_spec`] would
    /// refuse), naming the field.
    pub fn check(&self, path: &Path) -> Result<(), SpecError> {
        for kind in OptionKind::ALL {
            self.compile_option(kind, path)?;
            self.check_additional(kind, path)?;
            for (i, p) in self.options.get(kind).additional.iter().enumerate() {
                let field = format!("options.{kind}.additional[{i}].formula");
                compile_formula(&p.formula, &field, path)?;
            }
        }
        Ok(())
    }

    /// Checks that every formula names only APs of `world`
    /// (`wisemove_worlds::ap_registry_for`): a specification written for one world
    /// may name an AP that another world does not have (`gap_is_safe` on
    /// `simple_intersection`). The error names the field, as [`OptionsSpec::check`]'s.
    pub fn check_world(&self, world: WorldKind, path: &Path) -> Result<(), SpecError> {
        // parsing over the world's registry names a foreign AP; the formulas were
        // compiled by `check` when the spec was read
        for (field, formula) in self.formulas() {
            wisemove_verifier::parse(&formula, ap_registry_for(world)).map_err(|source| {
                SpecError::Formula {
                    path: path.to_path_buf(),
                    field,
                    formula: formula.clone(),
                    source: Box::new(source.into()),
                }
            })?;
        }
        Ok(())
    }

    /// Compiles `kind`'s conditions (not its additional LTL, which the option
    /// library builds into a property set with the parameters' default reward).
    pub fn compile_option(
        &self,
        kind: OptionKind,
        path: &Path,
    ) -> Result<CompiledOption, SpecError> {
        let o = self.options.get(kind);
        let field = |name: &str| format!("options.{kind}.{name}");
        let monitor = |name: &str, formula: &str| -> Result<Monitor, SpecError> {
            compile_formula(formula, &field(name), path)
        };
        let state = |name: &str, formula: &str| -> Result<StateCondition, SpecError> {
            let m = monitor(name, formula)?;
            let f = parse(formula, ap_registry()).expect("the formula compiled");
            if !is_state_formula(&f) {
                return Err(SpecError::NotAStateFormula {
                    path: path.to_path_buf(),
                    field: field(name),
                    formula: formula.to_string(),
                });
            }
            Ok(StateCondition(m))
        };
        Ok(CompiledOption {
            precondition: monitor("precondition", &o.precondition)?,
            success: monitor("success", &o.success)?,
            success_at_timeout: state("success_at_timeout", &o.success_at_timeout)?,
            success_at_goal: state("success_at_goal", &o.success_at_goal)?,
        })
    }

    /// Checks `kind`'s additional properties' count, names and rewards (not their
    /// formulas, which the option library compiles once into its property set).
    pub(crate) fn check_additional(&self, kind: OptionKind, path: &Path) -> Result<(), SpecError> {
        let props = &self.options.get(kind).additional;
        let field = format!("options.{kind}.additional");
        if props.len() > wisemove_verifier::MAX_PROPERTIES {
            return Err(SpecError::TooManyProperties {
                path: path.to_path_buf(),
                field,
                count: props.len(),
                max: wisemove_verifier::MAX_PROPERTIES,
            });
        }
        for (i, p) in props.iter().enumerate() {
            let at = format!("{field}[{i}]");
            if p.name.trim().is_empty() {
                return Err(SpecError::EmptyName {
                    path: path.to_path_buf(),
                    field: format!("{at}.name"),
                });
            }
            if props[..i].iter().any(|q| q.name == p.name) {
                return Err(SpecError::DuplicateProperty {
                    path: path.to_path_buf(),
                    field,
                    name: p.name.clone(),
                });
            }
            if let Some(r) = p.reward.filter(|r| !r.is_finite()) {
                return Err(SpecError::Reward {
                    path: path.to_path_buf(),
                    field: format!("{at}.reward"),
                    value: r,
                });
            }
            if !(p.cost.is_finite() && p.cost >= 0.0) {
                return Err(SpecError::Cost {
                    path: path.to_path_buf(),
                    field: format!("{at}.cost"),
                    value: p.cost,
                });
            }
        }
        Ok(())
    }

    /// Every formula of the spec with its field, option by option (what `wisemove
    /// spec check` prints).
    pub fn formulas(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for kind in OptionKind::ALL {
            let o = self.options.get(kind);
            for (name, f) in [
                ("precondition", &o.precondition),
                ("success", &o.success),
                ("success_at_timeout", &o.success_at_timeout),
                ("success_at_goal", &o.success_at_goal),
            ] {
                out.push((format!("options.{kind}.{name}"), f.clone()));
            }
            for (i, p) in o.additional.iter().enumerate() {
                out.push((
                    format!("options.{kind}.additional[{i}] {}", p.name),
                    p.formula.clone(),
                ));
            }
        }
        out
    }
}

pub(crate) fn compile_formula(
    formula: &str,
    field: &str,
    path: &Path,
) -> Result<Monitor, SpecError> {
    Monitor::compile(formula, ap_registry()).map_err(|source| SpecError::Formula {
        path: path.to_path_buf(),
        field: field.to_string(),
        formula: formula.to_string(),
        source: Box::new(source),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_spec_holds_the_papers_table_1_preconditions_word_for_word() {
        let s = OptionsSpec::standard();
        assert_eq!(s.options.KeepLane.precondition, "true");
        assert_eq!(
            s.options.Stop.precondition,
            "G(not has_stopped_in_stop_region)"
        );
        assert_eq!(
            s.options.Wait.precondition,
            "G((has_stopped_in_stop_region and in_stop_region) U highest_priority)"
        );
        assert_eq!(
            s.options.Follow.precondition,
            "G(veh_ahead U (in_stop_region or close_to_stop_region))"
        );
        assert_eq!(
            s.options.ChangeLane.precondition,
            "G(not (in_intersection or in_stop_region))"
        );
    }

    fn with(edit: impl FnOnce(&mut serde_json::Value)) -> Result<OptionsSpec, SpecError> {
        let mut v: serde_json::Value = serde_json::from_str(STANDARD_SPEC_JSON).unwrap();
        edit(&mut v);
        OptionsSpec::from_value(&v, Path::new("mine.json"))
    }

    #[test]
    fn a_bad_formula_names_the_option_the_field_and_shows_a_caret() {
        let e =
            with(|v| v["options"]["Stop"]["success"] = "F(stopped_now and)".into()).unwrap_err();
        let text = e.render();
        assert!(text.contains("mine.json: options.Stop.success"), "{text}");
        assert!(text.contains('^'), "{text}");
        let e =
            with(|v| v["options"]["Wait"]["additional"][1]["formula"] = "G(not stoped_now)".into())
                .unwrap_err();
        let text = e.render();
        assert!(
            text.contains("options.Wait.additional[1].formula"),
            "{text}"
        );
        assert!(
            text.contains("stopped_now"),
            "the closest AP is suggested: {text}"
        );
    }

    #[test]
    fn state_fields_refuse_temporal_operators() {
        let e = with(|v| v["options"]["KeepLane"]["success_at_timeout"] = "F stopped_now".into())
            .unwrap_err();
        assert!(
            matches!(&e, SpecError::NotAStateFormula { field, .. } if field == "options.KeepLane.success_at_timeout"),
            "{e}"
        );
    }

    #[test]
    fn missing_and_unknown_fields_duplicates_and_rewards_are_refused_by_name() {
        let e = with(|v| {
            v["options"]["Follow"]
                .as_object_mut()
                .unwrap()
                .remove("success");
        })
        .unwrap_err();
        assert!(e.to_string().contains("missing field `success`"), "{e}");
        let e = with(|v| v["options"]["Follow"]["sucess"] = "true".into()).unwrap_err();
        assert!(e.to_string().contains("sucess"), "{e}");
        let e = with(|v| {
            v["options"].as_object_mut().unwrap().remove("ChangeLane");
        })
        .unwrap_err();
        assert!(e.to_string().contains("ChangeLane"), "{e}");
        let e = with(|v| v["options"]["Stop"]["additional"][1]["name"] = "keep_distance".into())
            .unwrap_err();
        assert!(
            matches!(&e, SpecError::DuplicateProperty { name, field, .. } if name == "keep_distance" && field == "options.Stop.additional"),
            "{e}"
        );
        // JSON has no NaN; a huge exponent reads as infinity
        let e = OptionsSpec::from_json(
            &STANDARD_SPEC_JSON.replacen(
                "\"name\": \"keep_moving\",",
                "\"name\": \"keep_moving\", \"reward\": 1e999,",
                1,
            ),
            Path::new("mine.json"),
        );
        assert!(e.is_err());
    }

    #[test]
    fn a_state_condition_is_judged_on_one_state() {
        let spec = OptionsSpec::standard();
        let c = spec
            .compile_option(OptionKind::ChangeLane, Path::new("x"))
            .unwrap();
        let done = wisemove_worlds::Ap::LaneChangeDone.bit();
        let mut v = Valuation(0);
        assert!(!c.success_at_goal.holds(v));
        v.set(done, true);
        assert!(c.success_at_goal.holds(v));
        // judged afresh each time: no memory of the state before
        assert!(!c.success_at_goal.holds(Valuation(0)));
    }
}
