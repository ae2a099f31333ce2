//! What happened around the ego: per episode ([`InteractionStats`], kept by the
//! world on every step) and summed over many episodes ([`InteractionSummary`], for
//! reports). They tell how often the traffic made the ego's decisions matter (a
//! leader, a wait, a crossing vehicle, a priority jump) and how close it came (the
//! smallest time to collision with the vehicle ahead, the smallest distance).

use serde::{Deserialize, Serialize};

/// What happened around the ego in the current episode, updated on every step: how
/// often the traffic made the ego's decisions matter, and how close it came.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InteractionStats {
    /// A vehicle was ahead of the ego in its lane within `aps.ahead_horizon`
    /// (`veh_ahead`) at some step.
    pub leader: bool,
    /// The ego was stopped in its stop region while another vehicle was queued
    /// ahead of it or was in the intersection, or (`two_way_stop`) the major road's
    /// gap was unsafe.
    pub waited: bool,
    /// A vehicle of the crossing road was in the intersection while the ego was in
    /// its stop region or in the intersection.
    pub crossing: bool,
    /// An other driver went without holding priority (jumped it) at some step.
    pub priority_jump: bool,
    /// The smallest time to collision with the vehicle ahead in the ego's lane
    /// (gap / closing speed, over steps where it closes in), s; infinite if never.
    pub min_ttc: f64,
    /// The smallest distance between the ego's body centre and another vehicle's,
    /// m; infinite without others.
    pub min_distance: f64,
    /// `two_way_stop`: major-road vehicles whose front crossed into the
    /// intersection while the ego stood stopped in its stop region (gaps it let pass).
    pub gaps_rejected: u32,
    /// `two_way_stop`: the gap the ego took, s: on its first step in the
    /// intersection, the soonest any major-road vehicle could reach the intersection
    /// (`gap::earliest_arrival`; infinite with none coming). `None` until then.
    pub accepted_gap: Option<f64>,
}

impl Default for InteractionStats {
    fn default() -> Self {
        InteractionStats {
            leader: false,
            waited: false,
            crossing: false,
            priority_jump: false,
            min_ttc: f64::INFINITY,
            min_distance: f64::INFINITY,
            gaps_rejected: 0,
            accepted_gap: None,
        }
    }
}

impl InteractionStats {
    /// Whether any interaction (a leader, a wait, a crossing vehicle, a priority
    /// jump) happened.
    pub fn any(&self) -> bool {
        self.leader || self.waited || self.crossing || self.priority_jump
    }
}

/// A time to collision below this counts as a near miss in [`InteractionSummary`], s.
pub const NEAR_MISS_TTC: f64 = 2.0;

/// [`InteractionStats`] summed over episodes: how many episodes had each kind of
/// interaction, and the closest calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InteractionSummary {
    /// Episodes summed.
    pub episodes: u64,
    /// Episodes with a vehicle ahead of the ego (`veh_ahead`).
    pub leader: u64,
    /// Episodes where the ego waited at the stop for another vehicle (or, in
    /// `two_way_stop`, a safe gap).
    pub waited: u64,
    /// Episodes with a crossing-road vehicle in the intersection while the ego was
    /// at or in it.
    pub crossing: u64,
    /// Episodes where an other driver jumped the priority.
    pub priority_jump: u64,
    /// Episodes with any of the four.
    pub any: u64,
    /// Episodes whose smallest time to collision with the vehicle ahead was below
    /// [`NEAR_MISS_TTC`].
    pub near_miss: u64,
    /// The smallest time to collision over all episodes, s (`None`: never closing in).
    pub min_ttc: Option<f64>,
    /// The smallest centre-to-centre distance to another vehicle over all episodes,
    /// m (`None`: no other vehicle).
    pub min_distance: Option<f64>,
    /// `two_way_stop`: gaps the ego let pass, summed over episodes.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub gaps_rejected: u64,
    /// `two_way_stop`: episodes where the ego entered the intersection with a
    /// major-road vehicle coming (a finite accepted gap).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub gaps_accepted: u64,
    /// `two_way_stop`: the sum of those accepted gaps, s (their mean is this over
    /// `gaps_accepted`).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub accepted_gap_sum: f64,
    /// `two_way_stop`: the smallest accepted gap, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accepted_gap_min: Option<f64>,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

impl InteractionSummary {
    /// Adds one episode's statistics.
    pub fn add(&mut self, s: &InteractionStats) {
        self.episodes += 1;
        self.leader += u64::from(s.leader);
        self.waited += u64::from(s.waited);
        self.crossing += u64::from(s.crossing);
        self.priority_jump += u64::from(s.priority_jump);
        self.any += u64::from(s.any());
        self.near_miss += u64::from(s.min_ttc < NEAR_MISS_TTC);
        let smaller = |a: Option<f64>, b: f64| {
            if b.is_finite() {
                Some(a.map_or(b, |a| a.min(b)))
            } else {
                a
            }
        };
        self.min_ttc = smaller(self.min_ttc, s.min_ttc);
        self.min_distance = smaller(self.min_distance, s.min_distance);
        self.gaps_rejected += u64::from(s.gaps_rejected);
        if let Some(gap) = s.accepted_gap.filter(|g| g.is_finite()) {
            self.gaps_accepted += 1;
            self.accepted_gap_sum += gap;
            self.accepted_gap_min = smaller(self.accepted_gap_min, gap);
        }
    }

    /// The share of episodes `count` stands for, %.
    pub fn percent(&self, count: u64) -> f64 {
        if self.episodes == 0 {
            0.0
        } else {
            100.0 * count as f64 / self.episodes as f64
        }
    }

    /// One line for people: each interaction's share and the closest calls (and,
    /// in the `two_way_stop` world, the gaps).
    pub fn describe(&self) -> String {
        let fmt =
            |v: Option<f64>, unit: &str| v.map_or("none".to_string(), |v| format!("{v:.2} {unit}"));
        let mut text = format!(
            "interaction in {:.1}% of episodes (leader {:.1}%, wait {:.1}%, crossing {:.1}%, priority jump {:.1}%); \
             time to collision below {NEAR_MISS_TTC} s in {:.1}%, smallest {}; smallest distance {}",
            self.percent(self.any),
            self.percent(self.leader),
            self.percent(self.waited),
            self.percent(self.crossing),
            self.percent(self.priority_jump),
            self.percent(self.near_miss),
            fmt(self.min_ttc, "s"),
            fmt(self.min_distance, "m"),
        );
        if self.gaps_rejected > 0 || self.gaps_accepted > 0 {
            let mean =
                (self.gaps_accepted > 0).then(|| self.accepted_gap_sum / self.gaps_accepted as f64);
            text.push_str(&format!(
                "; gaps: {} rejected, {} accepted with a vehicle coming (mean {}, smallest {})",
                self.gaps_rejected,
                self.gaps_accepted,
                fmt(mean, "s"),
                fmt(self.accepted_gap_min, "s"),
            ));
        }
        text
    }
}
