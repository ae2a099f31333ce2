//! The `two_way_stop` world: a major road that never stops, gap acceptance
//! (`gap_is_safe`), the yield rule, its drivers' safety, and what belongs to which
//! world.

use wisemove_worlds::aps::Ap;
use wisemove_worlds::drivers::programmed_ego_action;
use wisemove_worlds::episode::{record_episode, trace_header, EgoDriverKind};
use wisemove_worlds::rules::RuleProperty;
use wisemove_worlds::{
    state_in_lane, Action, Cause, DriverKind, Lane, OutcomeKind, Placement, Route, Scenario,
    VehicleState, World, WorldKind,
};

const BRAKE: Action = Action {
    acc: -2.0,
    psi_dot: 0.0,
};
const FULL: Action = Action {
    acc: 2.0,
    psi_dot: 0.0,
};

/// The world's defaults without arrivals or impatient drivers, so hand-placed
/// starts keep exactly their vehicles.
fn calm() -> Scenario {
    let mut s = Scenario::for_world(WorldKind::TwoWayStop);
    s.traffic.arrival_rate = 0.0;
    s.gap.as_mut().unwrap().major_arrival_rate = 0.0;
    s.drivers.uncertainty.priority_jump_probability = 0.0;
    s
}

fn ego_at(front_x: f64, v: f64) -> VehicleState {
    state_in_lane(&calm(), Route::Horizontal, Lane::Right, front_x, v)
}

fn major(lane: Lane, front_s: f64, v: f64) -> Placement {
    Placement {
        state: state_in_lane(&calm(), Route::Vertical, lane, front_s, v),
        route: Route::Vertical,
        driver: DriverKind::Aggressive,
    }
}

fn world(ego: VehicleState, others: &[Placement]) -> World {
    World::with_state(calm(), ego, others, 3).unwrap()
}

#[test]
fn the_major_road_drives_through_without_stopping() {
    // an all-way stop would make this vehicle stop at its line; the major road does not
    let mut w = world(ego_at(-46.0, 0.0), &[major(Lane::Left, -30.0, 8.0)]);
    let mut slowest = f64::INFINITY;
    let mut passed = false;
    for _ in 0..80 {
        w.step(BRAKE).unwrap();
        if let Some(v) = w.others().first() {
            slowest = slowest.min(v.state.v);
            passed |= -v.state.y > 4.0;
        }
    }
    assert!(passed, "the major-road vehicle crossed the intersection");
    assert!(
        slowest > 7.0,
        "it never braked for a stop: slowest {slowest}"
    );
    assert!(w.queue().is_empty());

    let mut si = Scenario::default();
    si.traffic.arrival_rate = 0.0;
    let mut w =
        World::with_state(si, ego_at(-46.0, 0.0), &[major(Lane::Left, -30.0, 8.0)], 3).unwrap();
    let mut stopped = false;
    for _ in 0..80 {
        w.step(BRAKE).unwrap();
        stopped |= w.others()[0].state.v == 0.0;
    }
    assert!(stopped, "on the all-way stop the same vehicle stops");
}

#[test]
fn the_gap_is_safe_only_when_no_major_vehicle_could_arrive_first() {
    // the ego stopped at its line: 0.5 + 8 + 2.5 m to clear from rest at 2 m/s², 3.3 s
    let stopped = ego_at(-4.5, 0.0);
    assert!(world(stopped, &[]).ap(Ap::GapIsSafe), "an empty major road");
    // 11 m/s at 10 m from the intersection: there in under a second
    let near = world(stopped, &[major(Lane::Right, -14.0, 11.0)]);
    assert!(!near.ap(Ap::GapIsSafe));
    // the same vehicle 45 m away and slow: at least 2 m/s² up to the limit takes
    // more than 3.3 s + the 1 s margin
    let far = world(stopped, &[major(Lane::Right, -44.0, 0.0)]);
    assert!(far.ap(Ap::GapIsSafe));
    // a vehicle already past the intersection does not count
    let past = world(stopped, &[major(Lane::Right, 10.0, 11.0)]);
    assert!(past.ap(Ap::GapIsSafe));
    // one inside it makes every gap unsafe
    let inside = world(stopped, &[major(Lane::Left, 0.0, 0.5)]);
    assert!(!inside.ap(Ap::GapIsSafe));
}

#[test]
fn entering_without_a_safe_gap_breaks_the_yield_rule() {
    // stopped at the line (so the stop rules hold), then driving off at full throttle
    let mut w = world(ego_at(-4.5, 0.0), &[major(Lane::Right, -20.0, 11.0)]);
    assert!(!w.ap(Ap::GapIsSafe));
    while !w.is_over() {
        w.step(FULL).unwrap();
    }
    let o = w.outcome().unwrap();
    assert_eq!(o.kind(), OutcomeKind::Violation, "{}", o.reason);
    let Cause::Rule { rule } = o.cause else {
        panic!("{o:?}")
    };
    assert_eq!(w.rules().name(rule), "yield_to_major_road");

    // the same entry into an empty major road is no violation
    let mut w = world(ego_at(-4.5, 0.0), &[]);
    for _ in 0..30 {
        w.step(FULL).unwrap();
    }
    assert!(
        w.outcome()
            .is_none_or(|o| o.kind() != OutcomeKind::Violation),
        "{:?}",
        w.outcome()
    );
}

#[test]
fn other_drivers_never_collide_and_the_programmed_ego_crosses() {
    let mut world = World::new(Scenario::for_world(WorldKind::TwoWayStop)).unwrap();
    let mut success = 0;
    let episodes = 300;
    for seed in 0..episodes {
        world.reset(seed);
        while !world.is_over() {
            world.step(programmed_ego_action(&world)).unwrap();
            assert_eq!(world.others_overlap(), None, "seed {seed}");
        }
        success += u32::from(world.outcome().unwrap().kind() == OutcomeKind::Success);
    }
    // the floor is 98 % over 1000 episodes (docs/benchmark.md)
    assert!(success >= 291, "{success} of {episodes}");
}

#[test]
fn each_world_keeps_its_own_aps_rules_and_fields() {
    let tws = World::new(Scenario::for_world(WorldKind::TwoWayStop)).unwrap();
    let si = World::new(Scenario::default()).unwrap();
    assert!(trace_header(&tws).aps.iter().any(|a| a == "gap_is_safe"));
    assert!(!trace_header(&si).aps.iter().any(|a| a == "gap_is_safe"));
    assert_eq!(trace_header(&tws).geometry.stop_regions.len(), 1);
    assert_eq!(trace_header(&si).geometry.stop_regions.len(), 2);
    // a rule naming the two-way stop's AP is refused on the all-way stop
    let mut s = Scenario::default();
    s.rules.properties.push(RuleProperty {
        name: "yield".into(),
        formula: "G(gap_is_safe)".into(),
        meaning: String::new(),
        cost: 1.0,
    });
    let err = World::new(s).unwrap_err().to_string();
    assert!(err.contains("gap_is_safe"), "{err}");
    // a trace of the second world records its world in the header's scenario
    let mut w = World::new(Scenario::for_world(WorldKind::TwoWayStop)).unwrap();
    let trace = record_episode(&mut w, EgoDriverKind::Programmed, 5).unwrap();
    assert_eq!(trace.header.scenario["world"], "two_way_stop");
}
