//! The traffic rules: LTL properties over the ego's APs, checked by the verifier on
//! every step. Each is a violation-mode property (it acts when its verdict becomes
//! FALSE) that ends the episode as a *violation* and carries
//! `rules.violation_reward`. They form the group [`TRAFFIC_GROUP`], which
//! `rules.enabled = false` switches off.
//!
//! "Before the intersection" rules are weak untils (`φ U ψ or G φ`): a trace that
//! never reaches the intersection satisfies them.

use wisemove_verifier::{PropertySet, PropertySpec, RuleRow, VerifierError};

use crate::aps::ap_registry_for;
use crate::kind::WorldKind;
use crate::scenario::Scenario;

/// The group name of the traffic rules in the property set.
pub const TRAFFIC_GROUP: &str = "traffic";

/// The rules as `(name, formula, what it means)`.
pub const TRAFFIC_RULES: &[RuleRow] = &[
    (
        "stop_in_stop_region",
        "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))",
        "once in the stop region, stay in it until stopped there (the paper's rule)",
    ),
    (
        "stop_before_intersection",
        "(not in_intersection U has_stopped_in_stop_region) or G(not in_intersection)",
        "enter the intersection only after stopping in the stop region",
    ),
    (
        "priority_at_intersection",
        "(not in_intersection U highest_priority) or G(not in_intersection)",
        "enter the intersection only after holding the highest priority",
    ),
    (
        "stay_on_road",
        "G(on_route)",
        "keep the whole body on the horizontal road",
    ),
    (
        "drive_forward",
        "G(not wrong_way)",
        "drive in the lane direction",
    ),
    (
        "speed_limit",
        "G(not over_speed_limit)",
        "never exceed the speed limit by more than aps.speed_tolerance",
    ),
];

/// The `two_way_stop` world's rules as `(name, formula, what it means)`: the
/// stop rules of [`TRAFFIC_RULES`], the minor road's first-come-first-served order,
/// and in place of the all-way stop's priority the yield rule (enter only into a
/// safe gap of the major road).
pub const TWO_WAY_STOP_RULES: &[RuleRow] = &[
    TRAFFIC_RULES[0],
    TRAFFIC_RULES[1],
    (
        "minor_road_order",
        "(not in_intersection U highest_priority) or G(not in_intersection)",
        "enter the intersection only at the head of the minor road's queue",
    ),
    (
        "yield_to_major_road",
        "G((not in_intersection and X in_intersection) => gap_is_safe)",
        "enter the intersection only when the major road's gap is safe",
    ),
    TRAFFIC_RULES[3],
    TRAFFIC_RULES[4],
    TRAFFIC_RULES[5],
];

/// The rules of `world` as `(name, formula, what it means)` (its definition's
/// [`crate::kind::WorldDefinition::rules`]).
pub fn rule_rows(world: WorldKind) -> &'static [RuleRow] {
    world.definition().rules
}

/// One traffic rule as a scenario file writes it (`rules.properties`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleProperty {
    /// Its name: the violation's reason in outcomes and traces.
    pub name: String,
    /// The LTL formula over the world's APs.
    pub formula: String,
    /// What it asks for, in words (documentation only).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub meaning: String,
    /// Its weight in the step's cost when it is violated (finite, ≥ 0). Default
    /// 1.0 (written only when not the default).
    #[serde(default = "unit_cost", skip_serializing_if = "is_unit_cost")]
    pub cost: f64,
}

/// The default weight of a property in the step's cost.
pub const UNIT_COST: f64 = 1.0;

fn unit_cost() -> f64 {
    UNIT_COST
}

fn is_unit_cost(cost: &f64) -> bool {
    *cost == UNIT_COST
}

/// The default rules of `world` ([`rule_rows`]) as scenario data.
pub fn default_rule_properties(world: WorldKind) -> Vec<RuleProperty> {
    rule_rows(world)
        .iter()
        .map(|(name, formula, meaning)| RuleProperty {
            name: (*name).into(),
            formula: (*formula).into(),
            meaning: (*meaning).into(),
            cost: UNIT_COST,
        })
        .collect()
}

/// The scenario's traffic rules as property specifications.
pub fn traffic_rule_specs(scenario: &Scenario) -> Vec<PropertySpec> {
    let r = &scenario.rules;
    r.properties
        .iter()
        .map(|p| PropertySpec {
            name: p.name.clone(),
            formula: p.formula.clone(),
            mode: wisemove_verifier::Mode::Violation,
            reward: r.violation_reward,
            terminates: scenario.terminate_on.violation_terminates(),
            group: TRAFFIC_GROUP.to_string(),
            enabled: r.enabled,
        })
        .collect()
}

/// Checks the scenario's rules: each names itself and compiles over its world's
/// APs ([`ap_registry_for`]); the error names the rule's index (a formula error
/// with a caret, an AP of another world as unknown).
pub fn check_rules(scenario: &Scenario) -> Result<(), crate::scenario::ScenarioError> {
    let props = &scenario.rules.properties;
    let err =
        |index: usize, message: String| crate::scenario::ScenarioError::Rule { index, message };
    if props.len() > wisemove_verifier::MAX_PROPERTIES {
        return Err(err(
            props.len() - 1,
            format!("at most {} rules", wisemove_verifier::MAX_PROPERTIES),
        ));
    }
    for (i, p) in props.iter().enumerate() {
        if p.name.trim().is_empty() {
            return Err(err(i, "a rule needs a name".into()));
        }
        if !(p.cost.is_finite() && p.cost >= 0.0) {
            return Err(err(
                i,
                format!(
                    "rule `{}`: cost = {} must be a non-negative finite number",
                    p.name, p.cost
                ),
            ));
        }
        if props[..i].iter().any(|q| q.name == p.name) {
            return Err(err(i, format!("rule name `{}` is used twice", p.name)));
        }
        if let Err(e) =
            wisemove_verifier::Monitor::compile(&p.formula, ap_registry_for(scenario.world))
        {
            let message = match &e {
                VerifierError::Parse(pe) => format!(
                    "rule `{}`: formula does not parse:\n{}",
                    p.name,
                    pe.render(&p.formula)
                ),
                other => format!("rule `{}`: {other}", p.name),
            };
            return Err(err(i, message));
        }
    }
    Ok(())
}

/// The compiled property set of the traffic rules for `scenario`.
pub fn traffic_rules(scenario: &Scenario) -> Result<PropertySet, VerifierError> {
    PropertySet::new(
        ap_registry_for(scenario.world),
        &traffic_rule_specs(scenario),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aps::Ap;
    use wisemove_verifier::{Valuation, Verdict};

    fn bits(aps: &[Ap]) -> Valuation {
        let mut v = Valuation(0);
        for a in aps {
            v.set(a.bit(), true);
        }
        v
    }

    const OK: &[Ap] = &[Ap::OnRoute];

    #[test]
    fn every_rule_compiles() {
        let set = traffic_rules(&Scenario::default()).unwrap();
        assert_eq!(set.len(), TRAFFIC_RULES.len());
    }

    #[test]
    fn leaving_the_stop_region_unstopped_violates_the_papers_rule() {
        let mut set = traffic_rules(&Scenario::default()).unwrap();
        set.reset();
        let r = set.step(bits(OK));
        assert!(!r.terminate);
        let r = set.step(bits(&[Ap::OnRoute, Ap::InStopRegion]));
        assert!(!r.terminate);
        let r = set.step(bits(&[Ap::OnRoute, Ap::InIntersection]));
        assert!(r.terminate);
        assert_eq!(set.verdict(0), Verdict::False);
        assert_eq!(set.name(0), "stop_in_stop_region");
        // entering without stopping and without priority breaks those rules too
        assert_eq!(set.verdict(1), Verdict::False);
        assert_eq!(set.verdict(2), Verdict::False);
        assert_eq!(r.fired & 0b111, 0b111);
    }

    #[test]
    fn a_lawful_crossing_violates_nothing() {
        let mut set = traffic_rules(&Scenario::default()).unwrap();
        set.reset();
        let seq: &[&[Ap]] = &[
            &[Ap::OnRoute],
            &[Ap::OnRoute, Ap::InStopRegion],
            &[
                Ap::OnRoute,
                Ap::InStopRegion,
                Ap::StoppedNow,
                Ap::HasStoppedInStopRegion,
            ],
            &[
                Ap::OnRoute,
                Ap::InStopRegion,
                Ap::HasStoppedInStopRegion,
                Ap::HighestPriority,
            ],
            &[Ap::OnRoute, Ap::InIntersection, Ap::HasStoppedInStopRegion],
            &[Ap::OnRoute, Ap::HasStoppedInStopRegion],
        ];
        for s in seq {
            let r = set.step(bits(s));
            assert!(!r.terminate && r.fired == 0);
        }
        for i in 0..set.len() {
            assert_ne!(set.verdict(i), Verdict::False, "{}", set.name(i));
        }
    }

    #[test]
    fn disabled_rules_never_fire() {
        let scenario = Scenario {
            rules: crate::scenario::RuleParams {
                enabled: false,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut set = traffic_rules(&scenario).unwrap();
        set.reset();
        let r = set.step(bits(&[Ap::WrongWay, Ap::OverSpeedLimit]));
        assert!(!r.terminate && r.fired == 0);
    }
}
