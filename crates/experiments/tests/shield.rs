//! The runtime shield: it vetoes an option that would collide, brakes where a
//! running option would, falls back when every option is vetoed, does not peek at
//! the real world's hidden draws, and keeps evaluations independent of the number
//! of threads.

mod common;
use common::{slow_vehicle_ahead, FullThrottle};
use wisemove_experiments::evaluate::{evaluate_hierarchy_records, EvalPlan};
use wisemove_options::{
    run_hierarchy_episode_with, Decide, Hierarchy, HierarchyConfig, HighLevelPolicy, OptionKind,
    OptionMask, OptionShieldParams, PlannerConfig, Planning, ShieldConfig, OPTION_COUNT,
};
use wisemove_planning::{OptionShield, Planner};
use wisemove_rl::NoProgress;
use wisemove_worlds::{Action, OutcomeKind, PredictionModel, Scenario, World};

/// A high-level policy that prefers the options in a fixed order on the first
/// step of an episode, and Follow, then KeepLane, after it.
struct Preference(Vec<OptionKind>);

impl HighLevelPolicy for Preference {
    fn choose(&self, world: &World, available: OptionMask, _obs: &[f32]) -> OptionKind {
        let later = [OptionKind::Follow, OptionKind::KeepLane];
        let order = if world.step_count() == 0 {
            &self.0[..]
        } else {
            &later[..]
        };
        order
            .iter()
            .copied()
            .find(|k| available.contains(*k))
            .or_else(|| available.iter().next())
            .unwrap()
    }

    fn prior(&self, world: &World, available: OptionMask, obs: &[f32]) -> [f32; OPTION_COUNT] {
        let mut p = [0.0; OPTION_COUNT];
        p[self.choose(world, available, obs).index()] = 1.0;
        p
    }
}

/// The programmed hierarchy whose KeepLane drives at full throttle and whose high
/// level prefers KeepLane, then Follow, at the start.
fn reckless_hierarchy() -> Hierarchy {
    let mut h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    h.low[OptionKind::KeepLane.index()] = Some(Box::new(FullThrottle));
    h.high = Box::new(Preference(vec![OptionKind::KeepLane, OptionKind::Follow]));
    h
}

/// The default shield, with or without its action check, on the `oracle` model:
/// these scenes are built for what the true drivers do (the slow vehicle ahead
/// is a passive driver about to speed up, which a `believed` model, seeing it
/// drive steadily at 1 m/s, expects to stay slow).
fn option_shield(action: bool, max_unsafe_fraction: f64) -> OptionShieldParams {
    let defaults = OptionShieldParams::default();
    OptionShieldParams {
        max_unsafe_fraction,
        model: PredictionModel::Oracle,
        action: if action {
            defaults.action.clone()
        } else {
            None
        },
        ..defaults
    }
}

fn shielded(params: OptionShieldParams) -> Planning {
    Planning {
        planner: PlannerConfig::None,
        shield: ShieldConfig::Option(params),
    }
}

#[test]
fn the_option_shield_vetoes_the_option_that_would_collide() {
    let h = reckless_hierarchy();
    let root = slow_vehicle_ahead();
    let available = h.available(&root);
    assert!(available.contains(OptionKind::KeepLane));
    assert_eq!(root.step_count(), 0);
    // unshielded, KeepLane runs into the vehicle ahead within the shield's horizon
    let mut w = root.clone();
    while !w.is_over() && w.step_count() < OptionShieldParams::default().horizon_steps {
        wisemove_options::execute_option(&h, &mut w, OptionKind::KeepLane, |_, _| {}).unwrap();
    }
    assert_eq!(w.outcome().map(|o| o.kind()), Some(OutcomeKind::Collision));
    let mut shield = OptionShield::new(option_shield(false, 0.0), h.options()).unwrap();
    let check = shield.check(&h, &root, available).unwrap();
    assert!(check.vetoed.contains(OptionKind::KeepLane), "{check:?}");
    assert_eq!(check.unsafe_fraction[OptionKind::KeepLane.index()], 1.0);
    assert!(!check.allowed.contains(OptionKind::KeepLane));
    assert!(!check.fallback);
    // the believed model, which expects the leader to stay slow, vetoes KeepLane too
    let believed = OptionShieldParams {
        model: PredictionModel::Believed,
        ..option_shield(false, 0.0)
    };
    let mut cautious = OptionShield::new(believed, h.options()).unwrap();
    let check = cautious.check(&h, &root, available).unwrap();
    assert!(check.vetoed.contains(OptionKind::KeepLane), "{check:?}");
    // the decider chooses among the rest, and the trace records the veto
    let mut planner = Planner::new(&shielded(option_shield(false, 0.0)), h.options()).unwrap();
    planner.start_episode(5);
    let (kind, decision) = planner.decide(&h, &root, available).unwrap();
    assert_eq!(kind, OptionKind::Follow);
    let record = decision.unwrap().shield.unwrap();
    assert!(record.vetoed.contains(&"KeepLane".to_string()));
    assert!(!record.fallback);
    // a threshold of 1 vetoes nothing, so no record
    let mut lax = Planner::new(&shielded(option_shield(false, 1.0)), h.options()).unwrap();
    let (kind, decision) = lax.decide(&h, &root, available).unwrap();
    assert_eq!((kind, decision), (OptionKind::KeepLane, None));
}

#[test]
fn when_every_option_is_vetoed_the_fallback_runs() {
    let mut h = reckless_hierarchy();
    // every option drives at full throttle
    for k in OptionKind::ALL {
        h.low[k.index()] = Some(Box::new(FullThrottle));
    }
    let root = slow_vehicle_ahead();
    let available = h.available(&root);
    let params = OptionShieldParams {
        fallback: OptionKind::Stop,
        ..option_shield(false, 0.0)
    };
    let mut shield = OptionShield::new(params.clone(), h.options()).unwrap();
    let check = shield.check(&h, &root, available).unwrap();
    assert_eq!(check.vetoed, available, "{check:?}");
    assert!(check.fallback);
    assert_eq!(
        check.allowed.iter().collect::<Vec<_>>(),
        vec![OptionKind::Stop]
    );
    let mut planner = Planner::new(&shielded(params), h.options()).unwrap();
    let (kind, decision) = planner.decide(&h, &root, available).unwrap();
    assert_eq!(kind, OptionKind::Stop);
    assert!(decision.unwrap().shield.unwrap().fallback);
    // a fallback that is not available leaves the least unsafe options
    let no_stop = available.without(OptionKind::Stop);
    let check = shield.check(&h, &root, no_stop).unwrap();
    assert!(check.fallback && !check.allowed.is_empty());
    assert!(!check.allowed.contains(OptionKind::Stop));
}

#[test]
fn the_action_shield_brakes_where_the_running_option_would_collide() {
    let h = reckless_hierarchy();
    let root = slow_vehicle_ahead();
    let mut planner = Planner::new(&shielded(option_shield(true, 0.0)), h.options()).unwrap();
    planner.start_episode(9);
    let mut w = root.clone();
    let mut brakes = 0;
    let exec = wisemove_options::execute_option_guarded(
        &h,
        &mut w,
        OptionKind::KeepLane,
        |world, action| {
            let (a, replaced) = planner.guard_action(&h, world, OptionKind::KeepLane, action)?;
            brakes += u32::from(replaced);
            Ok(a)
        },
        |_, _| {},
    )
    .unwrap();
    assert!(brakes > 0);
    assert_ne!(
        w.outcome().map(|o| o.kind()),
        Some(OutcomeKind::Collision),
        "{exec:?}"
    );
    // without the action check the option's actions pass unchanged
    let mut plain = Planner::new(&shielded(option_shield(false, 0.0)), h.options()).unwrap();
    let a = Action {
        acc: 10.0,
        psi_dot: 0.0,
    };
    assert_eq!(
        plain
            .guard_action(&h, &root, OptionKind::KeepLane, a)
            .unwrap(),
        (a, false)
    );
}

#[test]
fn a_shield_check_does_not_depend_on_the_real_worlds_future_draws() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let (mut compared, mut hidden_differs) = (0, 0);
    for seed in 0..12 {
        let Some((real, twin, differs)) = common::twins_at_the_stop(&h, seed) else {
            continue;
        };
        hidden_differs += u32::from(differs);
        let available = h.available(&real);
        let params = option_shield(true, 0.0);
        let mut a = OptionShield::new(params.clone(), h.options()).unwrap();
        let mut b = OptionShield::new(params, h.options()).unwrap();
        a.seed(seed);
        b.seed(seed);
        assert_eq!(
            a.check(&h, &real, available).unwrap(),
            b.check(&h, &twin, available).unwrap(),
            "seed {seed}"
        );
        let act = Action {
            acc: 2.0,
            psi_dot: 0.0,
        };
        let kind = available.iter().next().unwrap();
        assert_eq!(
            a.guard_action(&h, &real, kind, act).unwrap(),
            b.guard_action(&h, &twin, kind, act).unwrap(),
            "seed {seed}"
        );
        compared += 1;
    }
    assert!(compared >= 6, "only {compared} episodes reached the stop");
    assert!(hidden_differs >= 3, "{hidden_differs}");
}

#[test]
fn shielded_evaluation_does_not_depend_on_jobs_and_records_its_vetoes() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let sc = Scenario::default();
    let planning = shielded(OptionShieldParams {
        copies: 2,
        ..OptionShieldParams::default()
    });
    let plan = EvalPlan::new(6, 40, 1);
    let a = evaluate_hierarchy_records(&h, &sc, &plan, &planning, &NoProgress).unwrap();
    let b = evaluate_hierarchy_records(&h, &sc, &EvalPlan::new(6, 40, 2), &planning, &NoProgress)
        .unwrap();
    assert_eq!(a, b);
    // and a shielded episode's trace shows every veto where its option starts
    let mut planner = Planner::new(&planning, h.options()).unwrap();
    let mut world = World::new(sc).unwrap();
    let mut vetoes = 0;
    for seed in 40..46 {
        let r = run_hierarchy_episode_with(&h, &mut world, seed, true, &mut planner).unwrap();
        let trace = r.trace.unwrap();
        let recorded = trace
            .steps
            .iter()
            .filter_map(|l| l.decision.as_ref()?.shield.as_ref().map(|s| (l, s)))
            .inspect(|(l, s)| {
                let chosen = &l.decision.as_ref().unwrap().chosen;
                assert!(s.fallback || !s.vetoed.contains(chosen), "{s:?}");
            })
            .count() as u32;
        assert_eq!(recorded, r.shield_vetoes);
        let braked = trace.steps.iter().filter(|l| l.shield_brake).count() as u32;
        assert_eq!(braked, r.shield_brakes);
        vetoes += r.shield_vetoes;
    }
    assert!(vetoes > 0, "the shield never vetoed in these episodes");
}
