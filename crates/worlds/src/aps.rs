//! The atomic propositions (APs) about the ego, evaluated into one bit set per step.
//!
//! Geometry used below: the ego's *body* is its oriented box (centred `wheelbase/2`
//! ahead of the rear axle); its *front* is the centre of the front bumper; its
//! *centre* is the body's centre. The ego's road is the horizontal one; its *lane*
//! is the lane containing the centre's y (left: y > 0). "Stopped" means speed at
//! most `aps.stopped_speed`. Latched APs ("has ...") hold from the first step their
//! condition held until the end of the episode.

use std::sync::OnceLock;

use wisemove_verifier::{ApRegistry, Valuation};

use crate::drivers::{safe_speed_behind, Leader};
use crate::geometry::{wrap_angle, Lane, Route};
use crate::kind::WorldKind;
use crate::world::World;

macro_rules! aps {
    ($($(#[doc = $doc:literal])* $variant:ident = $konst:ident = $name:literal;)*) => {
        /// One atomic proposition; its discriminant is its bit in the [`Valuation`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum Ap {
            $($(#[doc = $doc])* $variant,)*
        }

        $($(#[doc = $doc])* pub const $konst: &str = $name;)*

        /// Every AP, in bit order.
        pub const ALL_APS: &[Ap] = &[$(Ap::$variant,)*];

        /// Every AP's name, in bit order.
        pub const AP_NAMES: &[&str] = &[$($name,)*];

        impl Ap {
            /// The AP's name as written in formulas.
            pub fn name(self) -> &'static str {
                match self {
                    $(Ap::$variant => $name,)*
                }
            }
        }
    };
}

aps! {
    /// The ego's front lies in the horizontal approach's stop region
    /// (x in [-w - stop_region_length, -w], |y| ≤ w, w = lane width).
    InStopRegion = IN_STOP_REGION = "in_stop_region";
    /// `in_stop_region` has held at some step of this episode.
    HasEnteredStopRegion = HAS_ENTERED_STOP_REGION = "has_entered_stop_region";
    /// `in_stop_region` and `stopped_now` have held together at some step.
    HasStoppedInStopRegion = HAS_STOPPED_IN_STOP_REGION = "has_stopped_in_stop_region";
    /// The ego's front is before the stop region (x < its start, |y| ≤ w) and within
    /// v²/(2 `aps.close_braking`) + `aps.close_margin` of it.
    CloseToStopRegion = CLOSE_TO_STOP_REGION = "close_to_stop_region";
    /// The ego's speed is at most `aps.stopped_speed`.
    StoppedNow = STOPPED_NOW = "stopped_now";
    /// The ego's body overlaps the intersection square [-w, w]² (touching is outside).
    InIntersection = IN_INTERSECTION = "in_intersection";
    /// `in_intersection` has held at some step.
    HasEnteredIntersection = HAS_ENTERED_INTERSECTION = "has_entered_intersection";
    /// The ego heads the stop queue (it stopped in its stop region first; ties by
    /// id, the ego's id being 0; in `two_way_stop` the queue is the minor road's).
    HighestPriority = HIGHEST_PRIORITY = "highest_priority";
    /// No other vehicle's body overlaps the intersection square.
    IntersectionIsClear = INTERSECTION_IS_CLEAR = "intersection_is_clear";
    /// An other vehicle on the horizontal road, in the ego's lane, with its centre
    /// ahead of the ego's centre and its rear at most `aps.ahead_horizon` ahead of the
    /// ego's front (x distance).
    VehAhead = VEH_AHEAD = "veh_ahead";
    /// `veh_ahead` holds and the nearest such vehicle is stopped.
    VehAheadStoppedNow = VEH_AHEAD_STOPPED_NOW = "veh_ahead_stopped_now";
    /// `veh_ahead` holds and the gap from the ego's front to that vehicle's rear is below
    /// `aps.too_close_gap` + `aps.too_close_headway` × v.
    VehAheadTooClose = VEH_AHEAD_TOO_CLOSE = "veh_ahead_too_close";
    /// All four corners of the ego's body lie on the horizontal road (|y| ≤ w,
    /// x ≥ -half_length; beyond the road's end is the goal, still on route).
    OnRoute = ON_ROUTE = "on_route";
    /// The ego's speed exceeds the limit by more than `aps.speed_tolerance`.
    OverSpeedLimit = OVER_SPEED_LIMIT = "over_speed_limit";
    /// The ego's heading is within `aps.parallel_tolerance` of the lane direction (+x).
    ParallelToLane = PARALLEL_TO_LANE = "parallel_to_lane";
    /// The ego's centre is in the left lane (0 < y ≤ w).
    InLeftLane = IN_LEFT_LANE = "in_left_lane";
    /// The ego's centre is in the right lane (-w ≤ y ≤ 0).
    InRightLane = IN_RIGHT_LANE = "in_right_lane";
    /// The ego's centre is in its target lane (set by `World::set_target_lane`; at
    /// reset, the lane it starts in).
    TargetLane = TARGET_LANE = "target_lane";
    /// `target_lane`, `parallel_to_lane`, and the centre's y within
    /// `aps.centre_tolerance` of the target lane's centre line.
    LaneChangeDone = LANE_CHANGE_DONE = "lane_change_done";
    /// The ego's centre has reached the horizontal road's end (x ≥ half_length).
    GoalReached = GOAL_REACHED = "goal_reached";
    /// The ego's heading differs from the lane direction by more than
    /// `aps.wrong_way_angle`.
    WrongWay = WRONG_WAY = "wrong_way";
    /// The way into the intersection is clear as far as the ego can see:
    /// `intersection_is_clear`, and no vehicle on the crossing road that has stopped
    /// at its line is moving off towards it (a driver that took its turn, or jumped
    /// the priority; one still within its reaction delay looks stopped).
    WayIsClear = WAY_IS_CLEAR = "way_is_clear";
    /// The ego could stop behind the nearest vehicle ahead in its lane (no horizon)
    /// with the programmed ego's planned braking, keeping its minimum gap: its speed
    /// is at most `safe_speed_behind` of that leader with the scenario's
    /// `drivers.ego.follower` parameters (true with no vehicle ahead).
    CanStopBehindLeader = CAN_STOP_BEHIND_LEADER = "can_stop_behind_leader";
    /// The ego accepts the major road's gap
    /// (`gap::gap_is_safe` from its front and speed, at `gap.ego_acceleration` up to
    /// the speed limit, with `gap.time_margin`): every major-road vehicle not yet past the
    /// intersection square reaches it, at the soonest, later than the ego can have
    /// cleared it plus the margin. An AP of the worlds with a major road
    /// (`two_way_stop`); elsewhere its bit is set and no formula may name it.
    GapIsSafe = GAP_IS_SAFE = "gap_is_safe";
}

/// Number of APs.
pub const AP_COUNT: usize = AP_NAMES.len();

// One bit each in a valuation.
const _: () = assert!(AP_COUNT <= wisemove_verifier::MAX_APS);

impl Ap {
    /// The AP's bit in a [`Valuation`].
    pub fn bit(self) -> usize {
        self as usize
    }

    /// The AP called `name`.
    pub fn from_name(name: &str) -> Option<Ap> {
        ALL_APS.iter().copied().find(|a| a.name() == name)
    }
}

/// A set of APs, one bit each as in a [`Valuation`]: a world's own APs
/// ([`crate::kind::WorldDefinition::aps`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ApSet(u64);

impl ApSet {
    /// No AP.
    pub const EMPTY: ApSet = ApSet(0);

    /// The APs every world has: the `aps!` list up to `can_stop_behind_leader`.
    /// Those after it belong only to the worlds whose sets name them.
    pub const EVERY_WORLD: ApSet = ApSet::through(Ap::CanStopBehindLeader);

    /// Every AP of the `aps!` list from the first up to `last`.
    pub const fn through(last: Ap) -> ApSet {
        ApSet(u64::MAX >> (63 - last as u32))
    }

    /// This set and `ap`.
    pub const fn with(self, ap: Ap) -> ApSet {
        ApSet(self.0 | (1 << ap as u32))
    }

    /// Whether `ap` is in the set.
    pub const fn contains(self, ap: Ap) -> bool {
        (self.0 >> ap as u32) & 1 == 1
    }

    /// Whether every AP of `other` is in the set.
    pub const fn contains_all(self, other: ApSet) -> bool {
        other.0 & !self.0 == 0
    }

    /// The set's bits, AP `i` at bit `i`.
    pub const fn bits(self) -> u64 {
        self.0
    }

    /// The set's APs, in bit order.
    pub fn iter(self) -> impl Iterator<Item = Ap> + Clone {
        ALL_APS.iter().copied().filter(move |&ap| self.contains(ap))
    }
}

/// The registry of every world's APs together, in bit order (built once,
/// shared): what a formula may name in some world. [`ap_registry_for`] is one
/// world's.
pub fn ap_registry() -> &'static ApRegistry {
    static REGISTRY: OnceLock<ApRegistry> = OnceLock::new();
    REGISTRY.get_or_init(|| {
        ApRegistry::new(AP_NAMES.iter().copied()).expect("the AP names are valid identifiers")
    })
}

/// The names of `world`'s APs ([`crate::kind::WorldDefinition::aps`]), in bit
/// order. Each AP keeps its bit in every world.
pub fn ap_names(world: WorldKind) -> impl Iterator<Item = &'static str> + Clone {
    world.definition().aps.iter().map(Ap::name)
}

/// The registry of `world`'s APs (built once, shared): [`ap_registry`] with only
/// the world's own APs visible, each at its bit, so that a formula naming an AP
/// the world does not have is refused as an unknown AP.
pub fn ap_registry_for(world: WorldKind) -> &'static ApRegistry {
    static REGISTRIES: [OnceLock<ApRegistry>; WorldKind::ALL.len()] =
        [const { OnceLock::new() }; WorldKind::ALL.len()];
    REGISTRIES[world.index()]
        .get_or_init(|| ap_registry().restricted(world.definition().aps.bits()))
}

/// The latched facts of the ego, remembered across steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Latches {
    /// `has_entered_stop_region`.
    pub has_entered_stop_region: bool,
    /// `has_stopped_in_stop_region`.
    pub has_stopped_in_stop_region: bool,
    /// `has_entered_intersection`.
    pub has_entered_intersection: bool,
}

/// The nearest other vehicle ahead of the ego in its lane (no horizon): its index in
/// [`World::others`] and the gap and speed.
pub(crate) fn ego_leader(w: &World) -> Option<(usize, Leader)> {
    let body = w.ego_body();
    let lane = w.road().lane_of(body.cy)?;
    let front = body.front().0;
    let mut best: Option<(usize, Leader)> = None;
    for (i, (o, f)) in w.slot_others().iter().zip(w.slot_facts()).enumerate() {
        if o.route != Route::Horizontal || o.lane != lane || f.body.cx <= body.cx {
            continue;
        }
        let gap = f.rear_s - front;
        if best.is_none_or(|(_, b)| gap < b.gap) {
            best = Some((
                i,
                Leader {
                    gap,
                    speed: o.state.v,
                },
            ));
        }
    }
    best
}

/// Evaluates every AP on the vehicles in the world's slots (the truth, or the
/// perceived list while the decision side is evaluated); returns the bits and the
/// updated latches. Needs the queue and the others' facts already updated.
pub(crate) fn evaluate(w: &World) -> (Valuation, Latches) {
    let sc = w.scenario();
    let p = &sc.aps;
    let road = w.road();
    let ego = w.ego();
    let body = w.ego_body();
    let width = road.lane_width;
    let (fx, fy) = body.front();
    let on_width = fy.abs() <= width;

    let in_stop_region = road.stop_region(Route::Horizontal).contains(fx, fy);
    let stopped_now = ego.v <= p.stopped_speed;
    let to_stop_region = road.stop_region_start() - fx;
    let close_to_stop_region = on_width
        && to_stop_region > 0.0
        && to_stop_region <= ego.v * ego.v / (2.0 * p.close_braking) + p.close_margin;
    let in_intersection = body.overlaps_aabb(&road.intersection());
    let latches = Latches {
        has_entered_stop_region: w.latches().has_entered_stop_region || in_stop_region,
        has_stopped_in_stop_region: w.latches().has_stopped_in_stop_region
            || (in_stop_region && stopped_now),
        has_entered_intersection: w.latches().has_entered_intersection || in_intersection,
    };
    let highest_priority = w.queue.head() == Some(crate::priority::EGO_ID);
    let intersection_is_clear = !w.slot_facts().iter().any(|f| f.in_intersection);
    let entry = road.entry();
    let way_is_clear = intersection_is_clear
        && w.slot_others().iter().zip(w.slot_facts()).all(|(o, f)| {
            o.route != Route::Vertical
                || !o.memory.has_stopped
                || o.state.v <= p.stopped_speed
                || f.front_s > entry
        });

    let can_stop_behind_leader = w
        .leader
        .is_none_or(|(_, l)| ego.v <= safe_speed_behind(l, &sc.drivers.ego.follower, &sc.vehicle));
    let leader = w.leader.filter(|(_, l)| l.gap <= p.ahead_horizon);
    let veh_ahead = leader.is_some();
    let veh_ahead_stopped_now =
        leader.is_some_and(|(i, _)| w.slot_others()[i].state.v <= p.stopped_speed);
    let veh_ahead_too_close =
        leader.is_some_and(|(_, l)| l.gap < p.too_close_gap + p.too_close_headway * ego.v);

    let surface = road.surface(Route::Horizontal);
    let on_route = body
        .corners()
        .iter()
        .all(|&(x, y)| y.abs() <= surface.ymax && x >= surface.xmin);
    let over_speed_limit = ego.v > sc.vehicle.speed_limit + p.speed_tolerance;
    let heading_error = wrap_angle(ego.theta).abs();
    let parallel_to_lane = heading_error <= p.parallel_tolerance;
    let lane = road.lane_of(body.cy);
    let in_left_lane = lane == Some(Lane::Left);
    let in_right_lane = lane == Some(Lane::Right);
    let target_lane = lane == Some(w.target_lane());
    let lane_change_done = target_lane
        && parallel_to_lane
        && (body.cy - road.lane_centre(w.target_lane())).abs() <= p.centre_tolerance;
    let goal_reached = body.cx >= road.end();
    let wrong_way = heading_error > p.wrong_way_angle;
    let gap = sc.gap_params();
    let crossing = crate::gap::Crossing {
        front_s: fx,
        speed: ego.v,
        acceleration: gap.ego_acceleration,
        top_speed: sc.vehicle.speed_limit,
    };
    let gap_is_safe = crate::gap::gap_is_safe(w, crossing, gap.time_margin);

    let mut v = Valuation(0);
    for (ap, on) in [
        (Ap::InStopRegion, in_stop_region),
        (Ap::HasEnteredStopRegion, latches.has_entered_stop_region),
        (
            Ap::HasStoppedInStopRegion,
            latches.has_stopped_in_stop_region,
        ),
        (Ap::CloseToStopRegion, close_to_stop_region),
        (Ap::StoppedNow, stopped_now),
        (Ap::InIntersection, in_intersection),
        (Ap::HasEnteredIntersection, latches.has_entered_intersection),
        (Ap::HighestPriority, highest_priority),
        (Ap::IntersectionIsClear, intersection_is_clear),
        (Ap::VehAhead, veh_ahead),
        (Ap::VehAheadStoppedNow, veh_ahead_stopped_now),
        (Ap::VehAheadTooClose, veh_ahead_too_close),
        (Ap::OnRoute, on_route),
        (Ap::OverSpeedLimit, over_speed_limit),
        (Ap::ParallelToLane, parallel_to_lane),
        (Ap::InLeftLane, in_left_lane),
        (Ap::InRightLane, in_right_lane),
        (Ap::TargetLane, target_lane),
        (Ap::LaneChangeDone, lane_change_done),
        (Ap::GoalReached, goal_reached),
        (Ap::WrongWay, wrong_way),
        (Ap::WayIsClear, way_is_clear),
        (Ap::CanStopBehindLeader, can_stop_behind_leader),
        (Ap::GapIsSafe, gap_is_safe),
    ] {
        v.set(ap.bit(), on);
    }
    (v, latches)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_bits_and_registry_agree() {
        assert_eq!(AP_COUNT, ALL_APS.len());
        let reg = ap_registry();
        for (i, ap) in ALL_APS.iter().enumerate() {
            assert_eq!(ap.bit(), i);
            assert_eq!(reg.index(ap.name()), Some(i));
            assert_eq!(Ap::from_name(ap.name()), Some(*ap));
        }
        assert_eq!(IN_STOP_REGION, "in_stop_region");
        assert_eq!(Ap::GoalReached.name(), GOAL_REACHED);
    }

    #[test]
    fn each_world_registers_its_own_aps_at_the_same_bits() {
        let simple = ap_registry_for(WorldKind::SimpleIntersection);
        let two_way = ap_registry_for(WorldKind::TwoWayStop);
        assert_eq!(simple.index(GAP_IS_SAFE), None);
        assert_eq!(two_way.index(GAP_IS_SAFE), Some(Ap::GapIsSafe.bit()));
        for world in WorldKind::ALL {
            let (aps, reg) = (world.definition().aps, ap_registry_for(world));
            for ap in ALL_APS.iter().copied() {
                let expected = aps.contains(ap).then_some(ap.bit());
                assert_eq!(reg.index(ap.name()), expected, "{world}: {}", ap.name());
            }
            assert!(aps.contains_all(ApSet::EVERY_WORLD), "{world}");
        }
    }

    #[test]
    fn a_world_registers_its_aps_at_their_bits_whatever_the_set() {
        // a set with a hole (a world without `way_is_clear`) keeps the APs after it
        // at their bits
        let aps = ApSet::EVERY_WORLD.with(Ap::GapIsSafe);
        let without = ApSet(aps.bits() & !(1 << Ap::WayIsClear.bit()));
        let reg = ap_registry().restricted(without.bits());
        assert_eq!(reg.index(WAY_IS_CLEAR), None);
        assert_eq!(reg.index(GAP_IS_SAFE), Some(Ap::GapIsSafe.bit()));
        assert_eq!(without.iter().count(), aps.iter().count() - 1);
        assert_eq!(
            ApSet::through(Ap::InStopRegion),
            ApSet::EMPTY.with(Ap::InStopRegion)
        );
    }
}
