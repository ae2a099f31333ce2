//! The per-step cost against the verdicts: on 1000 seeded episodes of each world
//! (a programmed and a random ego), `Info::cost` is, on every step, the weighted
//! count of the traffic rules whose verdict became FALSE on it plus a collision,
//! and an episode's sum is the weighted count of the rules FALSE at its end plus a
//! collision; under `terminate_on: collision` only collisions end an episode.

use wisemove_worlds::episode::{EgoDriver, EgoDriverKind};
use wisemove_worlds::{OutcomeKind, Scenario, TerminateOn, World, WorldKind};

const EPISODES: u64 = 1000;

/// Plays `episodes` seeded episodes on `scenario`, checks every step's cost
/// against the verdicts; returns (episodes with a rule violated, total cost,
/// episodes that went on after a rule was violated).
fn check_costs(scenario: &Scenario, ego: EgoDriverKind, episodes: u64) -> (u64, f64, u64) {
    let weights: Vec<f64> = scenario.rules.properties.iter().map(|p| p.cost).collect();
    let mut world = World::new(scenario.clone()).unwrap();
    let (mut violating, mut total, mut went_on) = (0, 0.0, 0);
    for seed in 0..episodes {
        world.reset(seed);
        let mut driver = EgoDriver::new(ego, seed);
        let mut previous = wisemove_worlds::VerdictBits::of(world.rules()).false_bits;
        let mut episode_cost = 0.0;
        let mut after_violation = false;
        while !world.is_over() {
            let action = driver.act(&world);
            let step = world.step(action).unwrap();
            let now = step.info.verdicts.false_bits;
            let newly_false = now & !previous;
            let collided = step
                .info
                .outcome
                .as_ref()
                .is_some_and(|o| o.kind() == OutcomeKind::Collision);
            let expected: f64 = (0..weights.len())
                .filter(|&i| newly_false >> i & 1 == 1)
                .map(|i| weights[i])
                .sum::<f64>()
                + if collided {
                    scenario.costs.collision
                } else {
                    0.0
                };
            assert!(
                (step.info.cost - expected).abs() < 1e-12,
                "seed {seed} step {}: cost {} but the verdicts say {expected}",
                step.info.step,
                step.info.cost
            );
            after_violation |= previous != 0 && !step.terminated;
            previous = now;
            episode_cost += step.info.cost;
        }
        let from_verdicts: f64 = (0..weights.len())
            .filter(|&i| previous >> i & 1 == 1)
            .map(|i| weights[i])
            .sum::<f64>()
            + match world.outcome().map(|o| o.kind()) {
                Some(OutcomeKind::Collision) => scenario.costs.collision,
                _ => 0.0,
            };
        assert!(
            (episode_cost - from_verdicts).abs() < 1e-9,
            "seed {seed}: the episode cost {episode_cost} but the verdicts say {from_verdicts}"
        );
        if scenario.terminate_on == TerminateOn::Collision {
            assert_ne!(world.outcome().unwrap().kind(), OutcomeKind::Violation);
        }
        violating += u64::from(previous != 0);
        went_on += u64::from(after_violation);
        total += episode_cost;
    }
    (violating, total, went_on)
}

#[test]
fn the_cost_of_every_step_is_the_violations_the_verdicts_record() {
    for world in WorldKind::ALL {
        let scenario = Scenario::for_world(world);
        for ego in [EgoDriverKind::Programmed, EgoDriverKind::Random] {
            let (violating, total, went_on) = check_costs(&scenario, ego, EPISODES);
            // the default semantics: a violation ends the episode
            assert_eq!(went_on, 0, "{world} {ego}");
            if ego == EgoDriverKind::Random {
                assert!(
                    violating > 100,
                    "{world}: only {violating} violating episodes"
                );
                assert!(total >= violating as f64, "{world}");
            }
        }
    }
}

#[test]
fn weights_and_terminate_on_collision_change_the_cost_not_its_account() {
    for world in WorldKind::ALL {
        let mut scenario = Scenario::for_world(world);
        for (i, p) in scenario.rules.properties.iter_mut().enumerate() {
            p.cost = 0.5 + i as f64;
        }
        scenario.costs.collision = 2.5;
        check_costs(&scenario, EgoDriverKind::Random, EPISODES / 4);
        scenario.terminate_on = TerminateOn::Collision;
        let (violating, _, went_on) = check_costs(&scenario, EgoDriverKind::Random, EPISODES / 4);
        assert!(
            went_on > 0 && violating > 0,
            "{world}: {went_on} {violating}"
        );
    }
}

#[test]
fn bad_cost_weights_and_terminate_on_are_refused_naming_the_field() {
    let err = Scenario::from_json(r#"{"terminate_on": "never"}"#)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("terminate_on") && err.contains("collision"),
        "{err}"
    );
    let err = Scenario::from_json(r#"{"costs": {"collision": -1}}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("costs.collision"), "{err}");
    let err = Scenario::from_json(
        r#"{"rules": {"properties": [{"name": "r", "formula": "G(on_route)", "cost": -0.5}]}}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("rules.properties[0]") && err.contains("cost"),
        "{err}"
    );
    let s = Scenario::from_json(r#"{"terminate_on": "collision"}"#).unwrap();
    assert_eq!(s.terminate_on, TerminateOn::Collision);
    // the defaults are not written, so a default scenario's JSON is unchanged
    let json = serde_json::to_string(&Scenario::default()).unwrap();
    assert!(!json.contains("terminate_on") && !json.contains("costs") && !json.contains("cost"));
}
