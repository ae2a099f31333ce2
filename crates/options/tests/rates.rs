//! Success rates: the programmed hierarchy on whole episodes, and each option's
//! programmed policy (high) against a random one (low) in its own environment.

use std::collections::BTreeMap;

use wisemove_options::config::{OptionEntries, OptionEntry};
use wisemove_options::{
    run_hierarchy_episode, run_option_episode, Hierarchy, HierarchyConfig, LowLevelPolicy,
    OptionEnv, OptionKind, OptionParams, PolicyRef, ProgrammedLowLevel, RandomLowLevel,
};
use wisemove_worlds::{OutcomeKind, Scenario, World};

fn option_rate(
    kind: OptionKind,
    policy: &dyn LowLevelPolicy,
    episodes: u64,
) -> (f64, BTreeMap<String, u32>) {
    let mut env = OptionEnv::new(kind, Scenario::default(), OptionParams::default(), true).unwrap();
    let mut ok = 0;
    let mut why = BTreeMap::new();
    for seed in 0..episodes {
        let s = run_option_episode(&mut env, policy, seed).unwrap();
        ok += u64::from(s.success);
        let described = s.termination.unwrap().describe(env.world());
        *why.entry(described).or_insert(0) += 1;
    }
    (ok as f64 / episodes as f64, why)
}

#[test]
fn programmed_policies_succeed_in_their_environments_and_random_ones_do_not() {
    let mut results = Vec::new();
    for kind in OptionKind::ALL {
        let programmed = ProgrammedLowLevel::new(kind, OptionParams::default().programmed);
        let (p, why) = option_rate(kind, &programmed, 200);
        let (r, rwhy) = option_rate(kind, &RandomLowLevel { seed: 1 }, 200);
        eprintln!("{kind}: programmed {p:.3} {why:?}\n   random {r:.3} {rwhy:?}");
        results.push((kind, p, r, why, rwhy));
    }
    for (kind, p, r, why, rwhy) in results {
        assert!(p >= 0.9, "{kind}: programmed success {p}: {why:?}");
        assert!(
            r <= 0.55 && r + 0.4 <= p,
            "{kind}: random success {r}: {rwhy:?}"
        );
    }
}

/// Outcome counts of `n` episodes (seeds 0..n) of `config`, and the reasons of the
/// failures.
fn hierarchy_outcomes(
    config: &HierarchyConfig,
    n: u64,
) -> (BTreeMap<&'static str, u32>, Vec<String>) {
    let h = Hierarchy::build(config).unwrap();
    let mut world = World::new(config.scenario.clone()).unwrap();
    let mut counts = BTreeMap::new();
    let mut reasons = Vec::new();
    for seed in 0..n {
        let r = run_hierarchy_episode(&h, &mut world, seed, false).unwrap();
        *counts.entry(r.outcome.kind().as_str()).or_insert(0) += 1;
        if r.outcome.kind() != OutcomeKind::Success {
            reasons.push(format!("{seed}: {}", r.outcome.reason));
        }
    }
    (counts, reasons)
}

fn share(counts: &BTreeMap<&'static str, u32>, kind: &str, n: u64) -> f64 {
    f64::from(counts.get(kind).copied().unwrap_or(0)) / n as f64
}

#[test]
fn the_programmed_hierarchy_crosses_safely() {
    let n = 400;
    let (counts, reasons) = hierarchy_outcomes(&HierarchyConfig::programmed(), n);
    eprintln!("{counts:?}\n{reasons:?}");
    // the floor is 99 % over 1000 episodes (docs/benchmark.md); 400 leave some slack
    assert!(
        share(&counts, "success", n) >= 0.985,
        "{counts:?} {reasons:?}"
    );
    // it follows the rules: its failures are crossings hit by aggressive traffic
    assert_eq!(counts.get("violation"), None, "{reasons:?}");
}

#[test]
fn bad_high_levels_fail_on_this_world() {
    let n = 300;
    let mut random = HierarchyConfig::programmed();
    random.high_level.policy = PolicyRef::Random;
    let (counts, _) = hierarchy_outcomes(&random, n);
    eprintln!("random high level: {counts:?}");
    assert!(share(&counts, "success", n) <= 0.6, "{counts:?}");
    assert!(
        share(&counts, "success", n) >= 0.1,
        "random is a baseline, not hopeless: {counts:?}"
    );

    let mut keep_lane = HierarchyConfig::programmed();
    keep_lane.options = OptionEntries {
        KeepLane: Some(OptionEntry {
            policy: PolicyRef::Programmed,
        }),
        ..OptionEntries::default()
    };
    let (counts, _) = hierarchy_outcomes(&keep_lane, n);
    eprintln!("KeepLane alone: {counts:?}");
    assert!(share(&counts, "success", n) <= 0.05, "{counts:?}");
}

#[test]
fn every_option_removed_costs_success() {
    let n = 200;
    let (full, _) = hierarchy_outcomes(&HierarchyConfig::programmed(), n);
    for kind in [OptionKind::Stop, OptionKind::Wait, OptionKind::Follow] {
        let mut config = HierarchyConfig::programmed();
        *config.options.slot_mut(kind) = None;
        let (counts, _) = hierarchy_outcomes(&config, n);
        eprintln!("without {kind}: {counts:?}");
        assert!(
            share(&counts, "success", n) + 0.1 <= share(&full, "success", n),
            "without {kind}: {counts:?}, with all: {full:?}"
        );
    }
}
