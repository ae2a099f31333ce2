//! World-level behaviour: priority, APs on hand-placed states, outcomes, determinism,
//! clones, and the aggressive drivers' safety over thousands of seeded episodes.

use wisemove_worlds::aps::Ap;
use wisemove_worlds::drivers::programmed_ego_action;
use wisemove_worlds::episode::{record_episode, EgoDriverKind};
use wisemove_worlds::observation::{EGO_FEATURES, SLOT_FEATURES};
use wisemove_worlds::{
    state_in_lane, Action, ActionError, Cause, CollisionPlace, DriverKind, Lane, OutcomeKind,
    Placement, PlacementError, Route, Scenario, VehicleState, World, MAX_OTHERS, OBSERVATION_LEN,
};

const BRAKE: Action = Action {
    acc: -2.0,
    psi_dot: 0.0,
};

/// The default scenario without arrivals and without priority jumps, so that
/// hand-placed starts keep exactly their vehicles and the queue order holds.
fn calm() -> Scenario {
    let mut s = Scenario::default();
    s.traffic.arrival_rate = 0.0;
    s.drivers.uncertainty.priority_jump_probability = 0.0;
    s
}

fn ego_at(lane: Lane, front_x: f64, v: f64) -> VehicleState {
    state_in_lane(&Scenario::default(), Route::Horizontal, lane, front_x, v)
}

fn other(route: Route, lane: Lane, front_s: f64, v: f64) -> Placement {
    Placement {
        state: state_in_lane(&Scenario::default(), route, lane, front_s, v),
        route,
        driver: DriverKind::Aggressive,
    }
}

fn world(ego: VehicleState, others: &[Placement]) -> World {
    World::with_state(calm(), ego, others, 0).unwrap()
}

/// The ego parked at the road's start, out of everybody's way.
fn parked_ego() -> VehicleState {
    ego_at(Lane::Right, -46.0, 0.0)
}

/// Steps with the ego braking until the episode ends or `steps` pass; calls `each`
/// after every step.
fn run_braking(w: &mut World, steps: u32, mut each: impl FnMut(&World)) {
    for _ in 0..steps {
        if w.is_over() {
            break;
        }
        w.step(BRAKE).unwrap();
        each(w);
    }
}

/// Ids in the order they first joined the queue, and in the order they first entered
/// the intersection; asserts that no two others are ever in the intersection at once.
fn stop_and_entry_order(w: &mut World, steps: u32) -> (Vec<u32>, Vec<u32>) {
    let (mut stops, mut entries) = (Vec::new(), Vec::new());
    run_braking(w, steps, |w| {
        for id in w.queue().ids() {
            if !stops.contains(&id) {
                stops.push(id);
            }
        }
        let inside: Vec<u32> = w
            .others()
            .iter()
            .zip(w.other_facts())
            .filter(|(_, f)| f.in_intersection)
            .map(|(v, _)| v.id)
            .collect();
        assert!(
            inside.len() <= 1,
            "two vehicles in the intersection: {inside:?}"
        );
        for id in inside {
            if !entries.contains(&id) {
                entries.push(id);
            }
        }
    });
    (stops, entries)
}

#[test]
fn four_cars_cross_in_the_order_they_stopped() {
    let mut w = world(
        parked_ego(),
        &[
            other(Route::Vertical, Lane::Left, -12.0, 0.0),
            other(Route::Horizontal, Lane::Left, -16.0, 0.0),
            other(Route::Vertical, Lane::Right, -21.0, 0.0),
            other(Route::Horizontal, Lane::Right, -27.0, 0.0),
        ],
    );
    let (stops, entries) = stop_and_entry_order(&mut w, 600);
    assert_eq!(stops, vec![1, 2, 3, 4]);
    assert_eq!(entries, vec![1, 2, 3, 4]);
    assert!(w.others().is_empty(), "all four crossed and left");
}

#[test]
fn a_later_arrival_waits_even_when_it_is_nearer_the_line() {
    // vehicle 1 is already stopped at its line; vehicle 2 arrives fast but later
    let mut w = world(
        parked_ego(),
        &[
            other(Route::Horizontal, Lane::Left, -4.5, 0.0),
            other(Route::Vertical, Lane::Right, -30.0, 9.0),
        ],
    );
    let (stops, entries) = stop_and_entry_order(&mut w, 600);
    assert_eq!(stops, vec![1, 2]);
    assert_eq!(entries, vec![1, 2]);
}

#[test]
fn simultaneous_stops_are_ordered_by_id() {
    for (first, second) in [
        (Route::Vertical, Route::Horizontal),
        (Route::Horizontal, Route::Vertical),
    ] {
        let mut w = world(
            parked_ego(),
            &[
                other(first, Lane::Left, -12.0, 0.0),
                other(second, Lane::Left, -12.0, 0.0),
            ],
        );
        let (_, entries) = stop_and_entry_order(&mut w, 600);
        assert_eq!(entries, vec![1, 2], "{first:?} placed first must go first");
        assert_eq!(w.step_count(), 600);
    }
}

fn aps_of(ego: VehicleState, others: &[Placement]) -> World {
    world(ego, others)
}

#[test]
fn stop_region_aps_on_hand_placed_states() {
    let w = aps_of(ego_at(Lane::Right, -6.0, 0.0), &[]);
    assert!(w.ap(Ap::InStopRegion) && w.ap(Ap::StoppedNow));
    assert!(w.ap(Ap::HasEnteredStopRegion) && w.ap(Ap::HasStoppedInStopRegion));
    assert!(
        w.ap(Ap::HighestPriority),
        "alone and stopped at the stop: head of the queue"
    );
    assert!(!w.ap(Ap::CloseToStopRegion) && !w.ap(Ap::InIntersection));

    let w = aps_of(ego_at(Lane::Right, -6.0, 1.0), &[]);
    assert!(w.ap(Ap::InStopRegion) && !w.ap(Ap::StoppedNow) && !w.ap(Ap::HasStoppedInStopRegion));
    assert!(!w.ap(Ap::HighestPriority));

    // just before the stop region (9 m before the centre), stopped: within the margin
    let w = aps_of(ego_at(Lane::Right, -9.5, 0.0), &[]);
    assert!(!w.ap(Ap::InStopRegion) && w.ap(Ap::CloseToStopRegion));
    // 11 m before it: close only when fast (braking distance 8²/3 ≈ 21 m)
    assert!(!aps_of(ego_at(Lane::Right, -20.0, 0.0), &[]).ap(Ap::CloseToStopRegion));
    assert!(aps_of(ego_at(Lane::Right, -20.0, 8.0), &[]).ap(Ap::CloseToStopRegion));
    assert!(!aps_of(ego_at(Lane::Right, -20.0, 8.0), &[]).ap(Ap::HasEnteredStopRegion));
}

#[test]
fn intersection_aps_on_hand_placed_states() {
    let w = aps_of(ego_at(Lane::Left, -3.9, 0.0), &[]);
    assert!(
        w.ap(Ap::InIntersection) && w.ap(Ap::HasEnteredIntersection) && !w.ap(Ap::InStopRegion)
    );
    let w = aps_of(ego_at(Lane::Left, -4.1, 0.0), &[]);
    assert!(!w.ap(Ap::InIntersection) && w.ap(Ap::InStopRegion));

    // another vehicle crossing: the intersection is not clear
    let w = aps_of(
        parked_ego(),
        &[other(Route::Vertical, Lane::Right, 1.0, 5.0)],
    );
    assert!(!w.ap(Ap::IntersectionIsClear));
    let w = aps_of(
        parked_ego(),
        &[other(Route::Vertical, Lane::Right, -4.5, 0.0)],
    );
    assert!(w.ap(Ap::IntersectionIsClear));
}

#[test]
fn an_ego_placed_past_the_entry_line_came_through_the_stop() {
    // beyond the intersection: it entered the stop region, stopped and crossed
    let w = aps_of(ego_at(Lane::Left, 20.0, 8.0), &[]);
    assert!(!w.ap(Ap::InStopRegion) && !w.ap(Ap::InIntersection));
    assert!(w.ap(Ap::HasEnteredStopRegion) && w.ap(Ap::HasStoppedInStopRegion));
    assert!(w.ap(Ap::HasEnteredIntersection));
    // its front just over the entry line, moving: the same
    let w = aps_of(ego_at(Lane::Right, -3.9, 3.0), &[]);
    assert!(w.ap(Ap::HasStoppedInStopRegion) && w.ap(Ap::HasEnteredIntersection));
    // in the stop region, moving: nothing latched yet but the region's entry
    let w = aps_of(ego_at(Lane::Right, -4.1, 3.0), &[]);
    assert!(w.ap(Ap::HasEnteredStopRegion) && !w.ap(Ap::HasStoppedInStopRegion));
    assert!(!w.ap(Ap::HasEnteredIntersection));
    // and the traffic rules hold on driving on from there
    let mut w = world(ego_at(Lane::Left, 20.0, 8.0), &[]);
    for _ in 0..20 {
        w.step(Action {
            acc: 0.0,
            psi_dot: 0.0,
        })
        .unwrap();
    }
    assert_eq!(w.outcome(), None, "{:?}", w.outcome());
}

#[test]
fn priority_ap_follows_the_queue() {
    // the other stopped first; the ego stops a few steps later behind it in the queue
    let mut w = world(
        ego_at(Lane::Right, -6.0, 0.6),
        &[other(Route::Vertical, Lane::Left, -4.5, 0.0)],
    );
    assert_eq!(w.queue().head(), Some(1));
    let mut saw_stop = false;
    for _ in 0..10 {
        w.step(BRAKE).unwrap();
        if w.ap(Ap::StoppedNow) {
            saw_stop = true;
            assert!(w.ap(Ap::HasStoppedInStopRegion));
            if w.queue().head() == Some(1) {
                assert!(!w.ap(Ap::HighestPriority));
            }
        }
    }
    assert!(saw_stop);
    // once the other has gone through, the ego holds priority
    for _ in 0..100 {
        w.step(BRAKE).unwrap();
    }
    assert!(w.ap(Ap::HighestPriority) && w.ap(Ap::IntersectionIsClear));
}

#[test]
fn the_way_is_not_clear_while_a_crossing_vehicle_moves_off_its_line() {
    // the other stopped at its line first and takes its turn while the ego waits
    let mut w = world(
        ego_at(Lane::Right, -6.0, 0.6),
        &[other(Route::Vertical, Lane::Left, -4.5, 0.0)],
    );
    let (mut moving_off, mut in_it) = (0, 0);
    for _ in 0..120 {
        w.step(BRAKE).unwrap();
        assert!(!w.ap(Ap::WayIsClear) || w.ap(Ap::IntersectionIsClear));
        if w.ap(Ap::IntersectionIsClear) && !w.ap(Ap::WayIsClear) {
            // still short of the intersection, but moving
            let stopped = w.scenario().aps.stopped_speed;
            assert!(w.others().iter().any(|o| o.state.v > stopped));
            moving_off += 1;
        }
        if !w.ap(Ap::IntersectionIsClear) {
            in_it += 1;
        }
    }
    assert!(moving_off > 0 && in_it > 0, "{moving_off} {in_it}");
    // once it has gone through, the way is clear again
    assert!(w.ap(Ap::WayIsClear) && w.ap(Ap::HighestPriority));
}

#[test]
fn vehicle_ahead_aps_on_hand_placed_states() {
    // 10 m gap ahead in the ego's lane, moving
    let w = aps_of(
        ego_at(Lane::Right, -40.0, 5.0),
        &[other(Route::Horizontal, Lane::Right, -27.5, 3.0)],
    );
    assert!(w.ap(Ap::VehAhead) && !w.ap(Ap::VehAheadStoppedNow) && !w.ap(Ap::VehAheadTooClose));
    let (_, leader) = w.ego_leader().unwrap();
    assert!((leader.gap - 10.0).abs() < 1e-9);
    // stopped, 1.5 m ahead: too close at 5 m/s (1 + 0.3 × 5 = 2.5 m) but not when stopped
    let w = aps_of(
        ego_at(Lane::Right, -40.0, 5.0),
        &[other(Route::Horizontal, Lane::Right, -36.0, 0.0)],
    );
    assert!(w.ap(Ap::VehAhead) && w.ap(Ap::VehAheadStoppedNow) && w.ap(Ap::VehAheadTooClose));
    let w = aps_of(
        ego_at(Lane::Right, -40.0, 0.0),
        &[other(Route::Horizontal, Lane::Right, -36.0, 0.0)],
    );
    assert!(!w.ap(Ap::VehAheadTooClose));
    // other lane, or beyond the 30 m horizon, or behind: no vehicle ahead
    let w = aps_of(
        ego_at(Lane::Right, -40.0, 5.0),
        &[other(Route::Horizontal, Lane::Left, -30.0, 3.0)],
    );
    assert!(!w.ap(Ap::VehAhead));
    let w = aps_of(
        ego_at(Lane::Right, -40.0, 5.0),
        &[other(Route::Horizontal, Lane::Right, -5.0, 3.0)],
    );
    assert!(!w.ap(Ap::VehAhead) && w.ego_leader().is_some());
    let w = aps_of(
        ego_at(Lane::Right, -30.0, 5.0),
        &[other(Route::Horizontal, Lane::Right, -40.0, 3.0)],
    );
    assert!(!w.ap(Ap::VehAhead) && w.ego_leader().is_none());
}

#[test]
fn lane_heading_speed_and_goal_aps_on_hand_placed_states() {
    let w = aps_of(ego_at(Lane::Left, -30.0, 5.0), &[]);
    assert!(w.ap(Ap::InLeftLane) && !w.ap(Ap::InRightLane) && w.ap(Ap::OnRoute));
    assert!(w.ap(Ap::TargetLane) && w.ap(Ap::LaneChangeDone) && w.ap(Ap::ParallelToLane));
    assert!(!w.ap(Ap::OverSpeedLimit) && !w.ap(Ap::WrongWay) && !w.ap(Ap::GoalReached));

    let mut w = aps_of(ego_at(Lane::Right, -30.0, 5.0), &[]);
    assert!(w.ap(Ap::InRightLane) && w.ap(Ap::TargetLane));
    w.set_target_lane(Lane::Left);
    assert!(!w.ap(Ap::TargetLane) && !w.ap(Ap::LaneChangeDone));

    // in the target lane but 0.5 m off its centre, or turned by 0.1 rad: not done
    let mut s = ego_at(Lane::Left, -30.0, 5.0);
    s.y += 0.5;
    assert!(aps_of(s, &[]).ap(Ap::TargetLane) && !aps_of(s, &[]).ap(Ap::LaneChangeDone));
    let mut s = ego_at(Lane::Left, -30.0, 5.0);
    s.theta = 0.1;
    assert!(!aps_of(s, &[]).ap(Ap::ParallelToLane) && !aps_of(s, &[]).ap(Ap::LaneChangeDone));
    s.theta = 0.03;
    assert!(aps_of(s, &[]).ap(Ap::ParallelToLane));

    // a corner over the road's edge: off route
    let mut s = ego_at(Lane::Left, -30.0, 5.0);
    s.y = 3.3;
    assert!(!aps_of(s, &[]).ap(Ap::OnRoute));
    s.y = 3.1;
    assert!(aps_of(s, &[]).ap(Ap::OnRoute));

    assert!(aps_of(ego_at(Lane::Left, -30.0, 11.5), &[]).ap(Ap::OverSpeedLimit));
    assert!(!aps_of(ego_at(Lane::Left, -30.0, 11.3), &[]).ap(Ap::OverSpeedLimit));

    let mut s = ego_at(Lane::Left, -30.0, 1.0);
    s.theta = 3.0;
    assert!(aps_of(s, &[]).ap(Ap::WrongWay));

    let w = aps_of(ego_at(Lane::Left, 51.3, 5.0), &[]);
    assert!(w.ap(Ap::GoalReached));
    assert_eq!(w.outcome().map(|o| o.kind()), Some(OutcomeKind::Success));
}

#[test]
fn rear_ending_a_stopped_car_is_a_collision_with_it() {
    let mut w = world(
        ego_at(Lane::Right, -20.0, 8.0),
        &[other(Route::Horizontal, Lane::Right, -15.0, 0.0)],
    );
    let full = Action {
        acc: 2.0,
        psi_dot: 0.0,
    };
    let mut last = None;
    for _ in 0..20 {
        let s = w.step(full).unwrap();
        if s.terminated {
            last = Some(s);
            break;
        }
    }
    let s = last.expect("the episode ends");
    let o = s.info.outcome.unwrap();
    assert_eq!(o.kind(), OutcomeKind::Collision);
    assert!(o.reason.contains("vehicle 1"), "{}", o.reason);
    assert_eq!(
        o.cause,
        Cause::Collision {
            vehicle: 1,
            place: CollisionPlace::Leader
        }
    );
    assert_eq!(s.reward, Scenario::default().rewards.collision);
    // the same drive in the other lane passes it
    let mut w = world(
        ego_at(Lane::Right, -20.0, 8.0),
        &[other(Route::Horizontal, Lane::Left, -15.0, 0.0)],
    );
    for _ in 0..20 {
        if w.is_over() {
            break;
        }
        w.step(full).unwrap();
    }
    assert!(w
        .outcome()
        .is_none_or(|o| o.kind() != OutcomeKind::Collision));
    assert!(w.ego().x > -15.0, "it drove past the parked car");
}

#[test]
fn a_collision_past_the_intersection_is_placed_after_it() {
    let mut w = world(
        ego_at(Lane::Right, 18.0, 8.0),
        &[other(Route::Horizontal, Lane::Right, 28.0, 0.0)],
    );
    let (kind, _) = drive_until_over(
        &mut w,
        Action {
            acc: 2.0,
            psi_dot: 0.0,
        },
    );
    assert_eq!(kind, OutcomeKind::Collision);
    assert_eq!(
        w.outcome().unwrap().cause,
        Cause::Collision {
            vehicle: 1,
            place: CollisionPlace::AfterIntersection
        }
    );
}

fn drive_until_over(w: &mut World, action: Action) -> (OutcomeKind, String) {
    for _ in 0..1000 {
        if w.is_over() {
            break;
        }
        w.step(action).unwrap();
    }
    let o = w.outcome().unwrap();
    (o.kind(), o.reason.clone())
}

#[test]
fn running_the_stop_is_a_violation_of_the_papers_rule() {
    let mut w = world(ego_at(Lane::Right, -12.0, 8.0), &[]);
    let (kind, reason) = drive_until_over(
        &mut w,
        Action {
            acc: 1.0,
            psi_dot: 0.0,
        },
    );
    assert_eq!(kind, OutcomeKind::Violation);
    assert!(reason.contains("stop_in_stop_region"), "{reason}");
    let Some(Cause::Rule { rule }) = w.outcome().map(|o| o.cause) else {
        panic!("a rule's violation: {:?}", w.outcome());
    };
    assert_eq!(w.rules().name(rule), "stop_in_stop_region");
    let verdicts: Vec<_> = w.verdicts().collect();
    assert!(verdicts
        .iter()
        .any(|(n, v)| *n == "stop_before_intersection" && v.as_str() == "false"));
}

#[test]
fn leaving_the_road_and_speeding_are_violations() {
    let mut s = ego_at(Lane::Left, -30.0, 6.0);
    s.psi = 0.4;
    let mut w = world(s, &[]);
    let (kind, reason) = drive_until_over(
        &mut w,
        Action {
            acc: 0.0,
            psi_dot: 0.0,
        },
    );
    assert_eq!(kind, OutcomeKind::Violation);
    assert!(reason.contains("stay_on_road"), "{reason}");

    // with the traffic rules switched off, leaving the road still ends the episode
    let mut scenario = Scenario::default();
    scenario.rules.enabled = false;
    let mut w = World::with_state(scenario, s, &[], 0).unwrap();
    let (kind, reason) = drive_until_over(
        &mut w,
        Action {
            acc: 0.0,
            psi_dot: 0.0,
        },
    );
    assert_eq!(kind, OutcomeKind::Violation);
    assert!(reason.contains("left the road"), "{reason}");

    let mut w = world(ego_at(Lane::Left, -45.0, 11.0), &[]);
    let (kind, reason) = drive_until_over(
        &mut w,
        Action {
            acc: 2.0,
            psi_dot: 0.0,
        },
    );
    assert_eq!(kind, OutcomeKind::Violation);
    assert!(reason.contains("speed_limit"), "{reason}");
}

#[test]
fn the_step_limit_is_a_timeout() {
    let scenario = Scenario {
        max_steps: 5,
        ..Default::default()
    };
    let mut w = World::with_state(scenario, parked_ego(), &[], 0).unwrap();
    for k in 1..=5 {
        let s = w.step(BRAKE).unwrap();
        assert_eq!(s.truncated, k == 5);
        assert!(!s.terminated);
    }
    assert_eq!(w.outcome().unwrap().kind(), OutcomeKind::Timeout);
    assert!(matches!(
        w.step(BRAKE),
        Err(ActionError::EpisodeOver { outcome: "timeout" })
    ));
}

#[test]
fn a_nan_action_is_refused_and_changes_nothing() {
    let mut w = World::new(Scenario::default()).unwrap();
    w.reset(3);
    let before = *w.ego();
    let err = w
        .step(Action {
            acc: f64::NAN,
            psi_dot: 0.0,
        })
        .unwrap_err();
    assert!(matches!(err, ActionError::NotFinite { input: "acc", .. }));
    assert_eq!(*w.ego(), before);
    assert_eq!(w.step_count(), 0);
}

#[test]
fn bad_placements_are_errors() {
    let mut w = World::new(Scenario::default()).unwrap();
    let mut nan = parked_ego();
    nan.x = f64::NAN;
    assert!(matches!(
        w.place(nan, &[], 0),
        Err(PlacementError::BadState { field: "x", .. })
    ));
    let mut back = parked_ego();
    back.v = -1.0;
    assert!(matches!(
        w.place(back, &[], 0),
        Err(PlacementError::BadState { field: "v", .. })
    ));
    let overlapping = [other(Route::Horizontal, Lane::Right, -45.0, 0.0)];
    assert!(matches!(
        w.place(parked_ego(), &overlapping, 0),
        Err(PlacementError::Overlap { .. })
    ));
    let mut off = other(Route::Vertical, Lane::Right, -20.0, 0.0);
    off.state.x = -9.0;
    assert!(matches!(
        w.place(parked_ego(), &[off], 0),
        Err(PlacementError::OffRoad { .. })
    ));
    let seven = [other(Route::Vertical, Lane::Right, -20.0, 0.0); 7];
    assert!(matches!(
        w.place(parked_ego(), &seven, 0),
        Err(PlacementError::TooMany { count: 7 })
    ));
}

#[test]
fn same_seed_same_trace_and_other_seeds_differ() {
    let mut w = World::new(Scenario::default()).unwrap();
    let a = record_episode(&mut w, EgoDriverKind::Programmed, 11).unwrap();
    let b = record_episode(&mut w, EgoDriverKind::Programmed, 11).unwrap();
    let mut fresh = World::new(Scenario::default()).unwrap();
    let c = record_episode(&mut fresh, EgoDriverKind::Programmed, 11).unwrap();
    assert_eq!(a, b);
    assert_eq!(a, c);
    let d = record_episode(&mut w, EgoDriverKind::Programmed, 12).unwrap();
    assert_ne!(a.steps[0], d.steps[0]);
    let r1 = record_episode(&mut w, EgoDriverKind::Random, 5).unwrap();
    let r2 = record_episode(&mut w, EgoDriverKind::Random, 5).unwrap();
    assert_eq!(r1, r2);
}

#[test]
fn trace_lines_replay_through_the_dynamics() {
    let mut w = World::new(Scenario::default()).unwrap();
    let t = record_episode(&mut w, EgoDriverKind::Random, 2).unwrap();
    let p = &Scenario::default().vehicle;
    for pair in t.steps.windows(2) {
        let next = wisemove_worlds::dynamics::rk4_step(&pair[0].ego, pair[0].action, p, 0.1);
        assert_eq!(next, pair[1].ego);
    }
    assert_eq!(
        t.outcome.as_ref().unwrap().steps as usize + 1,
        t.steps.len()
    );
}

#[test]
fn a_clone_steps_independently_of_its_original() {
    let mut w = World::new(Scenario::default()).unwrap();
    w.reset(21);
    let snapshot = (*w.ego(), w.others().to_vec(), w.step_count());
    let mut c = w.clone();
    let mut actions = Vec::new();
    for _ in 0..50 {
        let a = programmed_ego_action(&c);
        actions.push(a);
        c.step(a).unwrap();
    }
    assert_eq!((*w.ego(), w.others().to_vec(), w.step_count()), snapshot);
    for a in &actions {
        w.step(*a).unwrap();
    }
    assert_eq!(*w.ego(), *c.ego());
    assert_eq!(w.others(), c.others());
    assert_eq!(w.observation(), c.observation());
}

#[test]
fn a_reseeded_clone_does_not_share_the_future_draws() {
    let mut scenario = Scenario::default();
    scenario.traffic.driver = DriverKind::Random;
    scenario.traffic.min_others = MAX_OTHERS;
    let mut w = World::new(scenario).unwrap();
    w.reset(4);
    let mut same = w.clone();
    let mut other = w.clone();
    other.reseed(999);
    let mut differ = false;
    for _ in 0..150 {
        if w.is_over() {
            break;
        }
        w.step(BRAKE).unwrap();
        same.step(BRAKE).unwrap();
        other.step(BRAKE).unwrap();
        assert_eq!(w.others(), same.others());
        differ |= w.others() != other.others();
    }
    assert!(differ, "re-seeded random drivers should diverge");
}

#[test]
fn observation_is_scaled_sorted_and_zero_padded() {
    let mut w = World::new(Scenario::default()).unwrap();
    for seed in 0..50 {
        let obs = w.reset(seed);
        let n = w.others().len();
        assert!(obs.0.iter().all(|x| x.is_finite() && x.abs() <= 1.0 + 1e-6));
        let mut last = -1.0f32;
        for slot in 0..MAX_OTHERS {
            let at = EGO_FEATURES + slot * SLOT_FEATURES;
            let f = &obs.0[at..at + SLOT_FEATURES];
            if slot < n {
                assert_eq!(f[0], 1.0);
                let d = f[1] * f[1] + f[2] * f[2];
                assert!(d >= last, "slots sorted by distance");
                last = d;
            } else {
                assert!(f.iter().all(|&x| x == 0.0));
            }
        }
        assert_eq!(obs.0.len(), OBSERVATION_LEN);
    }
}

/// Checks the aggressive drivers' rules on one state: no two bodies overlap, at most
/// one vehicle is in the intersection, and only vehicles that stopped enter it.
fn check_others(w: &World, what: &str) {
    assert_eq!(
        w.others_overlap(),
        None,
        "{what}: collision at step {}",
        w.step_count()
    );
    let inside: Vec<_> = w
        .others()
        .iter()
        .zip(w.other_facts())
        .filter(|(_, f)| f.in_intersection)
        .collect();
    assert!(
        inside.len() <= 1,
        "{what}: {} in the intersection",
        inside.len()
    );
    for (v, _) in inside {
        assert!(
            v.memory.has_stopped,
            "{what}: vehicle {} entered without stopping",
            v.id
        );
    }
}

#[test]
fn aggressive_vehicles_never_collide_and_the_programmed_ego_obeys_the_rules() {
    // the default traffic: arrivals, slow leaders, uncertain drivers, priority jumps
    let mut w = World::new(Scenario::default()).unwrap();
    let n = 2000;
    let mut success = 0;
    for seed in 0..n {
        w.reset(seed);
        while !w.is_over() {
            let a = programmed_ego_action(&w);
            w.step(a).unwrap();
            check_others(&w, &format!("seed {seed}"));
        }
        let o = w.outcome().unwrap();
        assert_ne!(
            o.kind(),
            OutcomeKind::Violation,
            "seed {seed}: the programmed ego broke a rule: {}",
            o.reason
        );
        success += u32::from(o.kind() == OutcomeKind::Success);
    }
    // aggressive traffic does not defer: a few crossings end in a collision
    assert!(
        f64::from(success) >= 0.98 * n as f64,
        "the programmed ego driver succeeded {success} of {n}"
    );
}

fn parked_ego_episodes(driver: DriverKind, episodes: u64, max_steps: u32) {
    let mut scenario = calm();
    scenario.drivers.uncertainty.priority_jump_probability = 0.1;
    scenario.traffic.driver = driver;
    scenario.ego.front_min = -46.0;
    scenario.ego.front_max = -46.0;
    scenario.max_steps = max_steps;
    let mut w = World::new(scenario).unwrap();
    for seed in 0..episodes {
        w.reset(seed);
        while !w.is_over() {
            w.step(BRAKE).unwrap();
            check_others(&w, &format!("{driver:?} seed {seed}"));
            if w.others().is_empty() {
                break;
            }
        }
        assert!(
            w.others().is_empty(),
            "{driver:?} seed {seed}: {} vehicles still on the road after {} steps",
            w.others().len(),
            w.step_count()
        );
    }
}

#[test]
fn arrivals_keep_the_traffic_flowing_without_collisions_or_deadlock() {
    let scenario = Scenario {
        max_steps: 6000,
        ..Scenario::default()
    };
    let mut w = World::new(scenario).unwrap();
    for seed in 0..20 {
        // the ego parked at the road's start, in the right lane, out of the way
        w.place(parked_ego(), &[], seed).unwrap();
        let mut crossed = std::collections::BTreeSet::new();
        let mut most = 0;
        for _ in 0..6000 {
            if w.is_over() {
                break;
            }
            w.step(BRAKE).unwrap();
            check_others(&w, &format!("seed {seed}"));
            most = most.max(w.others().len());
            for (v, f) in w.others().iter().zip(w.other_facts()) {
                if f.rear_s > w.road().exit() {
                    crossed.insert(v.id);
                }
            }
        }
        assert!(most <= MAX_OTHERS);
        // 10 min at 0.1 vehicles/s per road (120 expected), less those that found no
        // room at a road's start (the parked ego blocks one lane's start)
        assert!(
            crossed.len() >= 60,
            "seed {seed}: only {} vehicles crossed in 10 minutes",
            crossed.len()
        );
    }
}

#[test]
fn aggressive_vehicles_alone_cross_without_collision_or_deadlock() {
    parked_ego_episodes(DriverKind::Aggressive, 2000, 600);
}

#[test]
fn passive_and_random_vehicles_cross_without_collision_or_deadlock() {
    parked_ego_episodes(DriverKind::Passive, 500, 1200);
    parked_ego_episodes(DriverKind::Random, 500, 1200);
}

#[test]
fn a_placed_queue_order_overrides_ties_by_id() {
    let ego = ego_at(Lane::Right, -4.5, 0.0);
    let others = [other(Route::Vertical, Lane::Left, -4.5, 0.0)];
    let mut w = world(ego, &others);
    assert!(
        w.ap(Ap::HighestPriority),
        "ties by id: the ego (id 0) first"
    );
    assert!(w.set_queue_order(&[1, 2]).is_err());
    w.set_queue_order(&[1, 0]).unwrap();
    assert!(!w.ap(Ap::HighestPriority));
    assert_eq!(w.queue().ids().collect::<Vec<_>>(), vec![1, 0]);
    let mut got_priority_after_it_left = false;
    for _ in 0..100 {
        w.step(BRAKE).unwrap();
        if w.ap(Ap::HighestPriority) {
            got_priority_after_it_left = !w.queue().ids().any(|id| id == 1);
            break;
        }
    }
    assert!(got_priority_after_it_left);
    assert!(
        w.set_queue_order(&[0]).is_err(),
        "only before the first step"
    );
}

#[test]
fn a_vehicle_placed_inside_the_intersection_drives_out() {
    let mut w = world(
        parked_ego(),
        &[other(Route::Vertical, Lane::Right, 1.0, 3.0)],
    );
    assert!(!w.ap(Ap::IntersectionIsClear));
    run_braking(&mut w, 60, |_| {});
    assert!(w.ap(Ap::IntersectionIsClear));
    assert!(w.other_facts()[0].rear_s > 4.0);
}

#[test]
fn step_info_carries_the_rule_verdicts() {
    let mut w = world(ego_at(Lane::Right, -12.0, 8.0), &[]);
    let mut last = None;
    while !w.is_over() {
        last = Some(
            w.step(Action {
                acc: 1.0,
                psi_dot: 0.0,
            })
            .unwrap(),
        );
    }
    let info = last.unwrap().info;
    for i in 0..w.rules().len() {
        assert_eq!(info.verdicts.get(i), w.rules().verdict(i));
    }
    assert_ne!(info.verdicts.false_bits, 0);
    assert_eq!(info.fired & info.verdicts.false_bits, info.fired);
}

#[test]
fn random_starts_never_overlap_and_cover_zero_to_six_others() {
    let mut w = World::new(Scenario::default()).unwrap();
    let limit = Scenario::default().vehicle.speed_limit;
    let mut seen = [0u32; MAX_OTHERS + 1];
    for seed in 0..2000 {
        w.reset(seed);
        let n = w.others().len();
        seen[n] += 1;
        assert_eq!(w.others_overlap(), None, "seed {seed}");
        for (v, f) in w.others().iter().zip(w.other_facts()) {
            assert!(
                !f.body.overlaps(w.ego_body()),
                "seed {seed}: vehicle {} on the ego",
                v.id
            );
            assert!(v.state.v >= 0.0 && v.state.v <= limit);
            assert!(f.front_s <= Scenario::default().traffic.front_max + 1e-9);
        }
        assert!(w.ego().v <= limit && w.ap(Ap::OnRoute) && !w.is_over());
        let ids: Vec<u32> = w.others().iter().map(|v| v.id).collect();
        assert_eq!(ids, (1..=n as u32).collect::<Vec<_>>());
    }
    assert!(
        seen.iter().all(|&k| k > 0),
        "every count from 0 to 6 occurs: {seen:?}"
    );
}

#[test]
fn latched_aps_stay_true_once_their_condition_held() {
    let mut w = world(ego_at(Lane::Left, -30.0, 6.0), &[]);
    let latched = [
        Ap::HasEnteredStopRegion,
        Ap::HasStoppedInStopRegion,
        Ap::HasEnteredIntersection,
    ];
    let conditions: [fn(&World) -> bool; 3] = [
        |w| w.ap(Ap::InStopRegion),
        |w| w.ap(Ap::InStopRegion) && w.ap(Ap::StoppedNow),
        |w| w.ap(Ap::InIntersection),
    ];
    let mut held = [false; 3];
    while !w.is_over() {
        let a = programmed_ego_action(&w);
        w.step(a).unwrap();
        for i in 0..3 {
            held[i] |= conditions[i](&w);
            assert_eq!(
                w.ap(latched[i]),
                held[i],
                "{:?} at step {}",
                latched[i],
                w.step_count()
            );
        }
    }
    assert_eq!(held, [true; 3]);
    assert_eq!(w.outcome().unwrap().kind(), OutcomeKind::Success);
    assert!(!w.ap(Ap::InStopRegion) && !w.ap(Ap::InIntersection));
}

#[test]
fn some_drivers_jump_the_priority_but_only_into_an_empty_intersection() {
    let mut w = World::new(Scenario::default()).unwrap();
    let (mut jumped_episodes, n) = (0, 400);
    for seed in 0..n {
        w.reset(seed);
        while !w.is_over() {
            let before: Vec<(u32, bool)> = w.others().iter().map(|v| (v.id, v.memory.go)).collect();
            let ego_inside = w.ap(Ap::InIntersection);
            let others_inside = w.other_facts().iter().any(|f| f.in_intersection);
            w.step(programmed_ego_action(&w)).unwrap();
            for v in w.others() {
                let was_go = before.iter().any(|&(id, go)| id == v.id && go);
                if v.memory.jumped && !was_go {
                    assert!(
                        !ego_inside && !others_inside,
                        "seed {seed}: vehicle {} jumped into an occupied intersection",
                        v.id
                    );
                }
            }
        }
        jumped_episodes += u32::from(w.interaction_stats().priority_jump);
    }
    // 10 % of stops are impatient; only some of them find the intersection empty
    assert!(
        (8..=200).contains(&jumped_episodes),
        "{jumped_episodes} of {n} episodes had a priority jump"
    );
}

#[test]
fn without_impatience_nobody_jumps() {
    let mut w = World::new(calm()).unwrap();
    for seed in 0..200 {
        w.reset(seed);
        while !w.is_over() {
            w.step(programmed_ego_action(&w)).unwrap();
        }
        assert!(!w.interaction_stats().priority_jump, "seed {seed}");
    }
}

#[test]
fn a_reseeded_copy_redraws_the_hidden_intentions_of_drivers_not_yet_gone() {
    let mut w = World::new(Scenario::default()).unwrap();
    let mut redrawn = 0;
    for seed in 0..50 {
        w.reset(seed);
        let mut a = w.clone();
        let mut b = w.clone();
        a.reseed(1);
        b.reseed(1);
        assert_eq!(a.others(), b.others(), "same seed, same draws");
        let mut c = w.clone();
        c.reseed(2);
        for (x, y) in a.others().iter().zip(c.others()) {
            // what can be seen is kept
            assert_eq!(x.state, y.state);
            assert_eq!(x.memory.has_stopped, y.memory.has_stopped);
            assert_eq!(x.memory.speed_fraction, y.memory.speed_fraction);
            if x.memory != y.memory {
                redrawn += 1;
            }
        }
    }
    assert!(redrawn > 20, "only {redrawn} drivers' intentions differed");
}

#[test]
fn a_slow_vehicle_is_ahead_of_the_ego_in_about_the_configured_share_of_starts() {
    let sc = Scenario::default();
    let mut w = World::new(sc.clone()).unwrap();
    let n = 1000;
    let mut slow = 0;
    for seed in 0..n {
        w.reset(seed);
        let ego_lane = w.ego_lane();
        slow += u32::from(w.others().iter().any(|v| {
            v.route == Route::Horizontal
                && Some(v.lane) == ego_lane
                && v.memory.speed_fraction <= sc.traffic.slow_speed_max
                && v.state.x > w.ego().x
        }));
    }
    let share = f64::from(slow) / n as f64;
    // 0.3, less the starts without room ahead of the ego
    assert!(
        (0.15..=0.32).contains(&share),
        "slow leader in {share} of starts"
    );
}

#[test]
fn the_interaction_statistics_see_leaders_waits_and_crossings() {
    let mut w = World::new(Scenario::default()).unwrap();
    let (mut leader, mut waited, mut crossing) = (0, 0, 0);
    let mut min_ttc = f64::INFINITY;
    for seed in 0..300 {
        w.reset(seed);
        while !w.is_over() {
            w.step(programmed_ego_action(&w)).unwrap();
        }
        let s = w.interaction_stats();
        leader += u32::from(s.leader);
        waited += u32::from(s.waited);
        crossing += u32::from(s.crossing);
        min_ttc = min_ttc.min(s.min_ttc);
        assert!(s.min_distance > 0.0);
    }
    assert!(
        leader > 100 && waited > 50 && crossing > 50,
        "{leader} {waited} {crossing}"
    );
    assert!(min_ttc.is_finite());
    // a fresh episode starts with clean statistics
    w.reset(0);
    assert!(!w.interaction_stats().waited);
}
