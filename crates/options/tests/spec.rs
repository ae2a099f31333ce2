//! The options specification drives the options: editing the file changes what an
//! option does, without a rebuild.

use std::path::Path;

use wisemove_options::spec::STANDARD_SPEC_JSON;
use wisemove_options::{
    OptionKind, OptionLibrary, OptionParams, OptionsSpec, RunningOption, Termination,
};
use wisemove_worlds::{state_in_lane, Action, Lane, Route, Scenario, World};

/// A world with only the ego, standing in the right lane 20 m after the road's start.
fn standing_ego() -> World {
    let sc = Scenario::default();
    let mut world = World::new(sc.clone()).unwrap();
    let start = -world.road().half_length;
    let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 0.0);
    world.place(ego, &[], 0).unwrap();
    world
}

/// Runs KeepLane on a standing ego that keeps braking; how it ends.
fn keep_lane_standing(library: &OptionLibrary) -> Termination {
    let mut world = standing_ego();
    let mut run = RunningOption::start(OptionKind::KeepLane, library, &mut world).unwrap();
    let brake = Action {
        acc: -2.0,
        psi_dot: 0.0,
    };
    loop {
        if let Some(t) = run.step(&mut world, brake).unwrap().termination {
            return t;
        }
    }
}

#[test]
fn dropping_keep_lanes_liveness_from_a_copy_of_the_file_lets_a_standing_ego_run_on() {
    let standard = OptionLibrary::standard();
    assert_eq!(
        keep_lane_standing(&standard),
        Termination::AdditionalLtl("keep_moving".into())
    );
    // a researcher's copy of the shipped file, without KeepLane's keep_moving
    let mut value: serde_json::Value = serde_json::from_str(STANDARD_SPEC_JSON).unwrap();
    value["options"]["KeepLane"]["additional"]
        .as_array_mut()
        .unwrap()
        .retain(|p| p["name"] != "keep_moving");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("my-options.json");
    std::fs::write(&file, serde_json::to_string_pretty(&value).unwrap()).unwrap();
    let spec = OptionsSpec::load(&file).unwrap();
    let edited = OptionLibrary::with_spec(spec, OptionParams::default(), true).unwrap();
    // it stands to its timeout, and a standing ego is no success at the timeout
    assert_eq!(keep_lane_standing(&edited), Termination::Timeout);
}

#[test]
fn a_success_condition_written_in_the_file_decides_the_timeout() {
    // KeepLane's timeout succeeds on any state once its condition is `true`
    let mut spec = OptionsSpec::standard().clone();
    spec.options.KeepLane.additional.clear();
    spec.options.KeepLane.success_at_timeout = "true".into();
    spec.check(Path::new("edited")).unwrap();
    let lib = OptionLibrary::with_spec(spec, OptionParams::default(), true).unwrap();
    assert_eq!(keep_lane_standing(&lib), Termination::Success);
}

#[test]
fn a_property_that_does_not_terminate_pays_its_reward_and_lets_the_option_run() {
    let mut spec = OptionsSpec::standard().clone();
    let keep_moving = spec
        .options
        .KeepLane
        .additional
        .iter_mut()
        .find(|p| p.name == "keep_moving")
        .unwrap();
    keep_moving.terminates = false;
    keep_moving.reward = Some(-3.0);
    let lib = OptionLibrary::with_spec(spec, OptionParams::default(), true).unwrap();
    let mut world = standing_ego();
    let mut run = RunningOption::start(OptionKind::KeepLane, &lib, &mut world).unwrap();
    let brake = Action {
        acc: -2.0,
        psi_dot: 0.0,
    };
    let mut paid = 0;
    let end = loop {
        let step = run.step(&mut world, brake).unwrap();
        // the shaping term is small; the property's reward shows on the step it fires
        if step.reward < -2.5 {
            paid += 1;
        }
        if let Some(t) = step.termination {
            break t;
        }
    };
    assert_eq!(paid, 1, "the property fires once");
    assert_eq!(end, Termination::Timeout);
}

#[test]
fn the_verdict_profile_pays_verdicts_alone_and_the_shaped_one_adds_the_shaping() {
    let drive = |library: &OptionLibrary| -> Vec<f64> {
        let sc = Scenario::default();
        let mut world = World::new(sc.clone()).unwrap();
        let start = -world.road().half_length;
        // slower than KeepLane's reference speed: shaping costs on every step
        let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 5.0);
        world.place(ego, &[], 0).unwrap();
        let mut run = RunningOption::start(OptionKind::KeepLane, library, &mut world).unwrap();
        let coast = Action {
            acc: 0.0,
            psi_dot: 0.0,
        };
        let mut rewards = Vec::new();
        loop {
            let s = run.step(&mut world, coast).unwrap();
            rewards.push(s.reward);
            if let Some(t) = s.termination {
                assert_eq!(
                    t,
                    Termination::Success,
                    "coasting centred is a success at the timeout"
                );
                return rewards;
            }
        }
    };
    let verdict =
        drive(&OptionLibrary::standard().with_profile(wisemove_options::Profile::Verdict));
    let (last, steps) = verdict.split_last().unwrap();
    assert!(steps.iter().all(|r| *r == 0.0), "{verdict:?}");
    assert_eq!(*last, OptionParams::default().rewards.success);
    let shaped = drive(&OptionLibrary::standard());
    assert!(
        shaped[..shaped.len() - 1].iter().all(|r| *r < 0.0),
        "{shaped:?}"
    );
    // coasting centred and straight: the generic penalty has nothing to price,
    // and it pays no reference speed, so the generic run equals the verdict one
    let generic =
        drive(&OptionLibrary::standard().with_profile(wisemove_options::Profile::Generic));
    assert_eq!(generic, verdict);
    // an off-centre start pays its lane offset on every step under generic alone
    let mut params = OptionParams::default();
    params.rewards.generic.lane = 1.0;
    let library = OptionLibrary::new(params, true)
        .unwrap()
        .with_profile(wisemove_options::Profile::Generic);
    let sc = Scenario::default();
    let mut world = World::new(sc.clone()).unwrap();
    let start = -world.road().half_length;
    let mut ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 5.0);
    ego.y += 0.4;
    world.place(ego, &[], 0).unwrap();
    let mut run = RunningOption::start(OptionKind::KeepLane, &library, &mut world).unwrap();
    let coast = Action {
        acc: 0.0,
        psi_dot: 0.0,
    };
    let first = run.step(&mut world, coast).unwrap();
    let offset = (world.ego_body().cy - world.road().lane_centre(world.target_lane())).abs();
    assert!(
        (first.reward + offset / world.road().lane_width).abs() < 1e-9,
        "{} vs offset {offset}",
        first.reward
    );
}

#[test]
fn every_profile_reads_back_from_its_name_and_serde_writes_the_same() {
    use wisemove_options::Profile;
    for (p, n) in Profile::ALL.into_iter().zip(Profile::NAMES) {
        assert_eq!(p.name(), n);
        assert_eq!(Profile::from_name(n), Ok(p));
        assert_eq!(serde_json::to_string(&p).unwrap(), format!("\"{n}\""));
    }
    let e = Profile::from_name("costs").unwrap_err();
    assert!(e.contains("`costs`") && e.contains("generic"), "{e}");
    assert!(Profile::Shaped.selects_on_validation());
    assert!(!Profile::Verdict.selects_on_validation() && !Profile::Generic.selects_on_validation());
}

#[test]
fn a_generic_weight_that_is_negative_or_not_finite_is_refused_naming_it() {
    let e = OptionParams::from_json(r#"{"rewards": {"generic": {"jerk": -0.1}}}"#).unwrap_err();
    assert!(e.contains("rewards.generic.jerk"), "{e}");
    // JSON has no infinite number: one too large is refused where it stands
    let e = OptionParams::from_json(r#"{"rewards": {"generic": {"jerk": 1e999}}}"#).unwrap_err();
    assert!(e.contains("out of range") && e.contains("column"), "{e}");
    let mut params = OptionParams::default();
    params.rewards.generic.heading = f64::INFINITY;
    let e = params.validate().unwrap_err().to_string();
    assert!(e.contains("rewards.generic.heading"), "{e}");
    let e = OptionParams::from_json(r#"{"rewards": {"generic": {"speed": 1}}}"#).unwrap_err();
    assert!(e.contains("speed"), "{e}");
}

#[test]
fn a_library_refuses_an_edited_spec_naming_the_field() {
    let mut spec = OptionsSpec::standard().clone();
    spec.options.Wait.additional[2].formula = "G(target_lan)".into();
    let e = OptionLibrary::with_spec(spec, OptionParams::default(), true)
        .err()
        .expect("an unknown AP is refused");
    let text = e.to_string();
    assert!(
        text.contains("options.Wait.additional[2].formula"),
        "{text}"
    );
    let mut spec = OptionsSpec::standard().clone();
    spec.options.Stop.additional[1].name = "keep_distance".into();
    let e = OptionLibrary::with_spec(spec, OptionParams::default(), true)
        .err()
        .expect("a duplicate name is refused");
    assert!(e.to_string().contains("used twice"), "{e}");
}
