//! Reading a world: what the ego perceives, what is true, and the settings.

use super::*;

impl World {
    /// The registry of every world's AP names, in bit order (an AP has the same
    /// bit in every world; [`World::registry`] is this world's).
    pub fn ap_registry() -> &'static wisemove_verifier::ApRegistry {
        aps::ap_registry()
    }

    /// The registry of this world's APs ([`aps::ap_registry_for`]).
    pub fn registry(&self) -> &'static wisemove_verifier::ApRegistry {
        aps::ap_registry_for(self.scenario.world)
    }

    /// Which world this is.
    pub fn kind(&self) -> WorldKind {
        self.scenario.world
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The road layout (geometry queries: lanes, stop regions, intersection).
    pub fn road(&self) -> &Road {
        &self.road
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Steps taken since reset.
    pub fn step_count(&self) -> u32 {
        self.step
    }

    /// The ego's state.
    pub fn ego(&self) -> &VehicleState {
        &self.ego
    }

    /// The ego's body.
    pub fn ego_body(&self) -> &Obb {
        &self.ego_body
    }

    /// The other vehicles as the ego perceives them (the perceived object list, in
    /// id order; see `perception`): what everything that decides reads. Their driver
    /// kind is not perceived (the default stands in) and their memory holds only
    /// the observed stop state. Under perfect perception, the world's own vehicles.
    pub fn others(&self) -> &[Vehicle] {
        if self.percept.active {
            &self.percept.others[..self.percept.n]
        } else {
            &self.others[..self.n_others]
        }
    }

    /// Geometric facts of the perceived vehicles, in the order of [`World::others`].
    pub fn other_facts(&self) -> &[VehicleFacts] {
        if self.percept.active {
            &self.percept.facts[..self.percept.n]
        } else {
            &self.facts[..self.n_others]
        }
    }

    /// The nearest perceived vehicle ahead of the ego in its lane on the horizontal
    /// road (no horizon): its index in [`World::others`] and the gap and speed.
    pub fn ego_leader(&self) -> Option<(usize, Leader)> {
        if self.percept.active {
            self.percept.leader
        } else {
            self.leader
        }
    }

    /// The stop queue as the ego knows it (built from what it perceived; in
    /// `two_way_stop`, the minor road's).
    pub fn queue(&self) -> &StopQueue {
        if self.percept.active {
            &self.percept.queue
        } else {
            &self.queue
        }
    }

    /// The other vehicles present in truth, in id order (for the verifier's side,
    /// traces and rendering; nothing that decides reads them).
    pub fn true_others(&self) -> &[Vehicle] {
        &self.others[..self.n_others]
    }

    /// Geometric facts of the true other vehicles, in the order of
    /// [`World::true_others`].
    pub fn true_other_facts(&self) -> &[VehicleFacts] {
        &self.facts[..self.n_others]
    }

    /// The true stop queue (what the priority rule judges).
    pub fn true_queue(&self) -> &StopQueue {
        &self.queue
    }

    /// The APs of the true state (what the traffic rules judge).
    pub fn true_aps(&self) -> Valuation {
        self.aps
    }

    /// Whether perception is perfect (the perceived side is then the truth).
    pub fn perceives_perfectly(&self) -> bool {
        !self.percept.active
    }

    /// The ego's tracks (empty under perfect perception, where every vehicle is
    /// seen exactly and nothing is tracked).
    pub fn tracks(&self) -> &[Track] {
        self.percept.tracks.as_slice()
    }

    /// Whether the sensor detected true other vehicle `i` (an index in
    /// [`World::true_others`]) on the last step (always under perfect perception).
    pub fn detected(&self, i: usize) -> bool {
        !self.percept.active || self.percept.detected >> i & 1 == 1
    }

    /// The ego's lane (of its body's centre), `None` off the road's width.
    pub fn ego_lane(&self) -> Option<Lane> {
        self.road.lane_of(self.ego_body.cy)
    }

    /// Distance from the ego's front bumper to the start of its stop region along x, m
    /// (negative once past it).
    pub fn distance_to_stop_region(&self) -> f64 {
        self.road.stop_region_start() - self.ego_body.front().0
    }

    /// Distance from the ego's front bumper to the intersection's entry line, m.
    pub fn distance_to_intersection(&self) -> f64 {
        self.road.entry() - self.ego_body.front().0
    }

    /// The target lane of the `target_lane` and `lane_change_done` APs.
    pub fn target_lane(&self) -> Lane {
        self.target_lane
    }

    /// Sets the target lane and re-evaluates the APs and the observation of the
    /// current state (the traffic rules are not stepped again).
    pub fn set_target_lane(&mut self, lane: Lane) {
        self.target_lane = lane;
        let (bits, latches) = aps::evaluate(self);
        self.aps = bits;
        self.latches = latches;
        self.obs = observation::observe(self);
        self.perceive(false);
    }

    /// The APs of the current state as the ego perceives it: the decision APs that
    /// options, masks and planners read ([`World::true_aps`] is the truth's).
    pub fn aps(&self) -> Valuation {
        if self.percept.active {
            self.percept.aps
        } else {
            self.aps
        }
    }

    /// Whether `ap` holds in the current state as the ego perceives it.
    pub fn ap(&self, ap: Ap) -> bool {
        self.aps().get(ap.bit())
    }

    /// The traffic rules with their current verdicts.
    pub fn rules(&self) -> &PropertySet {
        &self.rules
    }

    /// `(rule name, verdict)` of every traffic rule after the current state.
    pub fn verdicts(&self) -> impl Iterator<Item = (&str, Verdict)> + '_ {
        (0..self.rules.len()).map(|i| (self.rules.name(i), self.rules.verdict(i)))
    }

    /// The observation of the current state, built from what the ego perceives.
    pub fn observation(&self) -> &Observation {
        if self.percept.active {
            &self.percept.obs
        } else {
            &self.obs
        }
    }

    /// What happened around the ego so far in this episode.
    pub fn interaction_stats(&self) -> &InteractionStats {
        &self.stats
    }

    /// The ego's last applied (clipped) input (zero after reset).
    pub fn last_action(&self) -> Action {
        self.last_action
    }

    /// The outcome, once the episode is over.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Whether the episode is over.
    pub fn is_over(&self) -> bool {
        self.outcome.is_some()
    }

    /// Ids of two other vehicles whose bodies overlap, if any (a check for tests and
    /// diagnostics: rule-following drivers never collide with each other).
    pub fn others_overlap(&self) -> Option<(u32, u32)> {
        let n = self.n_others;
        for a in 0..n {
            for b in a + 1..n {
                if self.facts[a].body.overlaps(&self.facts[b].body) {
                    return Some((self.others[a].id, self.others[b].id));
                }
            }
        }
        None
    }
}
