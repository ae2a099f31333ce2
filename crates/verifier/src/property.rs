//! Property sets: named monitors with a mode, a reward and a termination flag,
//! stepped together in one pass.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::ap::{ApRegistry, Valuation};
use crate::error::VerifierError;
use crate::monitor::Monitor;
use crate::verdict::Verdict;

/// When a property acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Act when the verdict becomes `False` (a rule is broken).
    Violation,
    /// Act when the verdict becomes `True` (a goal is reached).
    Satisfaction,
}

impl Mode {
    /// The verdict that makes a property of this mode fire.
    pub fn trigger(self) -> Verdict {
        match self {
            Mode::Violation => Verdict::False,
            Mode::Satisfaction => Verdict::True,
        }
    }
}

fn yes() -> bool {
    true
}

/// One property as users write it (JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropertySpec {
    /// Unique name within its set, used in reports and traces.
    pub name: String,
    /// The LTL formula (grammar in the crate docs).
    pub formula: String,
    /// Whether the property fires on becoming false or on becoming true.
    pub mode: Mode,
    /// Reward added on the step the property fires (finite; usually negative for
    /// violations).
    pub reward: f64,
    /// Whether firing ends the episode (or option).
    pub terminates: bool,
    /// Group name; [`PropertySet::set_group_enabled`] switches a whole group.
    pub group: String,
    /// Whether the property is checked at all. Default true.
    #[serde(default = "yes")]
    pub enabled: bool,
}

/// One row of a table of rules: `(name, formula, what it means)`.
pub type RuleRow = (&'static str, &'static str, &'static str);

impl PropertySpec {
    /// The table `rows` as terminating violation-mode properties of `group`, each
    /// carrying `reward` and switched on or off by `enabled` (the one mapping of the
    /// world's traffic rules and of the options' additional LTL).
    pub fn violations(
        rows: &[RuleRow],
        reward: f64,
        group: &str,
        enabled: bool,
    ) -> Vec<PropertySpec> {
        rows.iter()
            .map(|(name, formula, _)| PropertySpec {
                name: (*name).to_string(),
                formula: (*formula).to_string(),
                mode: Mode::Violation,
                reward,
                terminates: true,
                group: group.to_string(),
                enabled,
            })
            .collect()
    }
}

/// The most properties in one set (one bit each in [`SetStep::fired`]).
pub const MAX_PROPERTIES: usize = 64;

/// What a set's step produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SetStep {
    /// Sum of the rewards of the properties that fired at this step.
    pub reward: f64,
    /// Whether a property that fired at this step terminates.
    pub terminate: bool,
    /// Bit i: property i fired at this step.
    pub fired: u64,
}

/// A set of properties over one AP registry. `Clone` is cheap (monitors share
/// their automata).
///
/// A property fires at the step its verdict first becomes its mode's trigger;
/// LTL3 verdicts are final, so it fires at most once until [`PropertySet::reset`].
/// Disabled properties are not stepped and never fire; re-enabling one mid-trace
/// resumes its monitor where it stopped, so switch groups between episodes.
#[derive(Clone)]
pub struct PropertySet {
    specs: Arc<[PropertySpec]>,
    monitors: Vec<Monitor>,
    triggers: Arc<[Verdict]>,
    enabled: u64,
}

impl PropertySet {
    /// Compiles every property; an error names the property.
    pub fn new(reg: &ApRegistry, specs: &[PropertySpec]) -> Result<PropertySet, VerifierError> {
        if specs.len() > MAX_PROPERTIES {
            return Err(VerifierError::TooManyProperties {
                count: specs.len(),
                max: MAX_PROPERTIES,
            });
        }
        let mut monitors = Vec::with_capacity(specs.len());
        let mut enabled = 0u64;
        for (i, spec) in specs.iter().enumerate() {
            if specs[..i].iter().any(|s| s.name == spec.name) {
                return Err(VerifierError::DuplicateProperty {
                    name: spec.name.clone(),
                });
            }
            let wrap = |e: VerifierError| VerifierError::Property {
                name: spec.name.clone(),
                formula: spec.formula.clone(),
                source: Box::new(e),
            };
            if !spec.reward.is_finite() {
                return Err(wrap(VerifierError::InvalidValue(format!(
                    "reward {} is not finite",
                    spec.reward
                ))));
            }
            monitors.push(Monitor::compile(&spec.formula, reg).map_err(wrap)?);
            if spec.enabled {
                enabled |= 1 << i;
            }
        }
        Ok(PropertySet {
            triggers: specs.iter().map(|s| s.mode.trigger()).collect(),
            specs: specs.into(),
            monitors,
            enabled,
        })
    }

    /// Back to the start of a trace (every monitor).
    pub fn reset(&mut self) {
        self.monitors.iter_mut().for_each(Monitor::reset);
    }

    /// Feeds one state to every enabled monitor; reports what fired.
    #[inline]
    pub fn step(&mut self, v: Valuation) -> SetStep {
        let mut out = SetStep::default();
        for (i, m) in self.monitors.iter_mut().enumerate() {
            if self.enabled & (1 << i) == 0 {
                continue;
            }
            let before = m.verdict();
            let after = m.step(v);
            if after != before && after == self.triggers[i] {
                out.fired |= 1 << i;
                out.reward += self.specs[i].reward;
                out.terminate |= self.specs[i].terminates;
            }
        }
        out
    }

    /// Enables or disables every property of `group`; an unknown group is an error.
    pub fn set_group_enabled(&mut self, group: &str, enabled: bool) -> Result<(), VerifierError> {
        let mut found = false;
        for (i, s) in self.specs.iter().enumerate() {
            if s.group == group {
                found = true;
                if enabled {
                    self.enabled |= 1 << i;
                } else {
                    self.enabled &= !(1 << i);
                }
            }
        }
        if found {
            Ok(())
        } else {
            let mut groups: Vec<&str> = self.specs.iter().map(|s| s.group.as_str()).collect();
            groups.sort_unstable();
            groups.dedup();
            Err(VerifierError::UnknownGroup {
                group: group.to_string(),
                known: groups.join(", "),
            })
        }
    }

    /// Number of properties.
    pub fn len(&self) -> usize {
        self.specs.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// Name of property `i`.
    pub fn name(&self, i: usize) -> &str {
        &self.specs[i].name
    }

    /// Current LTL3 verdict of property `i`.
    pub fn verdict(&self, i: usize) -> Verdict {
        self.monitors[i].verdict()
    }

    /// The spec of property `i`.
    pub fn spec(&self, i: usize) -> &PropertySpec {
        &self.specs[i]
    }

    /// The monitor of property `i` (e.g. for its LTLf verdict at the end of a trace).
    pub fn monitor(&self, i: usize) -> &Monitor {
        &self.monitors[i]
    }

    /// Whether property `i` is enabled.
    pub fn is_enabled(&self, i: usize) -> bool {
        i < MAX_PROPERTIES && self.enabled & (1 << i) != 0
    }
}
