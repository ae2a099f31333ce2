//! The two programmed egos: the rule-following ego driver ([`programmed_ego_action`],
//! built from the pieces the programmed options share: [`ego_may_enter`],
//! [`ego_acceleration`], [`lane_keeping_rate`], [`rule_following_action`]) and the
//! random one ([`RandomEgo`]).

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{longitudinal_acceleration, Leader, Situation};
use crate::aps::Ap;
use crate::dynamics::Action;
use crate::geometry::{wrap_angle, Road, Route};
use crate::scenario::VehicleParams;
use crate::world::World;

/// Whether the ego may enter (or is in) the intersection by the rule and by what it
/// sees: it has entered already, or it has stopped in its stop region, holds
/// `highest_priority` and `way_is_clear` and (`two_way_stop`) `gap_is_safe`. The one definition of "cleared to enter"
/// for the programmed ego driver and the programmed Wait option.
pub fn ego_may_enter(world: &World) -> bool {
    world.ap(Ap::HasEnteredIntersection)
        || (world.ap(Ap::HasStoppedInStopRegion)
            && world.ap(Ap::InStopRegion)
            && world.ap(Ap::HighestPriority)
            && world.ap(Ap::WayIsClear)
            && world.ap(Ap::GapIsSafe))
}

/// The steering-angle rate of a lane keeper that steers the ego towards lateral
/// position `y_target` (the centre line of a lane), with the steering angle demand
/// `−lateral_gain · offset − heading_gain · heading error` bounded by
/// `max_steering` (and the vehicle's bound).
pub fn lane_keeping_rate(
    world: &World,
    y_target: f64,
    lateral_gain: f64,
    heading_gain: f64,
    max_steering: f64,
) -> f64 {
    let vehicle = &world.scenario().vehicle;
    let dt = world.scenario().dt;
    let ego = world.ego();
    let offset = world.ego_body().cy - y_target;
    let heading_error = wrap_angle(ego.theta - Road::heading(Route::Horizontal));
    let bound = max_steering.min(vehicle.max_steering);
    let psi_wanted = (-lateral_gain * offset - heading_gain * heading_error).clamp(-bound, bound);
    ((psi_wanted - ego.psi) / dt).clamp(-vehicle.max_steering_rate, vehicle.max_steering_rate)
}

/// The ego's rule-following acceleration ([`longitudinal_acceleration`] with the
/// scenario's `drivers.ego.follower`): desired speed its speed fraction of the
/// limit, `leader` kept at a safe distance, and the stop point held while `hold`.
pub fn ego_acceleration(world: &World, leader: Option<Leader>, hold: bool) -> f64 {
    let sc = world.scenario();
    let f = &sc.drivers.ego.follower;
    let front = world.ego_body().front().0;
    let entry = world.road().entry();
    let situation = Situation {
        speed: world.ego().v,
        desired_speed: f.speed_fraction * sc.vehicle.speed_limit,
        leader,
        stop_distance: (hold && front <= entry).then_some(entry - f.stop_margin - front),
        noise: 0.0,
    };
    longitudinal_acceleration(f, &situation, &sc.vehicle, sc.dt)
}

/// How a lane keeper steers (see [`lane_keeping_rate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steering {
    /// Steering angle per metre of lateral offset, rad/m.
    pub lateral_gain: f64,
    /// Steering angle per radian of heading error.
    pub heading_gain: f64,
    /// Bound on the steering angle demand, rad (the vehicle's bound applies too).
    pub max_steering: f64,
}

/// The rule-following ego's action, the one definition shared by the programmed ego
/// driver and the programmed options: [`ego_acceleration`] with `leader` and `hold`,
/// and a lane keeper ([`lane_keeping_rate`]) steering towards lateral position
/// `y_target` as `steering` says. A negative zero input is returned as zero (for tidy
/// traces).
pub fn rule_following_action(
    world: &World,
    leader: Option<Leader>,
    hold: bool,
    y_target: f64,
    steering: Steering,
) -> Action {
    let acc = ego_acceleration(world, leader, hold);
    let psi_dot = lane_keeping_rate(
        world,
        y_target,
        steering.lateral_gain,
        steering.heading_gain,
        steering.max_steering,
    );
    // `+ 0.0` turns a negative zero into zero
    Action {
        acc: acc + 0.0,
        psi_dot: psi_dot + 0.0,
    }
}

/// The programmed ego driver, the monolithic hand-coded planner: it keeps its lane
/// at the ego's desired speed, keeps a safe distance to the vehicle ahead, stops in
/// the stop region and enters the intersection only when [`ego_may_enter`]; once it
/// has entered it keeps going. Deterministic. The programmed Wait option drives the
/// same way ([`rule_following_action`]), with its own steering gains.
pub fn programmed_ego_action(world: &World) -> Action {
    let p = &world.scenario().drivers.ego;
    let leader = world.ego_leader().map(|(_, leader)| leader);
    rule_following_action(
        world,
        leader,
        !ego_may_enter(world),
        world.road().lane_centre(world.target_lane()),
        Steering {
            lateral_gain: p.lateral_gain,
            heading_gain: p.heading_gain,
            max_steering: world.scenario().vehicle.max_steering,
        },
    )
}

/// The random ego driver: each input drawn uniformly from its bounds by its own
/// seeded generator (independent of the world's).
#[derive(Clone, Debug)]
pub struct RandomEgo {
    rng: ChaCha8Rng,
}

impl RandomEgo {
    /// A random driver seeded with `seed`.
    pub fn new(seed: u64) -> RandomEgo {
        RandomEgo {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The next random action.
    pub fn act(&mut self, vehicle: &VehicleParams) -> Action {
        Action {
            acc: self
                .rng
                .random_range(-vehicle.max_braking..=vehicle.max_acceleration),
            psi_dot: self
                .rng
                .random_range(-vehicle.max_steering_rate..=vehicle.max_steering_rate),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_ego_actions_are_seeded_and_within_bounds() {
        let v = VehicleParams::default();
        let mut a = RandomEgo::new(7);
        let mut b = RandomEgo::new(7);
        for _ in 0..100 {
            let x = a.act(&v);
            assert_eq!(x, b.act(&v));
            assert!(x.acc.abs() <= 2.0 && x.psi_dot.abs() <= 1.0);
        }
    }
}
