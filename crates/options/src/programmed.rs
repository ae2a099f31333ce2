//! The programmed (hand-written) policies: one per option and the high-level one.
//!
//! The low-level policies share one rule-following controller, the world's
//! longitudinal model (`wisemove_worlds::drivers::longitudinal_acceleration`) with the
//! scenario's `drivers.ego.follower` parameters: drive at the option's desired
//! speed, keep a safe distance to the vehicle ahead, stop at the stop point until
//! cleared (stopped in the stop region, holding priority, intersection clear; once
//! in the intersection, keep going). The steering is a lane keeper towards the
//! target lane's centre. Each option's policy sets the controller's targets:
//! - KeepLane, Follow: desired speed the limit (Follow: the leader bounds it through
//!   the safe distance), steer to the own lane's centre;
//! - Stop: the same, ending at the stop point;
//! - Wait: hold until cleared, then go;
//! - ChangeLane: steer to the other lane's centre with a gentler steering bound, once
//!   the target lane is clear ([`crate::params::ProgrammedParams::change_lane_clearance`]),
//!   keeping a safe distance to the nearest vehicle ahead in either lane.

use wisemove_worlds::drivers::{
    follower_params, leader_room, longitudinal_acceleration, safe_start_speed, Leader, Situation,
};
use wisemove_worlds::geometry::wrap_angle;
use wisemove_worlds::{Action, Ap, Lane, Route, World};

use crate::kind::{OptionKind, OptionMask};
use crate::params::{HighLevelParams, ProgrammedParams};
use crate::policy::{HighLevelPolicy, LowLevelPolicy};

/// Whether the ego may enter (or is in) the intersection: the world's rule.
fn cleared(world: &World) -> bool {
    world.ap(Ap::HasEnteredIntersection)
        || (world.ap(Ap::HasStoppedInStopRegion)
            && world.ap(Ap::HighestPriority)
            && world.ap(Ap::IntersectionIsClear))
}

/// The rule-following acceleration with `leader` and the speed limit as the
/// desired speed.
fn acceleration(world: &World, leader: Option<Leader>) -> f64 {
    let sc = world.scenario();
    let f = &sc.drivers.ego.follower;
    let front = world.ego_body().front().0;
    let entry = world.road().entry();
    let stop_point = entry - f.stop_margin;
    let situation = Situation {
        speed: world.ego().v,
        desired_speed: f.speed_fraction * sc.vehicle.speed_limit,
        leader,
        stop_distance: (!cleared(world) && front <= entry).then_some(stop_point - front),
    };
    longitudinal_acceleration(f, &situation, &sc.vehicle, sc.dt)
}

/// The steering-angle rate that steers towards lateral position `y_target` with the
/// steering angle bounded by `max_steering`.
fn steering_rate(world: &World, p: &ProgrammedParams, y_target: f64, max_steering: f64) -> f64 {
    let sc = world.scenario();
    let v = &sc.vehicle;
    let ego = world.ego();
    let offset = world.ego_body().cy - y_target;
    let bound = max_steering.min(v.max_steering);
    let wanted =
        (-p.lateral_gain * offset - p.heading_gain * wrap_angle(ego.theta)).clamp(-bound, bound);
    ((wanted - ego.psi) / sc.dt).clamp(-v.max_steering_rate, v.max_steering_rate)
}

/// Adds `0.0` so that a negative zero prints as zero in traces.
fn tidy(acc: f64, psi_dot: f64) -> Action {
    Action {
        acc: acc + 0.0,
        psi_dot: psi_dot + 0.0,
    }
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
    /// clearance, and every vehicle behind there could stop behind the ego.
    pub fn target_lane_clear(world: &World, params: &ProgrammedParams, target: Lane) -> bool {
        let sc = world.scenario();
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
                    let fp = follower_params(o.driver, sc);
                    let room = leader_room(
                        Leader {
                            gap: rear - f.front_s,
                            speed: world.ego().v,
                        },
                        fp,
                        &sc.vehicle,
                    );
                    o.state.v <= safe_start_speed(room, fp.planned_braking, fp.headway)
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
        let sc = world.scenario();
        match self.kind {
            OptionKind::KeepLane | OptionKind::Stop | OptionKind::Wait | OptionKind::Follow => {
                let leader = world.ego_leader().map(|(_, l)| l);
                let y = road.lane_centre(world.target_lane());
                tidy(
                    acceleration(world, leader),
                    steering_rate(world, &self.params, y, sc.vehicle.max_steering),
                )
            }
            OptionKind::ChangeLane => {
                let target = world.target_lane();
                let own = world.ego_lane();
                let go =
                    own == Some(target) || Self::target_lane_clear(world, &self.params, target);
                let lane = if go { target } else { target.other() };
                let leader = Self::leader_in_lanes(world, own, target);
                tidy(
                    acceleration(world, leader),
                    steering_rate(
                        world,
                        &self.params,
                        road.lane_centre(lane),
                        self.params.change_lane_max_steering,
                    ),
                )
            }
        }
    }
}

/// The programmed high-level policy, in order of precedence:
/// 1. past the stop (in or after the intersection): Follow with a vehicle ahead,
///    else KeepLane;
/// 2. stopped in the stop region: Wait;
/// 3. not stopped yet and the stop point within braking distance plus
///    [`HighLevelParams::stop_lookahead`] of driving: Stop;
/// 4. a vehicle ahead: Follow;
/// 5. KeepLane.
///
/// Each pick is taken only if available (else the next rule applies); ChangeLane
/// is never chosen (the aggressive traffic never blocks a lane for long, and a lane
/// change next to it only adds risk). If nothing matches, the first available
/// option.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgrammedHighLevel {
    /// Its parameters.
    pub params: HighLevelParams,
}

impl ProgrammedHighLevel {
    /// The programmed high-level policy with `params`.
    pub fn new(params: HighLevelParams) -> ProgrammedHighLevel {
        ProgrammedHighLevel { params }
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
}

impl HighLevelPolicy for ProgrammedHighLevel {
    fn choose(&self, world: &World, available: OptionMask, _obs: &[f32]) -> OptionKind {
        let ok = |k: OptionKind| available.contains(k);
        let ahead = world.ap(Ap::VehAhead);
        let wanted: &[(bool, OptionKind)] = &[
            (
                world.ap(Ap::HasEnteredIntersection) && ahead,
                OptionKind::Follow,
            ),
            (world.ap(Ap::HasEnteredIntersection), OptionKind::KeepLane),
            (world.ap(Ap::HasStoppedInStopRegion), OptionKind::Wait),
            (
                !world.ap(Ap::HasStoppedInStopRegion) && self.near_stop(world),
                OptionKind::Stop,
            ),
            (ahead, OptionKind::Follow),
            (true, OptionKind::KeepLane),
        ];
        wanted
            .iter()
            .find(|(when, k)| *when && ok(*k))
            .map(|(_, k)| *k)
            .or_else(|| available.iter().next())
            .unwrap_or(OptionKind::KeepLane)
    }
}
