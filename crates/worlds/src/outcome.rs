//! How an episode ended: [`Cause`] (why, as data), the [`OutcomeKind`] it gives,
//! and [`Outcome`], both with the world's words.

use serde::{Deserialize, Serialize};

/// How an episode ended. Serialised as its [`OutcomeKind::as_str`] name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeKind {
    /// The ego reached the road's end with no collision and no violation.
    Success,
    /// The ego's body overlapped an other vehicle's.
    Collision,
    /// A traffic rule was violated or the ego left the road.
    Violation,
    /// The step limit was reached.
    Timeout,
}

impl OutcomeKind {
    /// Every outcome, in [`OutcomeKind::index`] order (the integer codes of the
    /// Python bindings and the vector environment).
    pub const ALL: [OutcomeKind; 4] = [
        OutcomeKind::Success,
        OutcomeKind::Collision,
        OutcomeKind::Violation,
        OutcomeKind::Timeout,
    ];

    /// `success`, `collision`, `violation` or `timeout`.
    pub fn as_str(self) -> &'static str {
        match self {
            OutcomeKind::Success => "success",
            OutcomeKind::Collision => "collision",
            OutcomeKind::Violation => "violation",
            OutcomeKind::Timeout => "timeout",
        }
    }

    /// The position in [`OutcomeKind::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the episode failed (every outcome but success).
    pub fn is_failure(self) -> bool {
        self != OutcomeKind::Success
    }
}

impl std::fmt::Display for OutcomeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An episode's outcome: why it ended as data, and the same in words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Why, as data; what happened is [`Outcome::kind`].
    pub cause: Cause,
    /// Why, in words (which rule, which vehicle).
    pub reason: String,
}

impl Outcome {
    /// What happened, read from the cause.
    pub fn kind(&self) -> OutcomeKind {
        self.cause.kind()
    }
}

/// Why an episode ended, as data: the vehicle hit and where, or the rule violated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Cause {
    /// The ego's body overlapped vehicle `vehicle`'s.
    Collision {
        /// The id of the vehicle hit.
        vehicle: u32,
        /// Where and with whom.
        place: CollisionPlace,
    },
    /// Traffic rule `rule` (its index in [`World::rules`](crate::World::rules)) became FALSE.
    Rule {
        /// The rule's index in the property set.
        rule: usize,
    },
    /// The ego left the road (with the traffic rules switched off).
    LeftRoad,
    /// The ego reached the end of the road.
    Success,
    /// The step limit was reached.
    StepLimit,
}

impl Cause {
    /// The outcome this cause gives: a collision, a violation (a rule or leaving
    /// the road), a success (the goal) or a timeout.
    pub fn kind(self) -> OutcomeKind {
        match self {
            Cause::Collision { .. } => OutcomeKind::Collision,
            Cause::Rule { .. } | Cause::LeftRoad => OutcomeKind::Violation,
            Cause::Success => OutcomeKind::Success,
            Cause::StepLimit => OutcomeKind::Timeout,
        }
    }
}

/// Where a collision happened and with whom; the first that applies, in this order.
/// Serialised as its [`CollisionPlace::as_str`] name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionPlace {
    /// With a vehicle of the crossing (vertical) road, wherever the ego was.
    Crossing,
    /// With a vehicle of the ego's road, the ego's whole body past the
    /// intersection's exit.
    AfterIntersection,
    /// With a vehicle of the ego's road ahead of it (its leader or one alongside
    /// ahead), before or in the intersection.
    Leader,
    /// With a vehicle of the ego's road behind it (it ran into the ego), before or
    /// in the intersection.
    Behind,
}

impl CollisionPlace {
    /// Every place, in order.
    pub const ALL: [CollisionPlace; 4] = [
        CollisionPlace::Leader,
        CollisionPlace::Crossing,
        CollisionPlace::AfterIntersection,
        CollisionPlace::Behind,
    ];

    /// `leader`, `crossing`, `after_intersection` or `behind`.
    pub fn as_str(self) -> &'static str {
        match self {
            CollisionPlace::Crossing => "crossing",
            CollisionPlace::AfterIntersection => "after_intersection",
            CollisionPlace::Leader => "leader",
            CollisionPlace::Behind => "behind",
        }
    }

    /// In words, for a summary: `with a leader`, `at the crossing`, `after the
    /// intersection` or `from behind`.
    pub fn describe(self) -> &'static str {
        match self {
            CollisionPlace::Crossing => "at the crossing",
            CollisionPlace::AfterIntersection => "after the intersection",
            CollisionPlace::Leader => "with a leader",
            CollisionPlace::Behind => "from behind",
        }
    }
}

/// One value per outcome, written as four fields (`success`, `violation`,
/// `collision`, `timeout`): the shares, counts or statistics of a set of
/// episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PerOutcome<T> {
    /// Of the successes.
    pub success: T,
    /// Of the violations.
    pub violation: T,
    /// Of the collisions.
    pub collision: T,
    /// Of the timeouts.
    pub timeout: T,
}

impl<T> PerOutcome<T> {
    /// The value of `kind`.
    pub fn get(&self, kind: OutcomeKind) -> &T {
        match kind {
            OutcomeKind::Success => &self.success,
            OutcomeKind::Violation => &self.violation,
            OutcomeKind::Collision => &self.collision,
            OutcomeKind::Timeout => &self.timeout,
        }
    }

    /// The value of `kind`, to change.
    pub fn get_mut(&mut self, kind: OutcomeKind) -> &mut T {
        match kind {
            OutcomeKind::Success => &mut self.success,
            OutcomeKind::Violation => &mut self.violation,
            OutcomeKind::Collision => &mut self.collision,
            OutcomeKind::Timeout => &mut self.timeout,
        }
    }

    /// Each outcome's value from `f`.
    pub fn from_fn(mut f: impl FnMut(OutcomeKind) -> T) -> PerOutcome<T> {
        PerOutcome {
            success: f(OutcomeKind::Success),
            violation: f(OutcomeKind::Violation),
            collision: f(OutcomeKind::Collision),
            timeout: f(OutcomeKind::Timeout),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_outcome_sits_at_its_index_and_is_written_by_its_name() {
        for (i, k) in OutcomeKind::ALL.into_iter().enumerate() {
            assert_eq!(k.index(), i);
            assert_eq!(
                serde_json::to_string(&k).unwrap(),
                format!("\"{}\"", k.as_str())
            );
            assert_eq!(
                Cause::kind(match k {
                    OutcomeKind::Success => Cause::Success,
                    OutcomeKind::Collision => Cause::Collision {
                        vehicle: 1,
                        place: CollisionPlace::Leader,
                    },
                    OutcomeKind::Violation => Cause::LeftRoad,
                    OutcomeKind::Timeout => Cause::StepLimit,
                }),
                k
            );
        }
        for p in CollisionPlace::ALL {
            assert_eq!(
                serde_json::to_string(&p).unwrap(),
                format!("\"{}\"", p.as_str())
            );
        }
    }
}
