//! The programmed (hand-written) policies: one per option and the high-level one.
//!
//! Options are manoeuvres: each programmed low-level policy does its own job and
//! nothing else, so choosing the wrong option at the wrong time has consequences
//! (a collision, a rule violation, a timeout) and the high-level choice is a real
//! decision. The longitudinal part is the world's rule-following model
//! (`wisemove_worlds::drivers::ego_acceleration`, the scenario's
//! `drivers.ego.follower`) with the obstacles each manoeuvre respects; the steering
//! is a lane keeper towards the target lane's centre:
//! - KeepLane: the reference speed in its lane; it neither stops at the stop line
//!   nor slows for a vehicle ahead;
//! - Stop: brake to a full stop at the stop point in the stop region (or behind the
//!   vehicle ahead, if that comes first);
//! - Wait: hold at the stop point until the ego may enter
//!   (`wisemove_worlds::drivers::ego_may_enter`: stopped, holding priority, the
//!   way clear as far as it can see and, in `two_way_stop`, a safe gap), then
//!   drive into the intersection;
//! - Follow: the reference speed bounded by a safe distance to the vehicle ahead
//!   (it does not stop at the stop line);
//! - ChangeLane: steer to the other lane's centre with a gentler steering bound once
//!   the target lane has room ([`crate::params::ProgrammedParams::change_lane_clearance`]),
//!   keeping a safe distance to the nearest vehicle ahead in either lane.

use wisemove_worlds::drivers::{
    ego_may_enter, rule_following_action, safe_speed_behind, Leader, Steering,
};
use wisemove_worlds::scenario::FollowerParams;
use wisemove_worlds::{Action, Ap, Lane, Route, Scenario, World};

use crate::kind::{OptionKind, OptionMask};
use crate::params::{HighLevelParams, ProgrammedParams};
use crate::policy::{HighLevelPolicy, LowLevelPolicy};

/// The lane keeper of the programmed options, with the steering angle bounded by
/// `max_steering`.
fn steering(p: &ProgrammedParams, max_steering: f64) -> Steering {
    Steering {
        lateral_gain: p.lateral_gain,
        heading_gain: p.heading_gain,
        max_steering,
    }
}

/// The following parameters the programmed policies assume of another driver: the
/// default scenario's aggressive driver (the default traffic), since what a driver
/// is and how the traffic is set up are hidden from the ego.
pub fn nominal_follower() -> &'static FollowerParams {
    static NOMINAL: std::sync::LazyLock<FollowerParams> =
        std::sync::LazyLock::new(|| Scenario::default().drivers.aggressive);
    &NOMINAL
}

/// The programmed low-level policy of one option.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgrammedLowLevel {
    /// Which option it drives.
    pub kind: OptionKind,
    /// Its parameters.
    pub params: ProgrammedParams,
}

impl ProgrammedLowLevel {
    /// The programmed policy of `kind`.
    pub fn new(kind: OptionKind, params: ProgrammedParams) -> ProgrammedLowLevel {
        ProgrammedLowLevel { kind, params }
    }

    /// Whether the ego may move over to `target`: no vehicle there within the
    /// clearance, and every vehicle behind there could stop behind the ego. The ego
    /// cannot see a driver's kind nor the traffic's parameters, so a vehicle behind
    /// is assumed to follow as the default scenario's aggressive driver does
    /// ([`nominal_follower`]).
    pub fn target_lane_clear(world: &World, params: &ProgrammedParams, target: Lane) -> bool {
        let sc = world.scenario();
        let fp = nominal_follower();
        let body = world.ego_body();
        let (front, rear) = (body.front().0, body.rear().0);
        let c = params.change_lane_clearance;
        world
            .others()
            .iter()
            .zip(world.other_facts())
            .filter(|(o, _)| o.route == Route::Horizontal && o.lane == target)
            .all(|(o, f)| {
                if f.rear_s >= front + c {
                    true
                } else if f.front_s <= rear - c {
                    let ego = Leader {
                        gap: rear - f.front_s,
                        speed: world.ego().v,
                    };
                    o.state.v <= safe_speed_behind(ego, fp, &sc.vehicle)
                } else {
                    false
                }
            })
    }

    /// The nearest vehicle ahead in the own lane or in `target`.
    fn leader_in_lanes(world: &World, own: Option<Lane>, target: Lane) -> Option<Leader> {
        let front = world.ego_body().front().0;
        let cx = world.ego_body().cx;
        world
            .others()
            .iter()
            .zip(world.other_facts())
            .filter(|(o, f)| {
                o.route == Route::Horizontal
                    && (Some(o.lane) == own || o.lane == target)
                    && f.body.cx > cx
            })
            .map(|(o, f)| Leader {
                gap: f.rear_s - front,
                speed: o.state.v,
            })
            .min_by(|a, b| a.gap.total_cmp(&b.gap))
    }
}

impl LowLevelPolicy for ProgrammedLowLevel {
    fn act(&self, world: &World, _obs: &[f32]) -> Action {
        let road = world.road();
        let max_steering = world.scenario().vehicle.max_steering;
        let leader = world.ego_leader().map(|(_, l)| l);
        let lane_centre = road.lane_centre(world.target_lane());
        let keep_lane = |leader: Option<Leader>, hold: bool| {
            rule_following_action(
                world,
                leader,
                hold,
                lane_centre,
                steering(&self.params, max_steering),
            )
        };
        match self.kind {
            OptionKind::KeepLane => keep_lane(None, false),
            OptionKind::Stop => keep_lane(leader, true),
            OptionKind::Wait => keep_lane(leader, !ego_may_enter(world)),
            OptionKind::Follow => keep_lane(leader, false),
            OptionKind::ChangeLane => {
                let target = world.target_lane();
                let own = world.ego_lane();
                let go =
                    own == Some(target) || Self::target_lane_clear(world, &self.params, target);
                let lane = if go { target } else { target.other() };
                let leader = Self::leader_in_lanes(world, own, target);
                rule_following_action(
                    world,
                    leader,
                    false,
                    road.lane_centre(lane),
                    steering(&self.params, self.params.change_lane_max_steering),
                )
            }
        }
    }
}

/// The programmed high-level policy, the hand-written behaviour planner. In order
/// of precedence:
/// 1. in or past the intersection: Follow when the vehicle ahead matters (see
///    below), else KeepLane;
/// 2. stopped in the stop region: Wait;
/// 3. not stopped yet and the stop point within braking distance plus
///    [`HighLevelParams::stop_lookahead`] of driving: Stop;
/// 4. a vehicle ahead that matters, i.e. the ego would close in to within its
///    braking distance during one more option run
///    ([`HighLevelParams::leader_lookahead`]): ChangeLane when the leader is slow
///    ([`HighLevelParams::slow_leader_fraction`]), there is room for the change
///    before the stop region and the other lane has room; else Follow (or Stop, which
///    also keeps the distance, when Follow is not available yet);
/// 5. in the left lane with room for a change before the stop
///    ([`HighLevelParams::prefer_right_lane`]): ChangeLane;
/// 6. KeepLane.
///
/// Each pick is taken only if available (else the next rule applies); if nothing
/// matches, the first available option.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgrammedHighLevel {
    /// Its parameters.
    pub params: HighLevelParams,
    /// The programmed low-level parameters (ChangeLane's clearance test).
    pub programmed: ProgrammedParams,
}

impl ProgrammedHighLevel {
    /// The programmed high-level policy with `params`.
    pub fn new(params: HighLevelParams, programmed: ProgrammedParams) -> ProgrammedHighLevel {
        ProgrammedHighLevel { params, programmed }
    }

    fn near_stop(&self, world: &World) -> bool {
        let f = &world.scenario().drivers.ego.follower;
        let v = world.ego().v;
        let to_stop = world.distance_to_intersection() - f.stop_margin;
        to_stop
            <= v * v / (2.0 * f.planned_braking)
                + v * self.params.stop_lookahead
                + self.params.stop_margin
    }

    /// The vehicle ahead, if the ego would come within its braking distance of it
    /// during `leader_lookahead` more seconds at its speed.
    fn leader_matters(&self, world: &World) -> Option<Leader> {
        let f = &world.scenario().drivers.ego.follower;
        let v = world.ego().v;
        let (_, leader) = world.ego_leader()?;
        let closing = (v - leader.speed).max(0.0);
        let needed = f.min_gap
            + closing * closing / (2.0 * f.planned_braking)
            + v * (self.params.leader_lookahead + f.headway);
        (leader.gap <= needed).then_some(leader)
    }

    /// Whether a slow `leader` is worth passing and the lane change fits
    /// ([`Self::change_fits`]).
    fn worth_passing(&self, world: &World, leader: Leader) -> bool {
        let limit = world.scenario().vehicle.speed_limit;
        leader.speed < self.params.slow_leader_fraction * limit && self.change_fits(world)
    }

    /// Whether a lane change fits before the stop region (during
    /// [`HighLevelParams::change_lane_time`] the ego may accelerate towards the limit,
    /// and must still be able to stop before the stop region after it) and the
    /// other lane has room.
    fn change_fits(&self, world: &World) -> bool {
        let sc = world.scenario();
        let f = &sc.drivers.ego.follower;
        let limit = sc.vehicle.speed_limit;
        let (v, t) = (world.ego().v, self.params.change_lane_time);
        let v_end = (v + f.max_acceleration * t).min(limit);
        let needed = (v + v_end) / 2.0 * t
            + v_end * v_end / (2.0 * f.planned_braking)
            + self.params.change_lane_margin;
        !world.ap(Ap::HasEnteredStopRegion)
            && world.distance_to_stop_region() >= needed
            && world.ego_lane().is_some_and(|l| {
                ProgrammedLowLevel::target_lane_clear(world, &self.programmed, l.other())
            })
    }
}

impl HighLevelPolicy for ProgrammedHighLevel {
    fn choose(&self, world: &World, available: OptionMask, _obs: &[f32]) -> OptionKind {
        let ok = |k: OptionKind| available.contains(k);
        let entered = world.ap(Ap::HasEnteredIntersection);
        let stopped = world.ap(Ap::HasStoppedInStopRegion);
        let leader = self.leader_matters(world);
        let wanted: &[(bool, OptionKind)] = &[
            (entered && leader.is_some(), OptionKind::Follow),
            (entered, OptionKind::KeepLane),
            (stopped && world.ap(Ap::InStopRegion), OptionKind::Wait),
            (!stopped && self.near_stop(world), OptionKind::Stop),
            (
                leader.is_some_and(|l| self.worth_passing(world, l)),
                OptionKind::ChangeLane,
            ),
            (
                self.params.prefer_right_lane
                    && world.ego_lane() == Some(Lane::Left)
                    && self.change_fits(world),
                OptionKind::ChangeLane,
            ),
            (leader.is_some(), OptionKind::Follow),
            (leader.is_some() && !stopped, OptionKind::Stop),
            (true, OptionKind::KeepLane),
        ];
        wanted
            .iter()
            .find(|(when, k)| *when && ok(*k))
            .map(|(_, k)| *k)
            .or_else(|| available.iter().next())
            .expect("a hierarchy offers at least one option on every state")
    }
}
