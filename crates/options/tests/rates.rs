//! Success rates: the programmed hierarchy on whole episodes, and each option's
//! programmed policy (high) against a random one (low) in its own environment.

use std::collections::BTreeMap;

use wisemove_options::{
    run_hierarchy_episode, run_option_episode, Hierarchy, HierarchyConfig, LowLevelPolicy,
    OptionEnv, OptionKind, OptionParams, ProgrammedLowLevel, RandomLowLevel,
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
        *why.entry(s.termination.unwrap().to_string()).or_insert(0) += 1;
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

#[test]
fn the_programmed_hierarchy_crosses_safely() {
    let config = HierarchyConfig::programmed();
    let h = Hierarchy::programmed(&config).unwrap();
    let mut world = World::new(Scenario::default()).unwrap();
    let mut counts = BTreeMap::new();
    let mut reasons = BTreeMap::new();
    let n = 300;
    for seed in 0..n {
        let r = run_hierarchy_episode(&h, &mut world, seed, false).unwrap();
        *counts.entry(r.outcome.kind.as_str()).or_insert(0) += 1;
        if r.outcome.kind != OutcomeKind::Success {
            *reasons
                .entry(format!("{seed}: {}", r.outcome.reason))
                .or_insert(0) += 1;
        }
    }
    eprintln!("{counts:?}\n{reasons:?}");
    let success = counts.get("success").copied().unwrap_or(0);
    assert!(success as f64 >= 0.97 * n as f64, "{counts:?} {reasons:?}");
    assert_eq!(counts.get("collision"), None, "{reasons:?}");
}
