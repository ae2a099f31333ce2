//! Learning on the driving tasks: tiny runs through the adapters, policy files in
//! hierarchy JSON, errors naming the entry, determinism of high-level training.

use std::path::Path;

use wisemove_experiments::driving::{HighLevelEnv, OptionContinuousEnv};
use wisemove_experiments::export::{export_ddpg_policy, export_dqn_policy};
use wisemove_options::{
    run_hierarchy_episode, Hierarchy, HierarchyConfig, OptionEnv, OptionKind, OptionParams,
};
use wisemove_rl::{train_ddpg, train_dqn, DdpgConfig, DqnConfig, NoProgress, TrainSettings};
use wisemove_worlds::{Scenario, World};

fn tiny_ddpg() -> DdpgConfig {
    DdpgConfig {
        hidden: vec![16, 16],
        batch_size: 16,
        warmup_steps: 100,
        buffer_capacity: 1_000,
        ..DdpgConfig::default()
    }
}

fn tiny_dqn() -> DqnConfig {
    DqnConfig {
        hidden: vec![16],
        batch_size: 16,
        learning_starts: 20,
        buffer_capacity: 1_000,
        epsilon_decay_steps: 50,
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
    let trained = train_ddpg(
        &mut task,
        &tiny_ddpg(),
        &opts(300, 1),
        false,
        &mut NoProgress,
    )
    .unwrap();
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
    let trained = train_ddpg(
        &mut task,
        &tiny_ddpg(),
        &opts(120, 2),
        false,
        &mut NoProgress,
    )
    .unwrap();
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
    let trained = train_dqn(
        &mut env,
        &tiny_dqn(),
        &opts(80, seed),
        false,
        &mut NoProgress,
    )
    .unwrap();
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
