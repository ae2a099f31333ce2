//! The episode hook: another decider than the high-level policy chooses the
//! options, its decisions land in the trace, and the default is unchanged.

use wisemove_options::{
    run_hierarchy_episode, run_hierarchy_episode_with, Decide, Hierarchy, HierarchyConfig,
    HierarchyError, HighLevelDecider, OptionKind, OptionMask,
};
use wisemove_worlds::trace::Decision;
use wisemove_worlds::{Scenario, World};

/// Always KeepLane when available (or whatever `forced` says), counting calls.
struct Scripted {
    forced: Option<OptionKind>,
    seeds: Vec<u64>,
    calls: u32,
}

impl Decide for Scripted {
    fn start_episode(&mut self, seed: u64) {
        self.seeds.push(seed);
    }

    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError> {
        self.calls += 1;
        let kind = self
            .forced
            .unwrap_or(if available.contains(OptionKind::KeepLane) {
                OptionKind::KeepLane
            } else {
                hierarchy
                    .high
                    .choose(world, available, world.observation().as_slice())
            });
        let decision = Decision {
            chosen: kind.name().to_string(),
            visits: [(kind.name().to_string(), self.calls)]
                .into_iter()
                .collect(),
            model: None,
            shield: None,
        };
        Ok((kind, Some(decision)))
    }
}

#[test]
fn the_default_decider_is_the_plain_episode() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut w = World::new(Scenario::default()).unwrap();
    let a = run_hierarchy_episode(&h, &mut w, 8, true).unwrap();
    let b = run_hierarchy_episode_with(&h, &mut w, 8, true, &mut HighLevelDecider).unwrap();
    assert_eq!(a.trace, b.trace);
    assert_eq!(a.options_run, b.options_run);
}

#[test]
fn another_decider_chooses_and_its_decisions_are_traced() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut w = World::new(Scenario::default()).unwrap();
    let mut d = Scripted {
        forced: None,
        seeds: Vec::new(),
        calls: 0,
    };
    let r = run_hierarchy_episode_with(&h, &mut w, 8, true, &mut d).unwrap();
    assert_eq!(d.seeds, vec![8]);
    assert_eq!(d.calls, r.options_run);
    let trace = r.trace.unwrap();
    let decided: Vec<_> = trace
        .steps
        .iter()
        .filter(|l| l.decision.is_some())
        .collect();
    assert_eq!(decided.len() as u32, r.options_run);
    for (k, line) in decided.iter().enumerate() {
        let dec = line.decision.as_ref().unwrap();
        assert_eq!(line.option.as_deref(), Some(dec.chosen.as_str()));
        // the k-th decision sits on the step line where the k-th option starts
        assert_eq!(dec.visits[&dec.chosen], k as u32 + 1);
    }
    assert_eq!(r.terminations[0].0, OptionKind::KeepLane);
}

#[test]
fn an_unavailable_choice_is_an_error() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut w = World::new(Scenario::default()).unwrap();
    let mut d = Scripted {
        forced: Some(OptionKind::Wait),
        seeds: Vec::new(),
        calls: 0,
    };
    let err = run_hierarchy_episode_with(&h, &mut w, 8, false, &mut d).unwrap_err();
    assert!(matches!(err, HierarchyError::NotAvailable(_)), "{err}");
}
