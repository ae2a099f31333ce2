//! Judging a state: the outcome by precedence (from the true state), its words,
//! and a step's cost.

use super::*;

impl World {
    /// The cost of a step on which the traffic rules `fired` (bit i: rule i
    /// became FALSE) and, if `collided`, the ego collided: the sum of those rules'
    /// `cost` and `costs.collision`.
    pub fn cost_of(&self, fired: u64, collided: bool) -> f64 {
        let sc = &*self.scenario;
        let mut cost = if collided { sc.costs.collision } else { 0.0 };
        let mut bits = fired;
        // the rules' set is built from `rules.properties` in order: bit i is rule i
        while bits != 0 {
            cost += sc.rules.properties[bits.trailing_zeros() as usize].cost;
            bits &= bits - 1;
        }
        cost
    }

    /// The outcome of the current state, by precedence.
    pub(super) fn decide_outcome(&self, fired: u64, terminate: bool) -> Option<Outcome> {
        let sc = &*self.scenario;
        if let Some(v) = self.others[..self.n_others]
            .iter()
            .zip(&self.facts)
            .find(|(_, f)| f.body.overlaps(&self.ego_body))
            .map(|(v, _)| v)
        {
            let place = if v.route != Route::Horizontal {
                CollisionPlace::Crossing
            } else if self
                .ego_body
                .corners()
                .iter()
                .all(|c| c.0 > self.road.exit())
            {
                CollisionPlace::AfterIntersection
            } else if v.state.x > self.ego.x {
                CollisionPlace::Leader
            } else {
                CollisionPlace::Behind
            };
            return Some(self.outcome_of(Cause::Collision {
                vehicle: v.id,
                place,
            }));
        }
        if terminate {
            let i = (0..self.rules.len())
                .find(|&i| fired >> i & 1 == 1 && self.rules.spec(i).terminates)
                .unwrap_or(0);
            return Some(self.outcome_of(Cause::Rule { rule: i }));
        }
        if !self.aps.get(Ap::OnRoute.bit()) && sc.terminate_on.violation_terminates() {
            return Some(self.outcome_of(Cause::LeftRoad));
        }
        if self.aps.get(Ap::GoalReached.bit()) {
            return Some(self.outcome_of(Cause::Success));
        }
        if self.step >= sc.max_steps {
            return Some(self.outcome_of(Cause::StepLimit));
        }
        None
    }

    /// `cause` with this world's words for it.
    fn outcome_of(&self, cause: Cause) -> Outcome {
        Outcome {
            cause,
            reason: self.describe(cause),
        }
    }

    /// A cause in words: the vehicle hit, the rule violated with its formula, or
    /// the step limit (an [`Outcome`]'s `reason`).
    pub fn describe(&self, cause: Cause) -> String {
        match cause {
            Cause::Collision { vehicle, .. } => {
                format!("the ego collided with vehicle {vehicle}")
            }
            Cause::Rule { rule } => format!(
                "traffic rule `{}` violated: {}",
                self.rules.name(rule),
                self.rules.spec(rule).formula
            ),
            Cause::LeftRoad => "the ego left the road".to_string(),
            Cause::Success => "the ego reached the end of the road".to_string(),
            Cause::StepLimit => {
                format!("no other outcome within {} steps", self.scenario.max_steps)
            }
        }
    }
}
