//! The paper-shaped variant of the options (`configs/paper/`): its KeepLane is
//! completed only by reaching the road's end, from starts where standing still is
//! safe, so that waiting is a real choice that never completes it.

use std::path::Path;

use wisemove_options::{
    run_option_episode, LowLevelPolicy, OptionEnv, OptionKind, OptionLibrary, OptionParams,
    OptionsSpec, ProgrammedLowLevel, RandomLowLevel, Termination,
};
use wisemove_worlds::{Action, Scenario, World};

fn configs() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper")
}

fn variant(additional_ltl: bool) -> (OptionLibrary, OptionParams) {
    let spec = OptionsSpec::load(&configs().join("options.json")).unwrap();
    let text = std::fs::read_to_string(configs().join("params.json")).unwrap();
    let params = OptionParams::from_json(&text).unwrap();
    (
        OptionLibrary::with_spec(spec, params.clone(), additional_ltl).unwrap(),
        params,
    )
}

/// Holds the car still: full braking, wheels straight.
struct StandStill;

impl LowLevelPolicy for StandStill {
    fn act(&self, world: &World, _obs: &[f32]) -> Action {
        Action {
            acc: -world.scenario().vehicle.max_braking,
            psi_dot: 0.0,
        }
    }
}

#[test]
fn waiting_is_safe_and_never_completes_the_paper_keep_lane_and_driving_does() {
    const EPISODES: u64 = 100;
    let (library, params) = variant(false);
    let mut env =
        OptionEnv::with_library(OptionKind::KeepLane, Scenario::default(), library).unwrap();
    let (mut timeouts, mut collided, mut standstill_starts) = (0, 0, 0);
    for seed in 0..EPISODES {
        env.reset(seed).unwrap();
        standstill_starts += u32::from(env.world().ego().v == 0.0);
        let end = run_option_episode(&mut env, &StandStill, seed).unwrap();
        assert!(
            !end.success,
            "seed {seed}: standing still completed KeepLane"
        );
        collided += u32::from(end.collided);
        timeouts += u32::from(end.termination == Some(Termination::Timeout));
    }
    // the horizon is long (the variant's timeout), the starts past the
    // intersection, where nothing crosses the ego's lane: standing still ends on
    // the timeout, never in a collision
    assert!(params.timeouts.keep_lane >= 50);
    assert_eq!(collided, 0);
    assert!(timeouts >= 95, "{timeouts} of {EPISODES} timeouts");
    assert!(
        standstill_starts == EPISODES as u32,
        "{standstill_starts} standstill starts"
    );
    // the programmed KeepLane drives there
    let programmed = ProgrammedLowLevel::new(OptionKind::KeepLane, params.programmed.clone());
    let mut done = 0;
    for seed in 0..EPISODES {
        done += u32::from(
            run_option_episode(&mut env, &programmed, seed)
                .unwrap()
                .success,
        );
    }
    // and a random policy mostly does not (the road, the lane, the speed limit)
    let mut random_done = 0;
    for seed in 0..EPISODES {
        let end = run_option_episode(&mut env, &RandomLowLevel { seed: 7 }, seed).unwrap();
        random_done += u32::from(end.success);
    }
    eprintln!(
        "paper KeepLane: standing still {timeouts} timeouts, {collided} collisions; \
         programmed {done}, random {random_done} of {EPISODES} completed"
    );
    assert!(
        done >= 90,
        "programmed KeepLane completed {done} of {EPISODES}"
    );
    assert!(random_done <= 30, "random KeepLane completed {random_done}");
}

#[test]
fn with_its_liveness_property_waiting_ends_the_paper_keep_lane_at_once() {
    let (library, params) = variant(true);
    let mut env =
        OptionEnv::with_library(OptionKind::KeepLane, Scenario::default(), library).unwrap();
    let mut ended_by_liveness = 0;
    for seed in 0..50 {
        let end = run_option_episode(&mut env, &StandStill, seed).unwrap();
        if let Some(Termination::AdditionalLtl(name)) = &end.termination {
            assert_eq!(name, "keep_moving");
            ended_by_liveness += 1;
            assert!(end.reward <= params.rewards.additional_ltl);
        }
    }
    assert!(ended_by_liveness >= 45, "{ended_by_liveness} of 50");
}
