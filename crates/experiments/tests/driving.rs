//! Learning on the driving tasks: tiny runs through the adapters, policy files in
//! hierarchy JSON, errors naming the entry, determinism of high-level training.

use std::path::Path;

use wisemove_experiments::driving::{HighLevelEnv, OptionContinuousEnv};
use wisemove_experiments::export::{export_ddpg_policy, export_dqn_policy};
use wisemove_options::{
    run_hierarchy_episode, Hierarchy, HierarchyConfig, OptionEnv, OptionKind, OptionParams,
};
use wisemove_rl::{
    train_ddpg, train_dqn, DdpgConfig, DqnConfig, NoProgress, OffPolicyConfig, TrainSettings,
};
use wisemove_worlds::{Scenario, World};

fn tiny_ddpg() -> DdpgConfig {
    DdpgConfig {
        hidden: vec![16, 16],
        off_policy: OffPolicyConfig {
            batch_size: 16,
            learning_starts: 100,
            buffer_size: 1_000,
            ..DdpgConfig::default().off_policy
        },
        ..DdpgConfig::default()
    }
}

fn tiny_dqn() -> DqnConfig {
    DqnConfig {
        hidden: vec![16],
        exploration_decay_steps: 50,
        off_policy: OffPolicyConfig {
            batch_size: 16,
            learning_starts: 20,
            buffer_size: 1_000,
            ..DqnConfig::default().off_policy
        },
        ..DqnConfig::default()
    }
}

fn opts(steps: usize, seed: u64) -> TrainSettings {
    TrainSettings {
        total_steps: steps,
        seed,
        ..TrainSettings::default()
    }
}

fn stop_task() -> OptionContinuousEnv {
    OptionContinuousEnv::new(
        OptionEnv::new(
            OptionKind::Stop,
            Scenario::default(),
            OptionParams::default(),
            true,
        )
        .unwrap(),
    )
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const STOP_LEARNED: &str = r#"{
  "options": {
    "KeepLane": {"policy": "programmed"},
    "Stop": {"policy": {"learned": "stop.safetensors"}},
    "Wait": {"policy": "programmed"},
    "Follow": {"policy": "programmed"},
    "ChangeLane": {"policy": "programmed"}
  },
  "high_level": {"policy": "programmed"}
}"#;

#[test]
fn a_trained_actor_round_trips_through_hierarchy_json() {
    let mut task = stop_task();
    let trained = train_ddpg(&mut task, &tiny_ddpg(), &opts(300, 1), false, &NoProgress).unwrap();
    assert_eq!(trained.steps, 300);
    assert!(!trained.metrics.episodes.is_empty());
    assert!(trained.metrics.episodes.iter().all(|e| e.success.is_some()));
    let dir = tempfile::tempdir().unwrap();
    export_ddpg_policy(
        &trained.agent,
        OptionKind::Stop,
        &dir.path().join("stop.safetensors"),
    )
    .unwrap();
    let file = write(dir.path(), "h.json", STOP_LEARNED);
    let config = HierarchyConfig::load(&file).unwrap();
    let hierarchy = Hierarchy::build(&config).unwrap();

    // the hierarchy's Stop acts as the trained actor does
    let mut env = OptionEnv::new(
        OptionKind::Stop,
        Scenario::default(),
        OptionParams::default(),
        true,
    )
    .unwrap();
    let policy = hierarchy.low[OptionKind::Stop.index()].as_deref().unwrap();
    for seed in 0..5 {
        let obs = env.reset(seed).unwrap();
        let want = trained.agent.act(&obs).unwrap(); // bounds [-1, 1]: normalised
        let got = policy.act(env.world(), &obs);
        let expect =
            wisemove_options::learned::scale_action(env.world().scenario(), [want[0], want[1]]);
        assert!((got.acc - expect.acc).abs() < 1e-5, "{got:?} vs {expect:?}");
        assert!((got.psi_dot - expect.psi_dot).abs() < 1e-5);
    }
    // and whole episodes run with it
    let mut world = World::new(Scenario::default()).unwrap();
    for seed in 0..3 {
        run_hierarchy_episode(&hierarchy, &mut world, seed, false).unwrap();
    }
}

#[test]
fn bad_weights_are_errors_naming_the_entry_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("stop.safetensors"),
        b"not a safetensors file",
    )
    .unwrap();
    let file = write(dir.path(), "h.json", STOP_LEARNED);
    let config = HierarchyConfig::load(&file).unwrap();
    let err = Hierarchy::build(&config).err().unwrap().to_string();
    assert!(
        err.contains("options.Stop.policy") && err.contains("stop.safetensors"),
        "{err}"
    );

    // a low-level policy file named as the high level
    let mut task = stop_task();
    let trained = train_ddpg(&mut task, &tiny_ddpg(), &opts(120, 2), false, &NoProgress).unwrap();
    export_ddpg_policy(
        &trained.agent,
        OptionKind::Stop,
        &dir.path().join("stop.safetensors"),
    )
    .unwrap();
    let file = write(
        dir.path(),
        "h2.json",
        r#"{"options": {"KeepLane": {"policy": "programmed"}},
            "high_level": {"policy": {"learned": "stop.safetensors"}}}"#,
    );
    let config = HierarchyConfig::load(&file).unwrap();
    let err = Hierarchy::build(&config).err().unwrap().to_string();
    assert!(
        err.contains("high_level.policy") && err.contains("expected a dqn policy"),
        "{err}"
    );
    // the Stop actor used for Wait
    let file = write(
        dir.path(),
        "h3.json",
        r#"{"options": {"Wait": {"policy": {"learned": "stop.safetensors"}}},
            "high_level": {"policy": "programmed"}}"#,
    );
    let config = HierarchyConfig::load(&file).unwrap();
    let err = Hierarchy::build(&config).err().unwrap().to_string();
    assert!(
        err.contains("options.Wait.policy") && err.contains("trained for option Stop"),
        "{err}"
    );
}

fn train_high(seed: u64) -> (Vec<f32>, wisemove_rl::metrics::Metrics, Vec<u8>) {
    let config = HierarchyConfig::programmed();
    let hierarchy = Hierarchy::build(&config).unwrap();
    let mut env = HighLevelEnv::new(hierarchy, Scenario::default()).unwrap();
    let trained = train_dqn(&mut env, &tiny_dqn(), &opts(80, seed), false, &NoProgress).unwrap();
    let obs = World::new(Scenario::default()).unwrap().reset(3);
    let q = trained.agent.q_values(obs.as_slice()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("high.safetensors");
    export_dqn_policy(&trained.agent, &path).unwrap();
    (q, trained.metrics, std::fs::read(path).unwrap())
}

#[test]
fn tiny_high_level_training_is_deterministic_and_loads_as_the_high_level() {
    let (q1, m1, bytes1) = train_high(4);
    let (q2, m2, bytes2) = train_high(4);
    assert_eq!(q1, q2);
    assert_eq!(m1, m2);
    assert_eq!(bytes1, bytes2);
    assert!(!m1.episodes.is_empty());
    let (q3, _, _) = train_high(5);
    assert_ne!(q1, q3);

    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("high.safetensors"), &bytes1).unwrap();
    let file = write(
        dir.path(),
        "h.json",
        r#"{"options": {"KeepLane": {"policy": "programmed"}, "Stop": {"policy": "programmed"},
                        "Wait": {"policy": "programmed"}, "Follow": {"policy": "programmed"},
                        "ChangeLane": {"policy": "programmed"}},
            "high_level": {"policy": {"learned": "high.safetensors"}}}"#,
    );
    let hierarchy = Hierarchy::build(&HierarchyConfig::load(&file).unwrap()).unwrap();
    let mut world = World::new(Scenario::default()).unwrap();
    world.reset(3);
    let avail = hierarchy.available(&world);
    let chosen = hierarchy
        .high
        .choose(&world, avail, world.observation().as_slice());
    assert!(avail.contains(chosen));
    let best = avail
        .iter()
        .max_by(|a, b| q1[a.index()].total_cmp(&q1[b.index()]))
        .unwrap();
    assert_eq!(q1[chosen.index()], q1[best.index()]);
    let v = hierarchy
        .high
        .value(&world, avail, world.observation().as_slice())
        .unwrap();
    assert!((v - f64::from(q1[best.index()])).abs() < 1e-5);
}

/// A tiny `train low` run of Stop with `validations` validation points.
fn low_run(
    steps: usize,
    validations: usize,
    in_hierarchy: bool,
) -> wisemove_experiments::runs::LowRun {
    wisemove_experiments::runs::LowRun {
        option: "Stop".into(),
        steps,
        additional_ltl: true,
        seed: 4,
        scenario: None,
        params: None,
        spec: None,
        profile: wisemove_options::Profile::Shaped,
        config: tiny_ddpg(),
        selection: wisemove_experiments::runs::Selection {
            validations,
            episodes: 20,
            in_hierarchy,
        },
    }
}

#[test]
fn a_low_run_keeps_its_best_validated_policy_and_resumes_without_redoing_validations() {
    use wisemove_experiments::runs::{self, SelectionRecord, SELECTION_FILE};
    let dir = tempfile::tempdir().unwrap();
    let run = low_run(1_200, 4, false);
    let summary = runs::train_low(dir.path(), &run, false, 500, &NoProgress).unwrap();
    let read = |d: &Path| -> SelectionRecord {
        serde_json::from_slice(&std::fs::read(d.join(SELECTION_FILE)).unwrap()).unwrap()
    };
    let record = read(dir.path());
    let steps: Vec<usize> = record.validations.iter().map(|v| v.step).collect();
    assert_eq!(steps, vec![300, 600, 900, 1_200]);
    // the kept policy is the best validation, the later one on a tie
    let best = record
        .validations
        .iter()
        .copied()
        .reduce(|k, v| if v.success >= k.success { v } else { k })
        .unwrap();
    assert_eq!(record.kept, Some(best));
    assert_eq!(summary.kept, Some(best));
    // the same run again gives the same bytes (validation is seeded)
    let again = tempfile::tempdir().unwrap();
    runs::train_low(again.path(), &run, false, 500, &NoProgress).unwrap();
    let policy = |d: &Path| std::fs::read(d.join(runs::POLICY_FILE)).unwrap();
    assert_eq!(policy(dir.path()), policy(again.path()));
    assert_eq!(read(again.path()), record);
    // resuming a finished run validates nothing again and keeps the same policy
    let before = policy(dir.path());
    runs::train_low(dir.path(), &run, true, 500, &NoProgress).unwrap();
    assert_eq!(read(dir.path()), record);
    assert_eq!(policy(dir.path()), before);
    // without validation the last policy is kept and no selection file is written
    let last = tempfile::tempdir().unwrap();
    let summary = runs::train_low(
        last.path(),
        &low_run(1_200, 0, false),
        false,
        500,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(summary.kept, None);
    assert!(!last.path().join(SELECTION_FILE).exists());
}

#[test]
fn validation_points_are_evenly_spaced_and_end_at_the_run_end() {
    use wisemove_experiments::runs::validation_points;
    assert_eq!(validation_points(1_000, 4), vec![250, 500, 750, 1_000]);
    assert_eq!(validation_points(1_000, 0), vec![1_000]);
    assert_eq!(validation_points(3, 10), vec![1, 2, 3]);
    assert_eq!(validation_points(1_000_000, 10).len(), 10);
}

#[test]
fn a_low_run_can_be_validated_in_the_programmed_hierarchy() {
    use wisemove_experiments::runs::{self, SelectionRecord, SELECTION_FILE};
    let dir = tempfile::tempdir().unwrap();
    let mut run = low_run(600, 2, true);
    run.selection.episodes = 4;
    let summary = runs::train_low(dir.path(), &run, false, 500, &NoProgress).unwrap();
    let record: SelectionRecord =
        serde_json::from_slice(&std::fs::read(dir.path().join(SELECTION_FILE)).unwrap()).unwrap();
    assert_eq!(record.validations.len(), 2);
    // whole episodes of 4: success rates in quarters
    for v in &record.validations {
        assert_eq!((v.success * 4.0).fract(), 0.0, "{v:?}");
    }
    assert_eq!(summary.kept, record.kept);
    assert!(record.kept.is_some());
}

/// The learner trains on the reward of the run's profile: under `verdict` every
/// episode's return is a sum of the spec's verdict rewards (here whole numbers),
/// under `shaped` the shaping term makes them fractional, and under `generic` its
/// penalty does, less than the shaping.
#[test]
fn a_low_run_trains_on_its_profiles_reward() {
    use wisemove_experiments::runs;
    use wisemove_options::Profile;
    let returns = |profile: Profile| -> Vec<f64> {
        let dir = tempfile::tempdir().unwrap();
        let mut run = low_run(600, 0, false);
        run.profile = profile;
        runs::train_low(dir.path(), &run, false, 500, &NoProgress).unwrap();
        let metrics: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("metrics.json")).unwrap())
                .unwrap();
        metrics["episodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["return"].as_f64().unwrap())
            .collect()
    };
    let whole = |r: &f64| (r - r.round()).abs() < 1e-4;
    let verdict = returns(Profile::Verdict);
    assert!(
        !verdict.is_empty() && verdict.iter().all(whole),
        "{verdict:?}"
    );
    let shaped = returns(Profile::Shaped);
    assert!(shaped.iter().any(|r| !whole(r)), "{shaped:?}");
    let generic = returns(Profile::Generic);
    assert!(generic.iter().any(|r| !whole(r)), "{generic:?}");
    assert_ne!(generic, shaped);
}
