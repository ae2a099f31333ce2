//! `execute_option`: one high-level transition and its reward.

use wisemove_options::{
    execute_option, run_hierarchy_episode, Hierarchy, HierarchyConfig, OptionKind, Termination,
};
use wisemove_worlds::{OutcomeKind, World};

fn setup() -> (Hierarchy, World) {
    let config = HierarchyConfig::programmed();
    let hierarchy = Hierarchy::build(&config).unwrap();
    let world = World::new(config.scenario.clone()).unwrap();
    (hierarchy, world)
}

#[test]
fn a_plain_execution_pays_progress_and_time_only() {
    let (hierarchy, mut world) = setup();
    world.reset(7);
    let w = hierarchy.library.params().high_level_rewards.clone();
    let mut seen = 0;
    let exec = execute_option(&hierarchy, &mut world, OptionKind::KeepLane, |_, _| {
        seen += 1
    })
    .unwrap();
    assert_eq!(exec.steps, seen, "on_step runs once per world step");
    assert!(!exec.episode_over && exec.x_after > exec.x_before);
    let half = world.scenario().road.half_length;
    let expected =
        w.progress * (exec.x_after - exec.x_before) / half + w.time * f64::from(exec.steps);
    assert!((exec.reward - expected).abs() < 1e-12, "{exec:?}");
}

#[test]
fn the_last_execution_of_a_successful_episode_pays_the_goal_reward() {
    let (hierarchy, mut world) = setup();
    let seed = 3;
    let result = run_hierarchy_episode(&hierarchy, &mut world, seed, false).unwrap();
    assert_eq!(result.outcome.kind(), OutcomeKind::Success);
    // Replay the same choices with execute_option; the episode is deterministic.
    world.reset(seed);
    let w = hierarchy.library.params().high_level_rewards.clone();
    let mut last = None;
    for (kind, termination) in &result.terminations {
        let exec = execute_option(&hierarchy, &mut world, *kind, |_, _| {}).unwrap();
        assert_eq!(&exec.termination, termination);
        last = Some(exec);
    }
    let last = last.unwrap();
    assert!(last.episode_over);
    assert!(matches!(
        last.termination,
        Termination::EpisodeEnded(OutcomeKind::Success) | Termination::Success
    ));
    let half = world.scenario().road.half_length;
    let shaping =
        w.progress * (last.x_after - last.x_before) / half + w.time * f64::from(last.steps);
    assert!((last.reward - shaping - w.goal).abs() < 1e-12, "{last:?}");
}

#[test]
fn an_option_outside_the_hierarchy_or_unavailable_is_an_error() {
    let (hierarchy, mut world) = setup();
    world.reset(7);
    // At the start the ego has not stopped, so Wait's precondition is violated.
    let err = execute_option(&hierarchy, &mut world, OptionKind::Wait, |_, _| {}).unwrap_err();
    assert!(err.to_string().contains("Wait"), "{err}");
    assert_eq!(world.step_count(), 0, "nothing ran");
}

#[test]
fn a_time_limit_truncates_an_option_episode_and_a_collision_terminates_it() {
    use wisemove_options::{OptionEnv, OptionParams, ProgrammedLowLevel, Termination};
    use wisemove_worlds::{OutcomeKind, Scenario};
    // the world's step limit falls inside KeepLane's 10-step run
    let scenario = Scenario {
        max_steps: 3,
        ..Scenario::default()
    };
    let mut env = OptionEnv::new(
        OptionKind::KeepLane,
        scenario,
        OptionParams::default(),
        true,
    )
    .unwrap();
    let policy = ProgrammedLowLevel::new(OptionKind::KeepLane, OptionParams::default().programmed);
    let mut saw_world_limit = false;
    for seed in 0..20 {
        let step = wisemove_options::run_option_episode(&mut env, &policy, seed).unwrap();
        if step.termination == Some(Termination::EpisodeEnded(OutcomeKind::Timeout)) {
            assert!(step.truncated && !step.terminated, "{step:?}");
            saw_world_limit = true;
        }
    }
    assert!(saw_world_limit);
    // the option's own timeout truncates too
    let mut env = OptionEnv::new(
        OptionKind::KeepLane,
        Scenario::default(),
        OptionParams::default(),
        true,
    )
    .unwrap();
    let step = wisemove_options::run_option_episode(&mut env, &policy, 1).unwrap();
    assert!(step
        .termination
        .as_ref()
        .is_some_and(|t| t.is_success() || *t == Termination::Timeout));
    // KeepLane at full speed into a slow leader: a collision terminates
    let mut hits = 0;
    let mut env = OptionEnv::new(
        OptionKind::KeepLane,
        Scenario::default(),
        OptionParams {
            timeouts: wisemove_options::params::Timeouts {
                keep_lane: 400,
                ..Default::default()
            },
            ..OptionParams::default()
        },
        false,
    )
    .unwrap();
    for seed in 0..100 {
        let step = wisemove_options::run_option_episode(&mut env, &policy, seed).unwrap();
        if step.termination == Some(Termination::Collision) {
            assert!(step.terminated && !step.truncated);
            hits += 1;
        }
    }
    assert!(hits > 0, "KeepLane never ran into anything");
}
