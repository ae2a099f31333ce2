//! The failure classes of an option evaluation: a policy that stands still is
//! counted as having waited, one that drives off the road as having left it, and
//! the classes add up to the failed episodes.

use wisemove_experiments::evaluate::{
    evaluate_option_records, EvalPlan, FailureClass, OptionEvaluation, OptionOutcome,
};
use wisemove_options::{LowLevelPolicy, OptionKind, OptionLibrary, OptionParams};
use wisemove_rl::NoProgress;
use wisemove_worlds::{Action, Scenario, World};

/// Brakes as hard as it can and never steers.
struct StandStill;

impl LowLevelPolicy for StandStill {
    fn act(&self, _: &World, _: &[f32]) -> Action {
        Action {
            acc: -2.0,
            psi_dot: 0.0,
        }
    }
}

/// Drives at full throttle, steering left as hard as it can.
struct SwerveLeft;

impl LowLevelPolicy for SwerveLeft {
    fn act(&self, _: &World, _: &[f32]) -> Action {
        Action {
            acc: 2.0,
            psi_dot: 1.0,
        }
    }
}

fn evaluate(kind: OptionKind, policy: &dyn LowLevelPolicy) -> OptionEvaluation {
    let library = OptionLibrary::new(OptionParams::default(), true).unwrap();
    evaluate_option_records(
        kind,
        policy,
        &Scenario::default(),
        &library,
        &EvalPlan::new(100, 0, 2),
        &NoProgress,
    )
    .unwrap()
}

fn count(e: &OptionEvaluation, class: FailureClass) -> u64 {
    e.report.failures[&class]
}

#[test]
fn the_classes_count_every_failed_episode_once() {
    for (kind, policy) in [
        (OptionKind::Stop, &StandStill as &dyn LowLevelPolicy),
        (OptionKind::KeepLane, &SwerveLeft),
        (OptionKind::Wait, &StandStill),
    ] {
        let e = evaluate(kind, policy);
        let failed = e
            .episodes
            .iter()
            .filter(|r| r.outcome != OptionOutcome::Success)
            .count() as u64;
        assert_eq!(e.report.failures.values().sum::<u64>(), failed, "{kind}");
        assert_eq!(e.report.failures.len(), FailureClass::ALL.len());
        for r in &e.episodes {
            assert_eq!(
                r.failure.is_some(),
                r.outcome != OptionOutcome::Success,
                "{kind}: {r:?}"
            );
        }
    }
}

#[test]
fn standing_still_until_the_timeout_is_waiting() {
    // Wait's job is to drive through once it may; a policy that never moves
    // times out standing still
    let e = evaluate(OptionKind::Wait, &StandStill);
    let waited = count(&e, FailureClass::Waited);
    assert!(waited >= 50, "{:?}", e.report.failures);
    assert_eq!(count(&e, FailureClass::TimedOutMoving), 0);
    for r in e
        .episodes
        .iter()
        .filter(|r| r.failure == Some(FailureClass::Waited))
    {
        assert!(r.stopped_steps > 0, "{r:?}");
    }
}

#[test]
fn swerving_off_the_road_is_leaving_it() {
    let e = evaluate(OptionKind::KeepLane, &SwerveLeft);
    let left = count(&e, FailureClass::LeftRoad);
    assert!(left > 0, "{:?}", e.report.failures);
    assert_eq!(
        count(&e, FailureClass::Waited),
        0,
        "{:?}",
        e.report.failures
    );
}

#[test]
fn a_timeout_is_waiting_only_when_the_ego_stood_still_for_most_of_it() {
    use wisemove_options::Termination;
    let t = Some(&Termination::Timeout);
    assert_eq!(FailureClass::of(t, 60, 100, true), FailureClass::Waited);
    assert_eq!(FailureClass::of(t, 50, 100, true), FailureClass::Waited);
    assert_eq!(
        FailureClass::of(t, 49, 100, true),
        FailureClass::TimedOutMoving
    );
    let rule = Termination::RuleViolated { rule: Some(0) };
    assert_eq!(
        FailureClass::of(Some(&rule), 0, 10, false),
        FailureClass::LeftRoad
    );
    assert_eq!(
        FailureClass::of(Some(&rule), 0, 10, true),
        FailureClass::BrokeRule
    );
    assert_eq!(
        FailureClass::of(Some(&Termination::Collision), 90, 100, true),
        FailureClass::Collided
    );
}
