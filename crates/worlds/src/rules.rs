//! The traffic rules: LTL properties over the ego's APs, checked by the verifier on
//! every step. Each is a violation-mode property (it acts when its verdict becomes
//! FALSE) that ends the episode as a *violation* and carries
//! `rules.violation_reward`. They form the group [`TRAFFIC_GROUP`], which
//! `rules.enabled = false` switches off.
//!
//! "Before the intersection" rules are weak untils (`φ U ψ or G φ`): a trace that
//! never reaches the intersection satisfies them.

use wisemove_verifier::{PropertySet, PropertySpec, RuleRow, VerifierError};

use crate::aps::ap_registry;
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

/// The traffic rules as property specifications.
pub fn traffic_rule_specs(scenario: &Scenario) -> Vec<PropertySpec> {
    PropertySpec::violations(
        TRAFFIC_RULES,
        scenario.rules.violation_reward,
        TRAFFIC_GROUP,
        scenario.rules.enabled,
    )
}

/// The compiled property set of the traffic rules for `scenario`.
pub fn traffic_rules(scenario: &Scenario) -> Result<PropertySet, VerifierError> {
    PropertySet::new(ap_registry(), &traffic_rule_specs(scenario))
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
