//! The [`Timed`] decider: the wall time of each decision, and the shield's
//! vetoes, of the decider it wraps.

use std::time::Instant;

use wisemove_options::hierarchy::Decide;
use wisemove_options::{Hierarchy, HierarchyError, OptionKind, OptionMask};
use wisemove_worlds::trace::Decision;
use wisemove_worlds::World;

/// What a [`Timed`] decider gathered over one episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecisionLog {
    /// Wall time of each decision, nanoseconds: the choice and, with an action
    /// shield, its checks of every step of the option the decision started.
    pub nanos: Vec<u64>,
    /// World steps at which the action shield replaced the option's action.
    pub brakes: u64,
    /// Decisions at which the shield vetoed at least one option.
    pub vetoes: u64,
    /// Decisions at which the shield vetoed every option (its fallback).
    pub fallbacks: u64,
}

/// A decider that measures the wall time of each decision of the decider it
/// wraps, and counts the shield's vetoes its decisions record; it decides
/// exactly as the wrapped one.
#[derive(Clone, Debug)]
pub struct Timed<D> {
    inner: D,
    log: DecisionLog,
}

impl<D> Timed<D> {
    /// Wraps `inner`.
    pub fn new(inner: D) -> Timed<D> {
        Timed {
            inner,
            log: DecisionLog::default(),
        }
    }

    /// What was gathered since the last call (the log starts empty again).
    pub fn take(&mut self) -> DecisionLog {
        std::mem::take(&mut self.log)
    }
}

impl<D: Decide> Decide for Timed<D> {
    fn start_episode(&mut self, seed: u64) {
        self.inner.start_episode(seed);
    }

    /// Delegates, and adds the check's time to the decision that started the
    /// running option.
    fn guard_action(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        kind: OptionKind,
        action: wisemove_worlds::Action,
    ) -> Result<(wisemove_worlds::Action, bool), HierarchyError> {
        let start = Instant::now();
        let result = self.inner.guard_action(hierarchy, world, kind, action);
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        if let Some(last) = self.log.nanos.last_mut() {
            *last = last.saturating_add(nanos);
        }
        if let Ok((_, true)) = &result {
            self.log.brakes += 1;
        }
        result
    }

    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError> {
        let start = Instant::now();
        let result = self.inner.decide(hierarchy, world, available);
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.log.nanos.push(nanos);
        if let Ok((
            _,
            Some(Decision {
                shield: Some(s), ..
            }),
        )) = &result
        {
            self.log.vetoes += 1;
            if s.fallback {
                self.log.fallbacks += 1;
            }
        }
        result
    }
}
