//! No peeking, by test: under a rebuilding prediction model (`believed`,
//! `constant_velocity`) MCTS and the shield decide from what the ego observes
//! alone, so two worlds that look the same to the ego — the same object list, the
//! same ego — but differ in every hidden driver trait, in the drivers' kind and in
//! the traffic's scenario get the same decisions; the `oracle`, which simulates the
//! true world, tells them apart (so the test can fail: a planner that read the
//! truth would). The same holds for a car hidden behind a building: the ego
//! cannot see it, so no rebuilding planner may decide otherwise for it.

mod common;
use std::sync::Arc;

use wisemove_options::OptionKind;
use wisemove_options::{
    Decide, Hierarchy, HierarchyConfig, MctsParams, OptionShieldParams, PlannerConfig, Planning,
    ShieldConfig,
};
use wisemove_planning::{OptionShield, Planner, ShieldCheck};
use wisemove_worlds::{
    believed_world, prediction_scenario, Action, DriverKind, PredictionModel, Scenario, World,
};

/// A world that the ego cannot tell from `real`: `real`'s observed state, with the
/// drivers passive (each with a passive driver's drawn desired speed), every driver
/// impatient, quick to react, and dense arrivals, each hidden trait drawn anew.
fn hidden_twin(real: &World, seed: u64) -> World {
    let mut other = Scenario::default();
    other.traffic.driver = DriverKind::Passive;
    other.traffic.arrival_rate = 0.5;
    let u = &mut other.drivers.uncertainty;
    u.priority_jump_probability = 1.0;
    u.reaction_delay_min = 0.1;
    u.reaction_delay_max = 0.2;
    u.stop_duration_max = 2.0;
    // no driver of the twin is taken to cruise: each gets the passive driver's drawn
    // desired speed, not the one it is seen to drive at
    u.acceleration_noise = 0.0;
    let truth = prediction_scenario(real.scenario(), &other, PredictionModel::Believed);
    believed_world(real.observed(), &Arc::new(truth), seed ^ 0x7157, &[])
}

fn planning(model: PredictionModel) -> Planning {
    Planning {
        planner: PlannerConfig::Mcts(MctsParams {
            iterations: 30,
            model,
            ..MctsParams::default()
        }),
        shield: ShieldConfig::Option(OptionShieldParams {
            model,
            ..OptionShieldParams::default()
        }),
    }
}

/// MCTS's decision, the action check's verdict and the shield's option check.
type Decisions = (
    (OptionKind, Option<wisemove_worlds::trace::Decision>),
    (Action, bool),
    ShieldCheck,
);

/// What fresh planners of `model` seeded with `seed` make of `world`: MCTS's
/// decision, the action check of full throttle under the first available option,
/// and the shield's option check.
fn decisions(h: &Hierarchy, world: &World, model: PredictionModel, seed: u64) -> Decisions {
    let p = planning(model);
    let available = h.available(world);
    let kind = available.iter().next().unwrap();
    let act = Action {
        acc: 2.0,
        psi_dot: 0.0,
    };
    let mut planner = Planner::new(&p, h.options()).unwrap();
    planner.start_episode(seed);
    let decided = planner.decide(h, world, available).unwrap();
    let guarded = planner.guard_action(h, world, kind, act).unwrap();
    let ShieldConfig::Option(params) = &p.shield else {
        unreachable!()
    };
    let mut shield = OptionShield::new(params.clone(), h.options()).unwrap();
    shield.seed(seed);
    (decided, guarded, shield.check(h, world, available).unwrap())
}

#[test]
fn planners_decide_alike_on_worlds_the_ego_cannot_tell_apart_unless_they_peek() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let (mut compared, mut oracle_differs) = (0, 0);
    for seed in 0..12 {
        let Some((real, _, _)) = common::twins_at_the_stop(&h, seed) else {
            continue;
        };
        let twin = hidden_twin(&real, seed);
        // the same to the ego, different in truth
        assert_eq!(real.observation(), twin.observation(), "seed {seed}");
        assert_eq!(real.aps(), twin.aps(), "seed {seed}");
        assert_ne!(real.scenario(), twin.scenario());
        assert!(real
            .others()
            .iter()
            .zip(twin.others())
            .all(|(a, b)| a.driver != b.driver));
        let available = h.available(&real);
        assert_eq!(available, h.available(&twin));
        for model in PredictionModel::ALL {
            let a = decisions(&h, &real, model, seed);
            let b = decisions(&h, &twin, model, seed);
            if model.rebuilds() {
                assert_eq!(a, b, "{model}, seed {seed}");
                assert_eq!(a.0 .1.as_ref().and_then(|d| d.model), Some(model));
            } else if a != b {
                oracle_differs += 1;
            }
        }
        compared += 1;
    }
    assert!(compared >= 6, "only {compared} episodes reached the stop");
    // the oracle simulates the truth, and the truths differ: it must notice
    assert!(
        oracle_differs >= 3,
        "the oracle told only {oracle_differs} twins apart"
    );
}

/// The ego stopped at the back of its stop region behind a corner building, its
/// sensor at its rear bumper, and, when `hidden_car`, a car stopped at the
/// crossing road's line behind the building that stopped first (the queue is
/// [car, ego]).
fn occluded_stop(hidden_car: bool, seed: u64) -> World {
    use wisemove_worlds::perception::{Occluder, PerceptionParams};
    use wisemove_worlds::{state_in_lane, Lane, Placement, Route};
    let mut s = Scenario::default();
    s.traffic.arrival_rate = 0.0;
    s.drivers.uncertainty.priority_jump_probability = 0.0;
    s.perception = PerceptionParams {
        sensor_ahead: -s.vehicle.length / 2.0,
        range: Some(60.0),
        occluders: vec![Occluder {
            x_min: -50.0,
            x_max: -4.01,
            y_min: 4.01,
            y_max: 50.0,
        }],
        ..PerceptionParams::default()
    };
    let ego = state_in_lane(&s, Route::Horizontal, Lane::Right, -8.5, 0.0);
    let car = Placement {
        state: state_in_lane(&s, Route::Vertical, Lane::Right, -7.0, 0.0),
        route: Route::Vertical,
        driver: DriverKind::Aggressive,
    };
    let others: &[Placement] = if hidden_car { &[car] } else { &[] };
    let mut w = World::with_state(s, ego, others, seed).unwrap();
    if hidden_car {
        w.set_queue_order(&[1, 0]).unwrap();
    }
    w
}

#[test]
fn a_car_the_ego_cannot_see_changes_no_decision_unless_the_planner_peeks() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut oracle_differs = 0;
    for seed in 0..4 {
        let (with, without) = (occluded_stop(true, seed), occluded_stop(false, seed));
        // the same to the ego, different in truth
        assert_eq!(with.observation(), without.observation());
        assert_eq!(with.aps(), without.aps());
        assert_ne!(with.true_aps(), without.true_aps());
        let available = h.available(&with);
        assert_eq!(available, h.available(&without));
        for model in PredictionModel::ALL {
            let a = decisions(&h, &with, model, seed);
            let b = decisions(&h, &without, model, seed);
            if model.rebuilds() {
                assert_eq!(a, b, "{model}, seed {seed}");
            } else if a != b {
                oracle_differs += 1;
            }
        }
    }
    assert!(
        oracle_differs >= 2,
        "the oracle told only {oracle_differs} of 4 scenes apart"
    );
}
