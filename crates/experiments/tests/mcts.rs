//! Monte Carlo tree search over options: it avoids a collision the prior walks
//! into, reduces to the prior's choice without iterations, is deterministic for a
//! seed, records its decisions in traces, and keeps evaluations independent of
//! the number of threads.

mod common;
use common::{slow_vehicle_ahead, FullThrottle};
use wisemove_experiments::evaluate::{evaluate_hierarchy_with, EvalPlan};
use wisemove_options::{
    execute_option, run_hierarchy_episode, run_hierarchy_episode_with, Hierarchy, HierarchyConfig,
    HighLevelPolicy, OptionKind, OptionMask, PlannerConfig, OPTION_COUNT,
};
use wisemove_planning::{Mcts, MctsParams};
use wisemove_rl::NoProgress;
use wisemove_worlds::{OutcomeKind, Scenario, World};

/// A high-level policy with a hand-set prior; it chooses the prior's favourite.
struct HandPrior([f32; OPTION_COUNT]);

impl HighLevelPolicy for HandPrior {
    fn choose(&self, _world: &World, available: OptionMask, _obs: &[f32]) -> OptionKind {
        available
            .iter()
            .max_by(|a, b| self.0[a.index()].total_cmp(&self.0[b.index()]))
            .unwrap_or(OptionKind::KeepLane)
    }

    fn prior(&self, _world: &World, available: OptionMask, _obs: &[f32]) -> [f32; OPTION_COUNT] {
        let mut p = [0.0; OPTION_COUNT];
        let sum: f32 = available.iter().map(|k| self.0[k.index()]).sum();
        for k in available.iter() {
            p[k.index()] = self.0[k.index()] / sum;
        }
        p
    }
}

/// The programmed hierarchy whose KeepLane drives at full throttle, with a prior
/// of 0.9 on KeepLane.
fn reckless_hierarchy() -> Hierarchy {
    let mut h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    h.low[OptionKind::KeepLane.index()] = Some(Box::new(FullThrottle));
    let mut prior = [0.025; OPTION_COUNT];
    prior[OptionKind::KeepLane.index()] = 0.9;
    h.high = Box::new(HandPrior(prior));
    h
}

/// `iterations` with a horizon of 8 options (the collision comes at the 7th).
fn params(iterations: u32) -> MctsParams {
    MctsParams {
        iterations,
        max_depth: 8,
        ..MctsParams::default()
    }
}

#[test]
fn the_search_avoids_a_collision_the_prior_prefers() {
    let h = reckless_hierarchy();
    let root = slow_vehicle_ahead();
    let available = h.available(&root);
    assert!(available.contains(OptionKind::KeepLane));
    // following the prior collides within the search horizon
    let mut w = root.clone();
    let mut options = 0;
    while !w.is_over() && options < params(0).max_depth {
        let kind = h
            .high
            .choose(&w, h.available(&w), w.observation().as_slice());
        assert_eq!(kind, OptionKind::KeepLane);
        execute_option(&h, &mut w, kind, |_, _| {}).unwrap();
        options += 1;
    }
    assert_eq!(
        w.outcome().map(|o| o.kind()),
        Some(OutcomeKind::Collision),
        "the scene must punish the prior"
    );
    // the search picks something else, and that does not collide at once
    let mut mcts = Mcts::new(params(60)).unwrap();
    let r = mcts.search(&h, &root, available).unwrap();
    assert_ne!(r.chosen, OptionKind::KeepLane, "{r:?}");
    assert!(available.contains(r.chosen));
    assert!(
        r.q[r.chosen.index()] > r.q[OptionKind::KeepLane.index()],
        "{r:?}"
    );
    assert_eq!(r.visits.iter().sum::<u32>(), 60);
    let mut w = root.clone();
    let exec = execute_option(&h, &mut w, r.chosen, |_, _| {}).unwrap();
    assert_ne!(w.outcome().map(|o| o.kind()), Some(OutcomeKind::Collision));
    assert!(!exec.episode_over);
}

#[test]
fn zero_iterations_reduce_to_the_prior_choice() {
    let h = reckless_hierarchy();
    let root = slow_vehicle_ahead();
    let mut mcts = Mcts::new(params(0)).unwrap();
    let r = mcts.search(&h, &root, h.available(&root)).unwrap();
    assert_eq!(r.chosen, OptionKind::KeepLane);
    assert_eq!(r.visits, [0; OPTION_COUNT]);
    assert_eq!(mcts.stats().executions, 0);
}

#[test]
fn same_seed_same_choice_and_visits() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut world = World::new(Scenario::default()).unwrap();
    world.reset(5);
    let available = h.available(&world);
    let run = |seed: u64| {
        let mut m = Mcts::new(MctsParams {
            iterations: 40,
            ..MctsParams::default()
        })
        .unwrap();
        m.seed(seed);
        m.search(&h, &world, available).unwrap()
    };
    let a = run(9);
    assert_eq!(a, run(9));
    assert_eq!(a.visits.iter().sum::<u32>(), 40);
    // more than one option was tried: the uniform mixture works on a one-hot prior
    assert!(a.visits.iter().filter(|&&n| n > 0).count() >= 2, "{a:?}");
    // the root world is not touched by the search
    assert_eq!(world.step_count(), 0);
}

#[test]
fn the_arena_is_reused_across_decisions() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut world = World::new(Scenario::default()).unwrap();
    world.reset(2);
    let mut m = Mcts::new(params(30)).unwrap();
    for _ in 0..4 {
        if world.is_over() {
            break;
        }
        let r = m.search(&h, &world, h.available(&world)).unwrap();
        let s = m.stats();
        assert!(s.nodes >= 1 && s.nodes <= 31, "{s:?}");
        assert_eq!(s.arena_capacity, 31, "iterations + 1 nodes, never grown");
        execute_option(&h, &mut world, r.chosen, |_, _| {}).unwrap();
    }
}

#[test]
fn the_trace_records_each_decision_where_its_option_starts() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut world = World::new(Scenario::default()).unwrap();
    let mut mcts = Mcts::new(params(8)).unwrap();
    let r = run_hierarchy_episode_with(&h, &mut world, 4, true, &mut mcts).unwrap();
    let trace = r.trace.unwrap();
    let decisions: Vec<_> = trace
        .steps
        .iter()
        .filter_map(|l| l.decision.as_ref().map(|d| (l, d)))
        .collect();
    assert_eq!(decisions.len() as u32, r.options_run);
    assert_eq!(decisions[0].0.step, 0);
    for (line, d) in &decisions {
        assert_eq!(line.option.as_deref(), Some(d.chosen.as_str()));
        assert!(d.visits.contains_key(&d.chosen));
    }
    assert!(decisions
        .iter()
        .any(|(_, d)| d.visits.values().sum::<u32>() == 8));
    // the same episode seed plans the same episode
    let again = run_hierarchy_episode_with(&h, &mut world, 4, true, &mut mcts).unwrap();
    assert_eq!(again.trace.unwrap().steps, trace.steps);
    // without a planner, no decision is recorded
    let plain = run_hierarchy_episode(&h, &mut world, 4, true).unwrap();
    assert!(plain
        .trace
        .unwrap()
        .steps
        .iter()
        .all(|l| l.decision.is_none()));
}

#[test]
fn planned_evaluation_does_not_depend_on_jobs() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let planner = PlannerConfig::Mcts(MctsParams {
        iterations: 6,
        max_depth: 3,
        exploration: 1.4,
        gamma: 0.95,
        prior_epsilon: 0.25,
        ..MctsParams::default()
    });
    let mut plan = EvalPlan::new(8, 20, 1);
    plan.batch = 4;
    let sc = Scenario::default();
    let a = evaluate_hierarchy_with(&h, &sc, &plan, &planner.clone().into(), &NoProgress).unwrap();
    plan.jobs = 2;
    let b = evaluate_hierarchy_with(&h, &sc, &plan, &planner.clone().into(), &NoProgress).unwrap();
    assert_eq!(a, b);
    let bad = PlannerConfig::Mcts(MctsParams {
        iterations: 6,
        max_depth: 0,
        exploration: 1.4,
        gamma: 0.95,
        prior_epsilon: 0.25,
        ..MctsParams::default()
    });
    let err = evaluate_hierarchy_with(&h, &sc, &plan, &bad.into(), &NoProgress).unwrap_err();
    assert!(err.to_string().contains("planner.max_depth"), "{err}");
}

#[test]
fn a_decision_does_not_depend_on_the_real_worlds_future_draws() {
    // two worlds that look the same but whose drivers have other hidden intentions
    // (stop durations, reaction delays, impatience) and other future random draws
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let (mut compared, mut hidden_differs) = (0, 0);
    for seed in 0..12 {
        let Some((real, twin, differs)) = common::twins_at_the_stop(&h, seed) else {
            continue;
        };
        hidden_differs += u32::from(differs);
        let available = h.available(&real);
        let mut a = Mcts::new(params(40)).unwrap();
        let mut b = Mcts::new(params(40)).unwrap();
        a.seed(seed);
        b.seed(seed);
        let ra = a.search(&h, &real, available).unwrap();
        let rb = b.search(&h, &twin, available).unwrap();
        assert_eq!(ra.chosen, rb.chosen, "seed {seed}");
        assert_eq!(ra.visits, rb.visits, "seed {seed}");
        assert_eq!(ra.q, rb.q, "seed {seed}");
        compared += 1;
    }
    assert!(compared >= 6, "only {compared} episodes reached the stop");
    // the twins really differed in what the planner must not see
    assert!(hidden_differs >= 3, "{hidden_differs}");
}
