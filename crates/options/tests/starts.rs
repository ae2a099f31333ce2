//! The option environments' starting states where a high level hands over: KeepLane
//! at the crossing and at a standstill; Follow's success at its timeout.

use wisemove_options::{
    run_option_episode, LowLevelPolicy, OptionEnv, OptionKind, OptionParams, ProgrammedLowLevel,
    Termination,
};
use wisemove_worlds::drivers::safe_speed_behind;
use wisemove_worlds::{Action, Ap, Lane, Scenario, World};

/// The same inputs on every step.
struct Fixed(Action);

impl LowLevelPolicy for Fixed {
    fn act(&self, _world: &World, _obs: &[f32]) -> Action {
        self.0
    }
}

/// KeepLane's environment with `crossing` and `standstill` shares of its starts.
fn keep_lane_env(crossing: f64, standstill: f64) -> OptionEnv {
    let mut params = OptionParams::default();
    params.starts.keep_lane_crossing = crossing;
    params.starts.keep_lane_standstill = standstill;
    OptionEnv::new(OptionKind::KeepLane, Scenario::default(), params, true).unwrap()
}

#[test]
fn keep_lane_starts_at_the_crossing_after_a_full_stop_and_at_a_standstill() {
    let n = 200;
    let (mut crossing, mut stopped, mut stopped_in_intersection) = (0, 0, 0);
    let mut env = keep_lane_env(0.4, 0.2);
    for seed in 0..n {
        env.reset(seed).unwrap();
        let w = env.world();
        // a crossing start is driven there (the others are placed, at step 0; those
        // placed past the intersection count as having come through the stop)
        if w.step_count() > 0 {
            crossing += 1;
            // the crossing is reached lawfully: stopped first, then entered
            assert!(w.ap(Ap::HasEnteredIntersection), "seed {seed}");
            assert!(w.ap(Ap::HasStoppedInStopRegion), "seed {seed}");
            assert!(!w.is_over(), "seed {seed}");
        }
        if w.ego().v == 0.0 {
            stopped += 1;
            stopped_in_intersection += u32::from(w.ap(Ap::InIntersection));
        }
    }
    let share = |k: u32| f64::from(k) / n as f64;
    assert!(
        (0.25..=0.55).contains(&share(crossing)),
        "{crossing} of {n} at the crossing"
    );
    assert!(
        (0.1..=0.3).contains(&share(stopped)),
        "{stopped} of {n} at a standstill"
    );
    assert!(
        stopped_in_intersection > 0,
        "no standstill in the intersection"
    );

    // with both shares at zero, KeepLane starts moving and before the intersection
    // or after it, as before
    let mut env = keep_lane_env(0.0, 0.0);
    for seed in 0..n {
        env.reset(seed).unwrap();
        let w = env.world();
        assert!(!w.ap(Ap::InIntersection), "seed {seed}");
        assert!(w.ego().v > 0.0, "seed {seed}");
    }
}

#[test]
fn the_programmed_keep_lane_drives_off_from_a_standstill_and_a_braking_one_fails() {
    let mut env = keep_lane_env(0.5, 1.0);
    let programmed =
        ProgrammedLowLevel::new(OptionKind::KeepLane, OptionParams::default().programmed);
    let brake = Fixed(Action {
        acc: -2.0,
        psi_dot: 0.0,
    });
    let (mut ok, mut braking_ok) = (0u64, 0u64);
    let n = 50;
    for seed in 0..n {
        ok += u64::from(
            run_option_episode(&mut env, &programmed, seed)
                .unwrap()
                .success,
        );
        let end = run_option_episode(&mut env, &brake, seed).unwrap();
        braking_ok += u64::from(end.success);
        assert!(
            matches!(end.termination, Some(Termination::AdditionalLtl(ref p)) if p == "keep_moving"),
            "seed {seed}: {:?}",
            end.termination
        );
    }
    assert!(ok >= n * 9 / 10, "programmed KeepLane: {ok} of {n}");
    assert_eq!(braking_ok, 0);
}

#[test]
fn follow_succeeds_at_its_timeout_only_slow_enough_to_stop_behind_its_leader() {
    let params = OptionParams::default();
    let mut env = OptionEnv::new(
        OptionKind::Follow,
        Scenario::default(),
        params.clone(),
        true,
    )
    .unwrap();
    let programmed = ProgrammedLowLevel::new(OptionKind::Follow, params.programmed.clone());
    let throttle = Fixed(Action {
        acc: 2.0,
        psi_dot: 0.0,
    });
    let (mut ok, mut throttle_ok, mut throttle_fast) = (0u64, 0u64, 0u64);
    let n = 100;
    for seed in 0..n {
        ok += u64::from(
            run_option_episode(&mut env, &programmed, seed)
                .unwrap()
                .success,
        );
        let end = run_option_episode(&mut env, &throttle, seed).unwrap();
        if end.success && end.termination == Some(Termination::Success) {
            throttle_ok += 1;
            // every success at the timeout (not at the stop region's approach,
            // Follow's own end) leaves a stoppable gap
            let w = env.world();
            let at_the_stop = w.ap(Ap::InStopRegion) || w.ap(Ap::CloseToStopRegion);
            if let (Some((_, leader)), false) = (w.ego_leader(), at_the_stop) {
                let sc = w.scenario();
                let f = &sc.drivers.ego.follower;
                assert!(w.ego().v <= safe_speed_behind(leader, f, &sc.vehicle));
            }
        } else if end.termination == Some(Termination::Timeout) {
            // centred, moving and not too close, yet no success: too fast to stop
            let w = env.world();
            let kept =
                w.ap(Ap::LaneChangeDone) && !w.ap(Ap::StoppedNow) && !w.ap(Ap::VehAheadTooClose);
            throttle_fast += u64::from(kept);
        }
    }
    assert!(ok >= n * 9 / 10, "programmed Follow: {ok} of {n}");
    assert!(
        throttle_fast >= n / 10,
        "full throttle: {throttle_ok} successes, {throttle_fast} ends too fast, of {n}"
    );
}

#[test]
fn off_centre_starts_are_off_by_up_to_their_bounds_and_the_programmed_policy_recovers() {
    let n = 200;
    let mut params = OptionParams::default();
    params.starts.off_centre = 0.5;
    params.starts.keep_lane_crossing = 0.0;
    let (d, h) = (
        params.starts.off_centre_offset,
        params.starts.off_centre_heading,
    );
    let programmed = ProgrammedLowLevel::new(OptionKind::KeepLane, params.programmed.clone());
    let mut env = OptionEnv::new(OptionKind::KeepLane, Scenario::default(), params, true).unwrap();
    let (mut off, mut successes, mut failures) = (0, 0, Vec::new());
    for seed in 0..n {
        env.reset(seed).unwrap();
        let (nearest, theta, psi) = {
            let w = env.world();
            let (road, ego) = (w.road(), w.ego());
            let nearest = [Lane::Left, Lane::Right]
                .map(|lane| (ego.y - road.lane_centre(lane)).abs())
                .into_iter()
                .fold(f64::INFINITY, f64::min);
            (nearest, ego.theta, ego.psi)
        };
        assert!(nearest <= d + 1e-9, "seed {seed}: {nearest} m off");
        assert!(
            theta.abs() <= h + 1e-9 && psi.abs() <= h + 1e-9,
            "seed {seed}"
        );
        if nearest > 1e-6 || theta != 0.0 {
            off += 1;
            // the programmed KeepLane brings such a start back within the tolerances
            let end = run_option_episode(&mut env, &programmed, seed).unwrap();
            match end.termination {
                // its success, or the road's end reached on the way
                Some(Termination::Success)
                | Some(Termination::EpisodeEnded(wisemove_worlds::OutcomeKind::Success)) => {
                    successes += 1
                }
                other => failures.push((seed, other)),
            }
        }
    }
    let share = f64::from(off) / n as f64;
    assert!((0.35..=0.65).contains(&share), "{off} of {n} off-centre");
    assert!(
        f64::from(successes) >= 0.97 * f64::from(off),
        "the programmed KeepLane recovered {successes} of {off} off-centre starts: {failures:?}"
    );
}

#[test]
fn wait_starts_short_of_the_line_and_the_programmed_wait_moves_up_to_it_first() {
    let n = 120;
    let mut params = OptionParams::default();
    params.starts.wait_short_of_line = 0.5;
    let programmed = ProgrammedLowLevel::new(OptionKind::Wait, params.programmed.clone());
    let mut env = OptionEnv::new(OptionKind::Wait, Scenario::default(), params, true).unwrap();
    let sc = Scenario::default();
    let stop_margin = sc.drivers.ego.follower.stop_margin;
    let (mut short, mut successes, mut moved_up) = (0, 0, 0);
    for seed in 0..n {
        env.reset(seed).unwrap();
        let (to_line, before) = {
            let w = env.world();
            // every Wait start is stopped in the stop region, lawfully
            assert!(w.ap(Ap::HasStoppedInStopRegion), "seed {seed}");
            assert!(
                w.ap(Ap::StoppedNow) && w.ap(Ap::InStopRegion),
                "seed {seed}"
            );
            (w.distance_to_intersection(), w.step_count())
        };
        if to_line > stop_margin + 1.0 {
            short += 1;
            // the programmed Wait moves up to the line while it must wait: it stands
            // within a metre of its stop point at some step before it enters (unless
            // it may go at once)
            let mut closest = f64::INFINITY;
            let mut k = before;
            let end = loop {
                let w = env.world();
                if !w.ap(Ap::InIntersection) && w.ap(Ap::StoppedNow) {
                    closest = closest.min(w.distance_to_intersection() - stop_margin);
                }
                let obs = [0.0; wisemove_options::OPTION_OBS_LEN];
                let action = programmed.act(env.world(), &obs);
                let s = env.step(action).unwrap();
                k += 1;
                if let Some(t) = s.termination {
                    break t;
                }
                assert!(k < before + 1000);
            };
            if end == Termination::Success {
                successes += 1;
                moved_up += u32::from(closest < 1.0);
            }
        }
    }
    let share = f64::from(short) / n as f64;
    assert!(
        (0.15..=0.5).contains(&share),
        "{short} of {n} short of the line"
    );
    assert!(successes * 10 >= short * 9, "{successes} of {short}");
    assert!(
        moved_up * 2 >= successes,
        "{moved_up} of {successes} moved up"
    );
}

#[test]
fn swerving_crossing_starts_are_turned_and_the_programmed_keep_lane_stays_on_the_road() {
    let n = 100;
    let mut params = OptionParams::default();
    params.starts.keep_lane_crossing = 1.0;
    params.starts.keep_lane_standstill = 0.0;
    params.starts.keep_lane_crossing_swerve = 1.0;
    let programmed = ProgrammedLowLevel::new(OptionKind::KeepLane, params.programmed.clone());
    let mut env = OptionEnv::new(OptionKind::KeepLane, Scenario::default(), params, true).unwrap();
    let (mut turned, mut worst, mut off_road) = (0, 0.0f64, Vec::new());
    for seed in 0..n {
        env.reset(seed).unwrap();
        let theta = env.world().ego().theta.abs();
        worst = worst.max(theta);
        turned += u32::from(theta > 0.05);
        let end = run_option_episode(&mut env, &programmed, seed).unwrap();
        if matches!(end.termination, Some(Termination::RuleViolated { .. })) {
            off_road.push((seed, end.termination.clone()));
        }
    }
    // beyond the parallel tolerance in a good share, within what a hand-over shows
    assert!(
        turned * 10 >= n as u32,
        "{turned} of {n} turned past 0.05 rad"
    );
    assert!(worst < 0.5, "turned by {worst} rad");
    // recoverable: the programmed KeepLane keeps to the road and the rules
    assert!(off_road.len() <= 2, "rules broken on seeds {off_road:?}");
}
