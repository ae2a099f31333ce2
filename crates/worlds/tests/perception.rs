//! Perception between the truth and every decision: a car behind a building is
//! absent from what the ego perceives and present in the truth, and the traffic
//! rules judge the truth; tracks coast; noise and misses are seeded; perfect
//! perception is the truth.

use wisemove_worlds::aps::Ap;
use wisemove_worlds::perception::{Occluder, PerceptionParams};
use wisemove_worlds::{
    state_in_lane, Action, DriverKind, Lane, OutcomeKind, Placement, Route, Scenario, VehicleState,
    World,
};

const GO: Action = Action {
    acc: 2.0,
    psi_dot: 0.0,
};

/// A building at the corner before the ego's stop line on the crossing road's
/// side: right up to both roads' edges (4 m from each centre line).
fn corner_building() -> Occluder {
    Occluder {
        x_min: -50.0,
        x_max: -4.01,
        y_min: 4.01,
        y_max: 50.0,
    }
}

/// No arrivals, no priority jumps, drivers that stand 20 s at their stop, and a
/// sensor at the ego's rear bumper behind `occluders`.
fn scenario(occluders: Vec<Occluder>) -> Scenario {
    let mut s = Scenario::default();
    s.traffic.arrival_rate = 0.0;
    s.drivers.uncertainty.priority_jump_probability = 0.0;
    s.drivers.aggressive.stop_wait = 20.0;
    s.perception = PerceptionParams {
        sensor_ahead: -s.vehicle.length / 2.0,
        occluders,
        ..PerceptionParams::default()
    };
    s
}

fn ego_at(front_x: f64) -> VehicleState {
    state_in_lane(
        &Scenario::default(),
        Route::Horizontal,
        Lane::Right,
        front_x,
        0.0,
    )
}

/// A car stopped in the crossing road's stop region, its front at `front_s`.
fn crossing_car(front_s: f64) -> Placement {
    Placement {
        state: state_in_lane(
            &Scenario::default(),
            Route::Vertical,
            Lane::Right,
            front_s,
            0.0,
        ),
        route: Route::Vertical,
        driver: DriverKind::Aggressive,
    }
}

/// The ego stopped at the back of its stop region, a crossing car stopped at its
/// line that stopped first (the queue is [car, ego]).
fn stop_scene(occluders: Vec<Occluder>) -> World {
    let mut w =
        World::with_state(scenario(occluders), ego_at(-8.5), &[crossing_car(-7.0)], 0).unwrap();
    w.set_queue_order(&[1, 0]).unwrap();
    w
}

#[test]
fn a_car_behind_a_building_is_absent_from_what_the_ego_perceives_and_judged_in_truth() {
    let mut w = stop_scene(vec![corner_building()]);
    // the truth: the car is there and holds priority
    assert_eq!(w.true_others().len(), 1);
    assert!(!w.true_aps().get(Ap::HighestPriority.bit()));
    assert_eq!(w.true_queue().ids().collect::<Vec<_>>(), vec![1, 0]);
    // what the ego perceives: nobody, so it believes it holds priority
    assert!(!w.detected(0));
    assert!(w.others().is_empty());
    assert!(w.tracks().is_empty());
    assert!(w.ap(Ap::HighestPriority));
    assert_eq!(w.queue().ids().collect::<Vec<_>>(), vec![0]);
    assert_eq!(w.observation().get("veh0_present"), Some(0.0));
    assert_eq!(w.observed().others().len(), 0);

    // the ego goes on what it perceives; the priority rule judges the truth
    let mut ended = None;
    for _ in 0..60 {
        let step = w.step(GO).unwrap();
        if let Some(o) = step.info.outcome {
            ended = Some((o, step.info.aps, step.info.true_aps));
            break;
        }
    }
    let (outcome, aps, true_aps) = ended.expect("the episode ends");
    assert_eq!(outcome.kind(), OutcomeKind::Violation, "{outcome:?}");
    assert!(
        outcome.reason.contains("priority_at_intersection"),
        "{}",
        outcome.reason
    );
    assert!(aps.get(Ap::HighestPriority.bit()) || aps.get(Ap::InIntersection.bit()));
    assert!(!true_aps.get(Ap::HighestPriority.bit()));
}

#[test]
fn without_the_building_the_ego_sees_the_car_and_knows_it_lacks_priority() {
    let w = stop_scene(Vec::new());
    // a perception block with only a rear sensor is perfect: the truth itself
    assert!(w.perceives_perfectly());
    assert_eq!(w.others().len(), 1);
    assert!(!w.ap(Ap::HighestPriority));
    // the same scene with a building far away: perceived, tracked, same decision
    let far = Occluder {
        x_min: 20.0,
        x_max: 30.0,
        y_min: 20.0,
        y_max: 30.0,
    };
    let w = stop_scene(vec![far]);
    assert!(!w.perceives_perfectly());
    assert!(w.detected(0));
    assert_eq!(w.others().len(), 1);
    assert_eq!(w.tracks().len(), 1);
    assert!(!w.ap(Ap::HighestPriority));
    assert_eq!(w.queue().ids().collect::<Vec<_>>(), vec![1, 0]);
    assert_eq!(w.aps(), w.true_aps());
    assert_eq!(w.observation(), &observation_of_truth(&w));
}

/// The observation of `w`'s scene under perfect perception.
fn observation_of_truth(w: &World) -> wisemove_worlds::Observation {
    let mut s = w.scenario().clone();
    s.perception = PerceptionParams::default();
    let mut twin = World::with_state(s, *w.ego(), &[crossing_car(-7.0)], 0).unwrap();
    twin.set_queue_order(&[1, 0]).unwrap();
    *twin.observation()
}

#[test]
fn a_missed_vehicle_is_kept_by_its_track_for_the_memory_then_dropped() {
    let mut s = Scenario::default();
    s.traffic.arrival_rate = 0.0;
    s.perception.miss_probability = 0.5;
    s.perception.memory = 0.5;
    let car = Placement {
        state: state_in_lane(&s, Route::Horizontal, Lane::Left, 0.0, 5.0),
        route: Route::Horizontal,
        driver: DriverKind::Aggressive,
    };
    let mut w = World::with_state(s, ego_at(-40.0), &[car], 11).unwrap();
    let stay = Action {
        acc: 0.0,
        psi_dot: 0.0,
    };
    // steps since the last detection; `None` before the first
    let (mut coasted, mut longest_gap, mut gap) = (0, 0, None::<u32>);
    for _ in 0..200 {
        if w.is_over() || w.true_others().is_empty() {
            break;
        }
        w.step(stay).unwrap();
        if w.true_others().is_empty() {
            // its track leaves with it, when its rear passes the road's end
            assert!(w.others().is_empty(), "a track outlived its vehicle");
            break;
        }
        if w.detected(0) {
            gap = Some(0);
            // a detection is exact here (no noise)
            let (p, t) = (w.others()[0].state, w.true_others()[0].state);
            assert!((p.x - t.x).abs() < 1e-9 && (p.v - t.v).abs() < 1e-9);
        } else if let Some(g) = gap.as_mut() {
            *g += 1;
            let gap = *g;
            longest_gap = longest_gap.max(gap);
            if gap <= 5 {
                // coasting at its last speed: still perceived, near the truth
                assert_eq!(w.others().len(), 1, "gap {gap}");
                coasted += 1;
            } else {
                assert!(w.others().is_empty(), "gap {gap}");
            }
        } else {
            assert!(w.others().is_empty(), "never detected yet");
        }
    }
    assert!(coasted > 10, "coasted {coasted}");
    assert!(longest_gap >= 2);
}

#[test]
fn noise_and_misses_are_seeded_and_leave_the_traffic_alone() {
    let noisy = || {
        let mut s = Scenario::default();
        s.perception.noise.position = 0.5;
        s.perception.noise.speed = 0.5;
        s.perception.miss_probability = 0.2;
        s
    };
    let run = |s: Scenario, seed: u64| {
        let mut w = World::new(s).unwrap();
        w.reset(seed);
        let mut seen = Vec::new();
        for _ in 0..80 {
            if w.is_over() {
                break;
            }
            w.step(Action {
                acc: 0.5,
                psi_dot: 0.0,
            })
            .unwrap();
            seen.push((
                w.true_others().iter().map(|v| v.state).collect::<Vec<_>>(),
                w.others().iter().map(|v| v.state).collect::<Vec<_>>(),
                *w.observation(),
            ));
        }
        seen
    };
    let a = run(noisy(), 5);
    assert_eq!(a, run(noisy(), 5));
    // the truth does not depend on what the ego perceives
    let perfect = run(Scenario::default(), 5);
    assert_eq!(a.len(), perfect.len());
    for (x, y) in a.iter().zip(&perfect) {
        assert_eq!(x.0, y.0);
        assert_eq!(y.0, y.1, "perfect perception is the truth");
    }
    assert!(a.iter().any(|(t, p, _)| t != p), "noise shows");
}
