//! Preconditions on hand-placed states, and every termination reason on a
//! scripted case.

use wisemove_options::params::Timeouts;
use wisemove_options::{
    LowLevelPolicy, OptionKind, OptionLibrary, OptionMask, OptionParams, ProgrammedLowLevel,
    RunningOption, Termination,
};
use wisemove_verifier::Valuation;
use wisemove_worlds::{
    state_in_lane, Action, Ap, DriverKind, Lane, OutcomeKind, Placement, Route, Scenario, World,
};

fn ego_at(front: f64, speed: f64) -> wisemove_worlds::VehicleState {
    state_in_lane(
        &Scenario::default(),
        Route::Horizontal,
        Lane::Right,
        front,
        speed,
    )
}

fn other(route: Route, lane: Lane, front: f64, speed: f64) -> Placement {
    Placement {
        state: state_in_lane(&Scenario::default(), route, lane, front, speed),
        route,
        driver: DriverKind::Aggressive,
    }
}

fn world(front: f64, speed: f64, others: &[Placement]) -> World {
    World::with_state(Scenario::default(), ego_at(front, speed), others, 1).unwrap()
}

fn mask(kinds: &[OptionKind]) -> OptionMask {
    kinds.iter().copied().collect()
}

use OptionKind::{ChangeLane, Follow, KeepLane, Stop, Wait};

#[test]
fn preconditions_mask_the_options_on_hand_placed_states() {
    let lib = OptionLibrary::standard();
    // free road far from the stop: no vehicle ahead, not stopped, not near the stop
    let w = world(-30.0, 5.0, &[]);
    assert!(!w.ap(Ap::CloseToStopRegion));
    assert_eq!(lib.available(&w), mask(&[KeepLane, Stop, ChangeLane]));
    // a vehicle ahead in the lane makes Follow available; one in the other lane does not
    let w = world(
        -30.0,
        5.0,
        &[other(Route::Horizontal, Lane::Right, -15.0, 5.0)],
    );
    assert!(lib.available(&w).contains(Follow));
    let w = world(
        -30.0,
        5.0,
        &[other(Route::Horizontal, Lane::Left, -15.0, 5.0)],
    );
    assert!(!lib.available(&w).contains(Follow));
    // close to the stop region, Follow holds without a vehicle ahead (its until is met)
    let w = world(-12.0, 6.0, &[]);
    assert!(w.ap(Ap::CloseToStopRegion));
    assert!(lib.available(&w).contains(Follow));
    // moving in the stop region: no ChangeLane, no Wait (not stopped there yet)
    let w = world(-6.0, 2.0, &[]);
    assert_eq!(lib.available(&w), mask(&[KeepLane, Stop, Follow]));
    // stopped in the stop region: Wait, not Stop (has stopped), not ChangeLane
    let w = world(-5.0, 0.0, &[]);
    assert!(w.ap(Ap::HasStoppedInStopRegion));
    assert_eq!(lib.available(&w), mask(&[KeepLane, Wait, Follow]));
    // after the intersection, with no one ahead: no Wait, no Follow, and no Stop
    // (a placed ego there has come through the stop, so it has stopped already)
    let w = world(20.0, 8.0, &[]);
    assert!(w.ap(Ap::HasStoppedInStopRegion));
    assert_eq!(lib.available(&w), mask(&[KeepLane, ChangeLane]));
}

fn bits(aps: &[Ap]) -> Valuation {
    aps.iter().fold(Valuation(0), |v, a| v.with(a.bit(), true))
}

#[test]
fn wait_enters_and_goes_on_a_clear_way_not_only_an_empty_intersection() {
    let reg = wisemove_worlds::ap_registry();
    let formula = |name: &str| {
        wisemove_options::OptionsSpec::standard()
            .options
            .Wait
            .additional
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.formula.as_str())
            .unwrap()
    };
    let verdict = |name: &str, trace: &[&[Ap]]| {
        let mut m = wisemove_verifier::Monitor::compile(formula(name), reg).unwrap();
        trace.iter().map(|aps| m.step(bits(aps))).last().unwrap()
    };
    use wisemove_verifier::Verdict::False;
    // the intersection is empty, but a crossing driver moves off its line (the way
    // is not clear): entering then breaks enter_when_clear
    let moving_off: &[Ap] = &[
        Ap::InStopRegion,
        Ap::HighestPriority,
        Ap::IntersectionIsClear,
    ];
    let clear: &[Ap] = &[
        Ap::InStopRegion,
        Ap::HighestPriority,
        Ap::IntersectionIsClear,
        Ap::WayIsClear,
    ];
    assert_eq!(
        verdict("enter_when_clear", &[moving_off, &[Ap::InIntersection]]),
        False
    );
    assert_ne!(
        verdict("enter_when_clear", &[clear, &[Ap::InIntersection]]),
        False
    );
    // standing still while such a driver moves off is no breach of go_when_allowed;
    // standing still on a clear way is
    let stopped = |aps: &[Ap]| [aps, &[Ap::StoppedNow]].concat();
    let (moving_off, clear) = (stopped(moving_off), stopped(clear));
    assert_ne!(
        verdict("go_when_allowed", &[&moving_off, &moving_off]),
        False
    );
    assert_eq!(verdict("go_when_allowed", &[&clear, &clear]), False);
}

#[test]
fn preconditions_on_valuations() {
    let lib = OptionLibrary::standard();
    let on = |k, aps: &[Ap]| lib.is_available_on(k, bits(aps));
    assert!(on(KeepLane, &[]));
    assert!(on(Stop, &[Ap::InStopRegion]));
    assert!(!on(Stop, &[Ap::HasStoppedInStopRegion]));
    assert!(on(Wait, &[Ap::HasStoppedInStopRegion, Ap::InStopRegion]));
    assert!(on(Wait, &[Ap::HighestPriority]));
    assert!(!on(Wait, &[Ap::HasStoppedInStopRegion]));
    assert!(!on(Wait, &[Ap::InStopRegion]));
    assert!(on(Follow, &[Ap::VehAhead]));
    assert!(on(Follow, &[Ap::InStopRegion]));
    assert!(!on(Follow, &[]));
    assert!(on(ChangeLane, &[Ap::VehAhead]));
    assert!(!on(ChangeLane, &[Ap::InIntersection]));
    assert!(!on(ChangeLane, &[Ap::InStopRegion]));
}

/// A fixed action.
struct Fixed(Action);
impl LowLevelPolicy for Fixed {
    fn act(&self, _: &World, _: &[f32]) -> Action {
        self.0
    }
}

const BRAKE: Action = Action {
    acc: -2.0,
    psi_dot: 0.0,
};
const THROTTLE: Action = Action {
    acc: 2.0,
    psi_dot: 0.0,
};

/// Runs `kind` with `policy` on `world` until it terminates.
fn run(
    kind: OptionKind,
    lib: &OptionLibrary,
    world: &mut World,
    policy: &dyn LowLevelPolicy,
) -> Termination {
    let mut r = RunningOption::start(kind, lib, world).unwrap();
    for _ in 0..1000 {
        let obs = wisemove_options::observe(kind, world);
        let a = policy.act(world, &obs);
        if let Some(t) = r.step(world, a).unwrap().termination {
            return t;
        }
    }
    panic!("{kind} did not terminate");
}

fn programmed(kind: OptionKind) -> ProgrammedLowLevel {
    ProgrammedLowLevel::new(kind, OptionParams::default().programmed)
}

#[test]
fn every_termination_reason_occurs() {
    let lib = OptionLibrary::standard();
    let no_ltl = OptionLibrary::new(OptionParams::default(), false).unwrap();

    // success: Stop stops in the stop region
    let mut w = world(-20.0, 5.0, &[]);
    assert_eq!(
        run(Stop, &lib, &mut w, &programmed(Stop)),
        Termination::Success
    );
    assert!(w.ap(Ap::InStopRegion) && w.ap(Ap::StoppedNow));
    // success at the timeout: KeepLane held its lane for its run
    let mut w = world(-40.0, 8.0, &[]);
    let t = run(KeepLane, &lib, &mut w, &programmed(KeepLane));
    assert_eq!(t, Termination::Success);
    assert_eq!(w.step_count(), OptionParams::default().timeouts.keep_lane);
    // ChangeLane ends centred in the other lane
    let mut w = world(25.0, 8.0, &[]);
    assert_eq!(
        run(ChangeLane, &lib, &mut w, &programmed(ChangeLane)),
        Termination::Success
    );
    assert_eq!(w.ego_lane(), Some(Lane::Left));

    // precondition: ChangeLane runs into the stop region before it is done
    let mut w = world(-13.0, 8.0, &[]);
    assert_eq!(
        run(ChangeLane, &lib, &mut w, &programmed(ChangeLane)),
        Termination::PreconditionViolated
    );
    // traffic rule: KeepLane at full throttle through the stop region
    let mut w = world(-10.0, 10.0, &[]);
    let t = run(KeepLane, &lib, &mut w, &Fixed(THROTTLE));
    assert!(
        matches!(t, Termination::RuleViolated { rule: Some(i) } if w.rules().name(i) == "stop_in_stop_region"),
        "{t:?}"
    );
    // additional LTL: KeepLane brakes to a stop (liveness `keep_moving`)
    let mut w = world(-40.0, 1.0, &[]);
    assert_eq!(
        run(KeepLane, &lib, &mut w, &Fixed(BRAKE)),
        Termination::AdditionalLtl("keep_moving".into())
    );
    // ... which the ablation switches off: the same run then times out
    let mut w = world(-40.0, 1.0, &[]);
    assert_eq!(
        run(KeepLane, &no_ltl, &mut w, &Fixed(BRAKE)),
        Termination::Timeout
    );
    // collision: full throttle into a stopped vehicle (additional LTL off, or
    // `keep_distance` would end the option first)
    let stopped = other(Route::Horizontal, Lane::Right, -17.5, 0.0);
    let mut w = world(-24.0, 5.0, &[stopped]);
    assert_eq!(
        run(KeepLane, &no_ltl, &mut w, &Fixed(THROTTLE)),
        Termination::Collision
    );
    let mut w = world(-24.0, 5.0, &[stopped]);
    assert_eq!(
        run(KeepLane, &lib, &mut w, &Fixed(THROTTLE)),
        Termination::AdditionalLtl("keep_distance".into())
    );
    // timeout: Stop braking far from the stop region never gets there
    let short = OptionLibrary::new(
        OptionParams {
            timeouts: Timeouts {
                stop: 20,
                ..Timeouts::default()
            },
            ..OptionParams::default()
        },
        true,
    )
    .unwrap();
    let mut w = world(-40.0, 2.0, &[]);
    assert_eq!(
        run(Stop, &short, &mut w, &Fixed(BRAKE)),
        Termination::Timeout
    );
    assert_eq!(w.step_count(), 20);
    // the world's episode ends: the goal, and the episode's step limit
    let mut w = world(45.0, 10.0, &[]);
    assert_eq!(
        run(KeepLane, &lib, &mut w, &programmed(KeepLane)),
        Termination::EpisodeEnded(OutcomeKind::Success)
    );
    // ChangeLane driven straight on to the road's end has not changed lanes: the
    // world's goal, but not the option's success, and no success reward
    let mut w = world(45.0, 10.0, &[]);
    let mut r = RunningOption::start(ChangeLane, &lib, &mut w).unwrap();
    let (end, reward) = loop {
        let s = r.step(&mut w, THROTTLE).unwrap();
        if let Some(t) = s.termination {
            break (t, s.reward);
        }
    };
    assert_eq!(end, Termination::GoalBeforeManoeuvre);
    assert_eq!(end.reason(), "goal_before_manoeuvre");
    assert!(!end.is_success());
    assert!(reward.abs() < 0.5, "reward {reward}");
    let sc = Scenario {
        max_steps: 5,
        ..Scenario::default()
    };
    let mut w = World::with_state(sc, ego_at(-40.0, 5.0), &[], 1).unwrap();
    assert_eq!(
        run(KeepLane, &lib, &mut w, &programmed(KeepLane)),
        Termination::EpisodeEnded(OutcomeKind::Timeout)
    );
}

#[test]
fn wait_goes_only_with_priority_and_succeeds_on_entering() {
    let lib = OptionLibrary::standard();
    // a passive vertical vehicle stopped at its stop before the ego: it holds
    // priority (and waits a second before it goes)
    let first = Placement {
        driver: DriverKind::Passive,
        ..other(Route::Vertical, Lane::Right, -4.5, 0.0)
    };
    let start = || World::with_state(Scenario::default(), ego_at(-5.5, 0.3), &[first], 1).unwrap();
    let mut w = start();
    assert_eq!(run(Stop, &lib, &mut w, &Fixed(BRAKE)), Termination::Success);
    assert!(!w.ap(Ap::HighestPriority));
    let t = run(Wait, &lib, &mut w, &programmed(Wait));
    assert_eq!(t, Termination::Success);
    assert!(w.ap(Ap::InIntersection));
    // going at once breaks the priority rule
    let mut w = start();
    assert_eq!(run(Stop, &lib, &mut w, &Fixed(BRAKE)), Termination::Success);
    let t = run(Wait, &lib, &mut w, &Fixed(THROTTLE));
    assert!(
        matches!(t, Termination::RuleViolated { rule: Some(i) } if w.rules().name(i).contains("priority")),
        "{t:?}"
    );
    // stopped with priority while a vehicle crosses: entering now breaks the
    // additional `enter_when_clear`
    let crossing = other(Route::Vertical, Lane::Left, 1.0, 2.0);
    let mut w = World::with_state(Scenario::default(), ego_at(-4.6, 0.0), &[crossing], 1).unwrap();
    assert!(w.ap(Ap::HighestPriority) && !w.ap(Ap::IntersectionIsClear));
    let t = run(Wait, &lib, &mut w, &Fixed(THROTTLE));
    assert!(
        t == Termination::AdditionalLtl("enter_when_clear".into()) || t == Termination::Collision,
        "{t:?}"
    );
    // a precondition violated at the start refuses the option
    let mut w = world(-30.0, 5.0, &[]);
    assert!(RunningOption::start(Wait, &lib, &mut w).is_err());
}

#[test]
fn reasons_are_named() {
    assert_eq!(Termination::Success.reason(), "success");
    let w = World::new(Scenario::default()).unwrap();
    assert_eq!(
        Termination::AdditionalLtl("x".into()).describe(&w),
        "additional_ltl: x"
    );
    let rule = (0..w.rules().len())
        .find(|&i| w.rules().name(i) == "stop_in_stop_region")
        .unwrap();
    assert_eq!(
        Termination::RuleViolated { rule: Some(rule) }.describe(&w),
        format!(
            "rule: traffic rule `stop_in_stop_region` violated: {}",
            w.rules().spec(rule).formula
        )
    );
    assert_eq!(
        Termination::RuleViolated { rule: None }.describe(&w),
        "rule: the ego left the road"
    );
    assert_eq!(
        Termination::EpisodeEnded(OutcomeKind::Success).reason(),
        "episode_success"
    );
}
