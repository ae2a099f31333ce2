//! The one observer of long work: [`Progress`], told of every [`Event`] by the
//! training loop, the evaluations, the comparison and the reproduction stages
//! (`wisemove_experiments`), and turned into progress bars by the binary. The
//! libraries never print.
//!
//! An observer takes `&self` and is [`Sync`]: an evaluation's worker threads
//! report to the same one. Adapters give other shapes: [`from_fn`] makes one of
//! a closure, [`NoProgress`] ignores everything, [`Counter`] counts units that
//! several threads finish, and [`Event::within`] names the events of one piece of
//! work for an observer of many (a stage, a comparison row).

use std::sync::atomic::{AtomicU64, Ordering};

use crate::metrics::TrainingEpisode;

/// What a piece of work counts its progress in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Environment steps of a training run (a high-level run's are option
    /// executions).
    Steps,
    /// Episodes of an evaluation.
    Episodes,
}

impl Unit {
    /// The unit's plural, as progress lines print it: `steps`, `episodes`.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Steps => "steps",
            Unit::Episodes => "episodes",
        }
    }
}

/// Work advanced. `work` names the piece of work it is about (a stage
/// `table2/with/Stop/trial-3`, a comparison row); it is empty where the reporter
/// is one piece of work on its own (a training run, an evaluation), until an
/// adapter names it ([`Event::within`]).
#[derive(Clone, Copy, Debug)]
pub enum Event<'a> {
    /// Work of `parts` pieces starts (a protocol's stages); reported once.
    Planned {
        /// The whole work.
        work: &'a str,
        /// Its pieces.
        parts: u64,
    },
    /// `done` of the `total` units of `work` are done; `done == total` ends it.
    Advanced {
        /// The piece of work.
        work: &'a str,
        /// What it counts.
        unit: Unit,
        /// Units done.
        done: u64,
        /// Units in all.
        total: u64,
    },
    /// A training episode ended (after the [`Event::Advanced`] of its last step).
    Episode(&'a TrainingEpisode),
    /// A training checkpoint was written at environment step `step`.
    Checkpoint {
        /// Environment steps done.
        step: u64,
    },
    /// The piece of work `work` was done before: its output is kept, nothing runs.
    Cached {
        /// The piece of work.
        work: &'a str,
    },
}

impl<'a> Event<'a> {
    /// The event with `work` as the name of the piece of work it is about (a
    /// training episode or checkpoint names none and stays as it is).
    pub fn within(self, work: &'a str) -> Event<'a> {
        match self {
            Event::Planned { parts, .. } => Event::Planned { work, parts },
            Event::Advanced {
                unit, done, total, ..
            } => Event::Advanced {
                work,
                unit,
                done,
                total,
            },
            Event::Cached { .. } => Event::Cached { work },
            e @ (Event::Episode(_) | Event::Checkpoint { .. }) => e,
        }
    }
}

/// Observer of long work (see the module docs).
pub trait Progress: Sync {
    /// Called at every event, from any thread of the work.
    fn event(&self, event: Event<'_>);
}

/// A [`Progress`] that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn event(&self, _event: Event<'_>) {}
}

/// The [`Progress`] of a closure ([`from_fn`]).
#[derive(Clone, Copy)]
pub struct FromFn<F>(F);

impl<F: Fn(Event<'_>) + Sync> Progress for FromFn<F> {
    fn event(&self, event: Event<'_>) {
        (self.0)(event)
    }
}

/// The [`Progress`] that calls `f` with every event.
pub fn from_fn<F: Fn(Event<'_>) + Sync>(f: F) -> FromFn<F> {
    FromFn(f)
}

/// Counts the units of a piece of work that any thread finishes, reporting each
/// as [`Event::Advanced`] with the count so far (so the reports of several
/// threads may arrive out of order).
pub struct Counter<'a> {
    progress: &'a dyn Progress,
    unit: Unit,
    total: u64,
    done: AtomicU64,
}

impl<'a> Counter<'a> {
    /// A count of `total` `unit`s, reported to `progress`, at zero.
    pub fn new(progress: &'a dyn Progress, unit: Unit, total: u64) -> Counter<'a> {
        Counter {
            progress,
            unit,
            total,
            done: AtomicU64::new(0),
        }
    }

    /// One more unit is done.
    pub fn inc(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        self.progress.event(Event::Advanced {
            work: "",
            unit: self.unit,
            done,
            total: self.total,
        });
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    /// Every event as text.
    fn text(e: Event<'_>) -> String {
        match e {
            Event::Planned { work, parts } => format!("planned {work} {parts}"),
            Event::Advanced {
                work,
                unit,
                done,
                total,
            } => format!("{work} {done}/{total} {}", unit.name()),
            Event::Episode(r) => format!("episode {}", r.episode),
            Event::Checkpoint { step } => format!("checkpoint {step}"),
            Event::Cached { work } => format!("cached {work}"),
        }
    }

    #[test]
    fn adapters_forward_every_event_and_name_the_work() {
        let seen = Mutex::new(Vec::new());
        let log = from_fn(|e| seen.lock().unwrap().push(text(e)));
        let stage = from_fn(|e: Event<'_>| log.event(e.within("table3/high")));
        let counter = Counter::new(&stage, Unit::Episodes, 2);
        counter.inc();
        counter.inc();
        let record = TrainingEpisode {
            step: 7,
            episode: 3,
            ret: 1.0,
            length: 7,
            success: None,
            success_rate: None,
            value_loss: None,
            policy_loss: None,
            cost: None,
            lambda: None,
        };
        for e in [
            Event::Planned { work: "", parts: 4 },
            Event::Advanced {
                work: "",
                unit: Unit::Steps,
                done: 7,
                total: 9,
            },
            Event::Episode(&record),
            Event::Checkpoint { step: 7 },
            Event::Cached { work: "" },
        ] {
            stage.event(e);
        }
        NoProgress.event(Event::Checkpoint { step: 1 });
        assert_eq!(
            seen.into_inner().unwrap(),
            [
                "table3/high 1/2 episodes",
                "table3/high 2/2 episodes",
                "planned table3/high 4",
                "table3/high 7/9 steps",
                "episode 3",
                "checkpoint 7",
                "cached table3/high",
            ]
        );
    }
}
