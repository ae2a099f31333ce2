//! The costs of the option and high-level environments against the verdicts and
//! against what `evaluate` reports.

use wisemove_experiments::driving::HighLevelEnv;
use wisemove_experiments::evaluate::{evaluate_hierarchy, EvalPlan};
use wisemove_options::{
    Hierarchy, HierarchyConfig, OptionEnv, OptionKind, OptionParams, RandomLowLevel,
};
use wisemove_rl::{DiscreteEnv, NoProgress};
use wisemove_worlds::{OutcomeKind, Scenario, TerminateOn, WorldKind, OBSERVATION_LEN};

/// The high-level environment's episode costs, summed over `episodes` seeds with
/// the hierarchy's own high-level choices, equal the violations `evaluate`
/// reports on the same seeds (every weight 1), and its per-episode mean.
#[test]
fn high_level_costs_sum_to_the_violations_evaluate_reports() {
    for world in WorldKind::ALL {
        let config = HierarchyConfig::programmed_on(world);
        let scenario = Scenario::for_world(world);
        let episodes = 300;
        let report = evaluate_hierarchy(
            &Hierarchy::build(&config).unwrap(),
            &scenario,
            &EvalPlan::new(episodes, 0, 2),
            &NoProgress,
        )
        .unwrap();
        let mut env = HighLevelEnv::new(Hierarchy::build(&config).unwrap(), scenario).unwrap();
        let mut obs = [0.0f32; OBSERVATION_LEN];
        let mut total = 0.0f64;
        for seed in 0..episodes {
            env.reset(seed, &mut obs).unwrap();
            loop {
                let available = env.hierarchy().available(env.world());
                let kind = env.hierarchy().high.choose(env.world(), available, &obs);
                let step = env.step(kind.index(), &mut obs).unwrap();
                assert!(step.cost >= 0.0);
                total += f64::from(step.cost);
                if step.done() {
                    break;
                }
            }
        }
        let counted: u64 = report.costs.violations.values().sum();
        assert!(counted > 0, "{world}: no violation in {episodes} episodes");
        assert_eq!(total.round() as u64, counted, "{world}: {:?}", report.costs);
        let mean = total / episodes as f64;
        assert!(
            (report.costs.per_episode - mean).abs() < 1e-9,
            "{world}: {} vs {mean}",
            report.costs.per_episode
        );
    }
}

/// An option environment's step cost is the world's plus its additional
/// properties that became FALSE on the step; with `terminate_on: collision` an
/// additional property's violation no longer ends the option.
#[test]
fn option_costs_add_the_additional_properties_to_the_world() {
    for terminate_on in TerminateOn::ALL {
        let scenario = Scenario {
            terminate_on,
            ..Scenario::default()
        };
        let mut env = OptionEnv::new(
            OptionKind::KeepLane,
            scenario,
            OptionParams::default(),
            true,
        )
        .unwrap();
        let names = env.property_names();
        assert!(!names.is_empty());
        let policy = RandomLowLevel { seed: 7 };
        let (mut additional, mut went_on) = (0u32, 0u32);
        for seed in 0..300 {
            let mut obs = env.reset(seed).unwrap();
            let mut violated_before = 0u64;
            loop {
                let action = wisemove_options::LowLevelPolicy::act(&policy, env.world(), &obs);
                let s = env.step(action).unwrap();
                let world_cost = env.world().cost_of(s.rules_fired, s.collided);
                let own: f64 = (0..names.len())
                    .filter(|&i| s.additional_fired >> i & 1 == 1)
                    .map(|i| env.property_costs()[i])
                    .sum();
                assert!((s.cost - world_cost - own).abs() < 1e-12, "seed {seed}");
                additional += s.additional_fired.count_ones();
                if violated_before != 0 && s.termination.is_none() {
                    went_on += 1;
                }
                if terminate_on == TerminateOn::Collision {
                    assert!(!matches!(
                        s.termination,
                        Some(wisemove_options::Termination::AdditionalLtl(_))
                            | Some(wisemove_options::Termination::RuleViolated { .. })
                    ));
                    if let Some(o) = env.world().outcome() {
                        assert_ne!(o.kind(), OutcomeKind::Violation);
                    }
                }
                violated_before = s.violated;
                if s.termination.is_some() {
                    break;
                }
                obs = s.obs;
            }
        }
        assert!(additional > 0, "{terminate_on}: no additional violation");
        match terminate_on {
            TerminateOn::Violation => assert_eq!(went_on, 0),
            TerminateOn::Collision => assert!(went_on > 0),
        }
    }
}

/// An option evaluation's violations by rule, collision and property sum to its
/// episodes' costs (every weight 1), and match the additional properties'
/// violation rates it reports.
#[test]
fn option_evaluation_costs_sum_to_its_violations() {
    use wisemove_experiments::evaluate::evaluate_option_with;
    use wisemove_options::OptionLibrary;
    for kind in [OptionKind::KeepLane, OptionKind::Stop] {
        let library = OptionLibrary::new(OptionParams::default(), true).unwrap();
        let episodes = 200;
        let report = evaluate_option_with(
            kind,
            &RandomLowLevel { seed: 3 },
            &Scenario::default(),
            &library,
            &EvalPlan::new(episodes, 0, 2),
            &NoProgress,
        )
        .unwrap();
        let counted: u64 = report.costs.violations.values().sum();
        assert!(counted > 0, "{kind}");
        assert!(
            (report.costs.per_episode * episodes as f64 - counted as f64).abs() < 1e-6,
            "{kind}: {:?}",
            report.costs
        );
        for (name, pct) in &report.additional_ltl_violations {
            let n = report.costs.violations[name];
            assert!(
                (n as f64 * 100.0 / episodes as f64 - pct).abs() < 1e-9,
                "{kind} {name}"
            );
        }
    }
}
