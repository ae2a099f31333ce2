//! The drivers: the rule-following longitudinal model of the other vehicles
//! (aggressive, passive, random), the programmed ego driver and the random ego
//! driver.
//!
//! # The longitudinal model
//!
//! Parameters ([`FollowerParams`]): desired speed (`speed_fraction` × limit), standstill
//! gap `g0` (`min_gap`), planned braking `b` (`planned_braking`), time headway `h`,
//! the stop point (`stop_margin` before the entry line), the wait at the stop and
//! the creep speed.
//!
//! On each step the driver picks the largest next speed `v'` that is at most its
//! desired speed and *safe* for every obstacle ahead: the vehicle ahead in its lane
//! (treated as able to brake as hard as any vehicle can, `B = max_braking`) and, until
//! it is cleared to go, its stop point (an obstacle that never moves). Safe means
//! that after this step, at the speed `v'`, it could still stop with braking `b`
//! before the obstacle's own stopping point less `g0`:
//!
//! `(v + v')/2 · dt + v'²/(2b) + h·v' ≤ gap − g0 + v_lead²/(2B)`.
//!
//! Because `b ≤ B`, braking at `b` from a safe state leads to a safe state, so a safe
//! speed always exists within the braking bound and two such drivers never
//! collide; the stop point is never passed until the driver is cleared. A safe
//! target below `creep_speed` becomes a full stop (so stops are real stops, v = 0).
//!
//! Cleared to go: the driver has stopped in its stop region, has waited its
//! `stop_wait`, holds priority (heads the all-way-stop queue) and the intersection is
//! clear of every other vehicle. Once cleared it stays cleared.
//! It never changes lanes and never yields to the ego beyond the priority rule.

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::aps::Ap;
use crate::dynamics::Action;
use crate::geometry::{wrap_angle, Road};
use crate::scenario::{DriverKind, FollowerParams, Scenario, VehicleParams};
use crate::world::World;

/// The vehicle ahead of a driver in its lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leader {
    /// Bumper-to-bumper gap, m.
    pub gap: f64,
    /// Its speed along the lane, m/s.
    pub speed: f64,
}

/// What a longitudinal driver sees on one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Situation {
    /// Own speed, m/s.
    pub speed: f64,
    /// Desired speed, m/s.
    pub desired_speed: f64,
    /// The vehicle ahead in its lane, if any.
    pub leader: Option<Leader>,
    /// Distance from the front bumper to the stop point, m, while the driver must stop
    /// (`None` once cleared to go).
    pub stop_distance: Option<f64>,
}

/// The largest next speed `v'` with `(v + v')/2 · dt + v'²/(2b) + h·v' ≤ room`
/// (0 if none).
pub fn safe_next_speed(room: f64, v: f64, braking: f64, headway: f64, dt: f64) -> f64 {
    let c = dt / 2.0 + headway;
    let disc = (braking * c).powi(2) + 2.0 * braking * (room - v * dt / 2.0);
    if disc <= 0.0 {
        return 0.0;
    }
    (disc.sqrt() - braking * c).max(0.0)
}

/// The largest speed `v` with `v²/(2b) + h·v ≤ room`: the fastest a vehicle may
/// start with so that its next step has a safe speed (0 if none).
pub fn safe_start_speed(room: f64, braking: f64, headway: f64) -> f64 {
    let disc = (braking * headway).powi(2) + 2.0 * braking * room;
    if disc <= 0.0 {
        return 0.0;
    }
    (disc.sqrt() - braking * headway).max(0.0)
}

/// The room `gap − g0 + v_lead²/(2B)` a leader leaves.
pub fn leader_room(leader: Leader, params: &FollowerParams, vehicle: &VehicleParams) -> f64 {
    leader.gap - params.min_gap + leader.speed * leader.speed / (2.0 * vehicle.max_braking)
}

/// The acceleration the model picks in `situation`, within the driver's and the
/// vehicle's bounds and never below `-v/dt`.
pub fn longitudinal_acceleration(
    params: &FollowerParams,
    situation: &Situation,
    vehicle: &VehicleParams,
    dt: f64,
) -> f64 {
    let v = situation.speed;
    let mut target = situation.desired_speed;
    if let Some(leader) = situation.leader {
        let room = leader_room(leader, params, vehicle);
        target = target.min(safe_next_speed(
            room,
            v,
            params.planned_braking,
            params.headway,
            dt,
        ));
    }
    if let Some(distance) = situation.stop_distance {
        target = target.min(safe_next_speed(
            distance,
            v,
            params.planned_braking,
            0.0,
            dt,
        ));
    }
    if target < params.creep_speed && target < situation.desired_speed {
        target = 0.0;
    }
    ((target - v) / dt)
        .max(-vehicle.max_braking)
        .min(params.max_acceleration)
        .max(-v / dt)
}

/// What a rule-following driver remembers between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverMemory {
    /// It has stopped in its stop region.
    pub has_stopped: bool,
    /// It is cleared to enter the intersection (stays so).
    pub go: bool,
    /// Steps it has spent stopped in its stop region.
    pub stopped_steps: u32,
    /// Steps it must spend stopped there before it may go.
    pub wait_steps: u32,
    /// Its current desired speed as a fraction of the limit.
    pub speed_fraction: f64,
}

impl DriverMemory {
    /// A fresh memory for a driver of `kind` (random drivers draw their desired speed).
    pub fn new(kind: DriverKind, scenario: &Scenario, rng: &mut ChaCha8Rng) -> DriverMemory {
        let params = follower_params(kind, scenario);
        let speed_fraction = match kind {
            DriverKind::Random => {
                rng.random_range(scenario.drivers.random.min_speed_fraction..=1.0)
            }
            DriverKind::Aggressive | DriverKind::Passive => params.speed_fraction,
        };
        DriverMemory {
            has_stopped: false,
            go: false,
            stopped_steps: 0,
            wait_steps: seconds_to_steps(params.stop_wait, scenario.dt),
            speed_fraction,
        }
    }
}

impl Default for DriverMemory {
    fn default() -> Self {
        DriverMemory {
            has_stopped: false,
            go: false,
            stopped_steps: 0,
            wait_steps: 0,
            speed_fraction: 1.0,
        }
    }
}

/// Whole steps covering `seconds`.
pub fn seconds_to_steps(seconds: f64, dt: f64) -> u32 {
    (seconds / dt).ceil() as u32
}

/// The longitudinal parameters of a driver kind.
pub fn follower_params(kind: DriverKind, scenario: &Scenario) -> &FollowerParams {
    match kind {
        DriverKind::Aggressive => &scenario.drivers.aggressive,
        DriverKind::Passive => &scenario.drivers.passive,
        DriverKind::Random => &scenario.drivers.random.base,
    }
}

/// The programmed ego driver: the same rules as the aggressive driver (with the
/// ego's own [`crate::scenario::EgoDriverParams`]) plus a lane keeper that steers
/// towards the target lane's centre. It stops in the stop region and enters the
/// intersection only after it has stopped, holds `highest_priority` and the
/// intersection is clear; once it has entered it keeps going. Deterministic.
pub fn programmed_ego_action(world: &World) -> Action {
    let scenario = world.scenario();
    let p = &scenario.drivers.ego;
    let vehicle = &scenario.vehicle;
    let dt = scenario.dt;
    let ego = world.ego();
    let road = world.road();
    let go = world.ap(Ap::HasEnteredIntersection)
        || (world.ap(Ap::HasStoppedInStopRegion)
            && world.ap(Ap::HighestPriority)
            && world.ap(Ap::IntersectionIsClear));
    let front = world.ego_body().front();
    let stop_point = road.entry() - p.follower.stop_margin;
    let situation = Situation {
        speed: ego.v,
        desired_speed: p.follower.speed_fraction * vehicle.speed_limit,
        leader: world.ego_leader().map(|(_, leader)| leader),
        stop_distance: (!go && front.0 <= road.entry()).then_some(stop_point - front.0),
    };
    let acc = longitudinal_acceleration(&p.follower, &situation, vehicle, dt);
    let centre = world.ego_body();
    let offset = centre.cy - road.lane_centre(world.target_lane());
    let heading_error = wrap_angle(ego.theta - Road::heading(crate::geometry::Route::Horizontal));
    let psi_wanted = (-p.lateral_gain * offset - p.heading_gain * heading_error)
        .clamp(-vehicle.max_steering, vehicle.max_steering);
    let psi_dot =
        ((psi_wanted - ego.psi) / dt).clamp(-vehicle.max_steering_rate, vehicle.max_steering_rate);
    // `+ 0.0` turns a negative zero into zero, for tidy traces
    Action {
        acc: acc + 0.0,
        psi_dot: psi_dot + 0.0,
    }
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

    fn params() -> (FollowerParams, VehicleParams) {
        let s = Scenario::default();
        (s.drivers.aggressive.clone(), s.vehicle.clone())
    }

    #[test]
    fn safe_speeds_solve_their_inequalities() {
        let (b, h, dt) = (1.5, 0.5, 0.1);
        for &(room, v) in &[(10.0, 5.0), (2.0, 1.0), (50.0, 11.0)] {
            let w = safe_next_speed(room, v, b, h, dt);
            let used = (v + w) / 2.0 * dt + w * w / (2.0 * b) + h * w;
            assert!((used - room).abs() < 1e-9, "{room} {v} {w} {used}");
        }
        assert_eq!(safe_next_speed(-1.0, 2.0, b, h, dt), 0.0);
        let w = safe_start_speed(10.0, b, h);
        assert!((w * w / (2.0 * b) + h * w - 10.0).abs() < 1e-9);
    }

    #[test]
    fn a_driver_alone_stops_at_its_stop_point_and_stays_there() {
        let (p, vehicle) = (params().0, params().1);
        let dt = 0.1;
        // start 40 m before the stop point at the speed limit: 40 m suffices at 1.5 m/s²
        let mut s = 0.0;
        let mut v: f64 = vehicle.speed_limit;
        let stop = 40.0;
        let mut stopped_at = None;
        for k in 0..400 {
            let sit = Situation {
                speed: v,
                desired_speed: vehicle.speed_limit,
                leader: None,
                stop_distance: Some(stop - s),
            };
            let a = longitudinal_acceleration(&p, &sit, &vehicle, dt);
            assert!(a >= -vehicle.max_braking - 1e-12 && a <= p.max_acceleration + 1e-12);
            s += v * dt + 0.5 * a * dt * dt;
            v = (v + a * dt).max(0.0);
            assert!(s <= stop + 1e-9, "passed the stop point at step {k}: {s}");
            if v == 0.0 && stopped_at.is_none() {
                stopped_at = Some(s);
            }
        }
        let at = stopped_at.expect("it stops");
        assert!(stop - at < 0.5, "stopped {} m short", stop - at);
        assert!(stop - s < 0.05, "ends {} m short", stop - s);
    }

    #[test]
    fn a_follower_never_hits_a_leader_that_brakes_as_hard_as_possible() {
        let (p, vehicle) = (params().0, params().1);
        let dt = 0.1;
        // leader at the speed limit brakes at full force to a stop at step 30
        let (mut sl, mut vl) = (20.0, vehicle.speed_limit);
        let start_room = 20.0 - p.min_gap + vl * vl / (2.0 * vehicle.max_braking);
        let (mut sf, mut vf) = (
            0.0,
            safe_start_speed(start_room, p.planned_braking, p.headway),
        );
        let mut min_gap = f64::INFINITY;
        for k in 0..300 {
            let sit = Situation {
                speed: vf,
                desired_speed: vehicle.speed_limit,
                leader: Some(Leader {
                    gap: sl - sf,
                    speed: vl,
                }),
                stop_distance: None,
            };
            let af = longitudinal_acceleration(&p, &sit, &vehicle, dt);
            let al = if k >= 30 {
                (-vehicle.max_braking).max(-vl / dt)
            } else {
                0.0
            };
            sf += vf * dt + 0.5 * af * dt * dt;
            vf = (vf + af * dt).max(0.0);
            sl += vl * dt + 0.5 * al * dt * dt;
            vl = (vl + al * dt).max(0.0);
            min_gap = min_gap.min(sl - sf);
        }
        assert!(min_gap >= p.min_gap - 1e-9, "gap fell to {min_gap}");
        assert!(
            sl - sf < p.min_gap + 0.5,
            "closes up behind the stopped leader"
        );
    }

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
