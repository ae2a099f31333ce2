//! The `two_way_stop` world's floors (docs/benchmark.md, on fewer episodes): the
//! shipped programmed hierarchy crosses, and bad high levels, KeepLane alone and a
//! hierarchy without Wait (an ego that does not wait for a gap) fail.

use std::collections::BTreeMap;
use std::path::PathBuf;

use wisemove_options::config::{OptionEntries, OptionEntry};
use wisemove_options::{
    run_hierarchy_episode, Hierarchy, HierarchyConfig, OptionKind, OptionsSpec, PolicyRef,
};
use wisemove_worlds::{World, WorldKind};

fn shipped() -> HierarchyConfig {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs/two_way_stop/programmed.json");
    HierarchyConfig::load(&path).unwrap()
}

/// Success, violation and collision shares of `n` episodes (seeds 0..n).
fn shares(config: &HierarchyConfig, n: u64) -> BTreeMap<&'static str, f64> {
    let h = Hierarchy::build(config).unwrap();
    let scenario = config.scenario.clone();
    assert_eq!(scenario.world, WorldKind::TwoWayStop);
    let mut world = World::new(scenario).unwrap();
    let mut counts = BTreeMap::new();
    for seed in 0..n {
        let r = run_hierarchy_episode(&h, &mut world, seed, false).unwrap();
        *counts.entry(r.outcome.kind().as_str()).or_insert(0.0) += 1.0 / n as f64;
    }
    counts
}

#[test]
fn the_shipped_hierarchy_names_the_world_and_its_specification() {
    let config = shipped();
    let spec = config.options_spec().clone();
    assert_eq!(&spec, OptionsSpec::standard_for(WorldKind::TwoWayStop));
    let wait = spec
        .formulas()
        .into_iter()
        .find(|(field, _)| field == "options.Wait.precondition")
        .unwrap();
    assert!(wait.1.contains("gap_is_safe"), "{wait:?}");
    // a hierarchy on that world without a spec gets the world's shipped one
    let mut bare = config.clone();
    bare.spec = None;
    assert_eq!(
        bare.options_spec(),
        OptionsSpec::standard_for(WorldKind::TwoWayStop)
    );
}

#[test]
fn floors_of_the_two_way_stop() {
    let n = 300;
    let programmed = shares(&shipped(), n);
    eprintln!("programmed: {programmed:?}");
    // the floor is 98 % over 1000 episodes
    assert!(programmed["success"] >= 0.975, "{programmed:?}");
    assert!(!programmed.contains_key("collision"), "{programmed:?}");

    let mut random = shipped();
    random.high_level.policy = PolicyRef::Random;
    let random = shares(&random, n);
    eprintln!("random high level: {random:?}");
    assert!(random["success"] <= 0.5, "{random:?}");
    assert!(
        random["success"] >= 0.1,
        "a baseline, not hopeless: {random:?}"
    );

    let mut keep_lane = shipped();
    keep_lane.options = OptionEntries {
        KeepLane: Some(OptionEntry {
            policy: PolicyRef::Programmed,
        }),
        ..OptionEntries::default()
    };
    let keep_lane = shares(&keep_lane, n);
    eprintln!("KeepLane alone: {keep_lane:?}");
    assert!(
        keep_lane.get("success").copied().unwrap_or(0.0) <= 0.05,
        "{keep_lane:?}"
    );

    let mut no_wait = shipped();
    *no_wait.options.slot_mut(OptionKind::Wait) = None;
    let no_wait = shares(&no_wait, n);
    eprintln!("without Wait: {no_wait:?}");
    assert!(no_wait["success"] <= 0.6, "{no_wait:?}");
    assert!(
        no_wait["violation"] >= 0.3,
        "entering without a gap is a violation: {no_wait:?}"
    );
}

#[test]
fn the_shipped_learned_hierarchy_loads_and_crosses() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/two_way_stop/learned.json");
    let mut config = HierarchyConfig::load(&path).unwrap();
    // the high level's own choices (MCTS is the planning crate's)
    config.planner = wisemove_options::PlannerConfig::None;
    let got = shares(&config, 100);
    eprintln!("learned, no MCTS: {got:?}");
    // 93.0 % on these seeds when it was shipped (docs/results.md)
    assert!(got["success"] >= 0.9, "{got:?}");
}
