//! Starting states: the random episode start, and helpers to place vehicles by hand.
//!
//! A random start (see [`crate::World::reset`]) draws, in this order from the world's
//! seeded generator: the ego's lane and front position; the number of other vehicles
//! (uniform in `traffic.min_others..=traffic.max_others`); with probability
//! `traffic.slow_leader_probability`, a slow vehicle ahead of the ego in its lane
//! (its desired speed drawn from `traffic.slow_speed_min..=slow_speed_max`, at least
//! `traffic.slow_leader_min_gap` ahead; it is one of that number, or the only one
//! when the number is zero); for each remaining vehicle, its road, lane
//! and front position, redrawn up to `traffic.placement_attempts` times until it keeps
//! `traffic.min_start_gap` to every vehicle in its lane (otherwise it is dropped, so
//! the episode has fewer vehicles); then every speed, uniform between 0 and the
//! largest speed that lets the vehicle's driver stop at its stop point and keep a
//! safe distance to the vehicle ahead (see `drivers`), leaders first (on the
//! `two_way_stop` world's major road, which has no stop, only the second bound).
//! Others start before their stop region, at most at the speed limit.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::drivers::{follower_params, safe_speed_behind, safe_start_speed, Leader};
use crate::dynamics::VehicleState;
use crate::geometry::{Lane, Road, Route};
use crate::scenario::{DriverKind, FollowerParams, Scenario, MAX_OTHERS};

/// An other vehicle placed by hand (or by the sampler).
///
/// Other vehicles drive straight along their lane: their heading is set to the
/// road's direction and their steering to zero; the lane is the one containing the
/// body's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Its state (rear-axle position and speed are used as given).
    pub state: VehicleState,
    /// The road it drives on.
    pub route: Route,
    /// Its driver.
    pub driver: DriverKind,
}

/// The state of a vehicle driving along `route` in `lane`, centred in the lane, with
/// its front bumper at road coordinate `front_s` (m) and speed `speed` (m/s).
pub fn state_in_lane(
    scenario: &Scenario,
    route: Route,
    lane: Lane,
    front_s: f64,
    speed: f64,
) -> VehicleState {
    let road = Road::new(scenario);
    let axle_s = front_s - scenario.vehicle.length / 2.0 - scenario.vehicle.wheelbase / 2.0;
    let (x, y) = Road::from_road(route, axle_s, road.lane_centre(lane));
    VehicleState {
        x,
        y,
        theta: Road::heading(route),
        v: speed,
        psi: 0.0,
    }
}

/// A sampled episode start.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start {
    pub ego: VehicleState,
    pub ego_lane: Lane,
    pub others: [Option<Placement>; MAX_OTHERS],
    /// The slow vehicle ahead of the ego, if any: its index in `others` and its
    /// desired speed as a fraction of the limit.
    pub slow: Option<(usize, f64)>,
}

#[derive(Clone, Copy)]
struct Slot {
    route: Route,
    lane: Lane,
    front: f64,
    /// `None` for the ego.
    driver: Option<DriverKind>,
    speed: f64,
    /// A desired-speed fraction that overrides the driver's (the slow vehicle).
    speed_fraction: Option<f64>,
}

/// Draws a random start (see the module docs).
pub(crate) fn sample_start(scenario: &Scenario, rng: &mut ChaCha8Rng) -> Start {
    let road = Road::new(scenario);
    let t = &scenario.traffic;
    let length = scenario.vehicle.length;
    let ego_lane = if rng.random_bool(scenario.ego.left_lane_probability) {
        Lane::Left
    } else {
        Lane::Right
    };
    let ego_front = rng.random_range(scenario.ego.front_min..=scenario.ego.front_max);
    let mut slots = [Slot {
        route: Route::Horizontal,
        lane: ego_lane,
        front: ego_front,
        driver: None,
        speed: 0.0,
        speed_fraction: None,
    }; MAX_OTHERS + 1];
    let mut len = 1;
    let mut count = rng.random_range(t.min_others..=t.max_others);
    let mut slow = None;
    if t.max_others > 0 && rng.random_bool(t.slow_leader_probability) {
        let fraction = rng.random_range(t.slow_speed_min..=t.slow_speed_max);
        let lowest = ego_front + t.slow_leader_min_gap + length;
        if lowest <= t.front_max {
            slots[len] = Slot {
                route: Route::Horizontal,
                lane: ego_lane,
                front: rng.random_range(lowest..=t.front_max),
                driver: Some(t.driver),
                speed: 0.0,
                speed_fraction: Some(fraction),
            };
            slow = Some((len - 1, fraction));
            len += 1;
            count = count.saturating_sub(1).max(t.min_others.saturating_sub(1));
        }
    }
    for _ in 0..count {
        for _ in 0..t.placement_attempts {
            let route = if rng.random_bool(t.horizontal_probability) {
                Route::Horizontal
            } else {
                Route::Vertical
            };
            let lane = if rng.random_bool(0.5) {
                Lane::Left
            } else {
                Lane::Right
            };
            let front = rng.random_range(t.front_min..=t.front_max);
            let clear = slots[..len]
                .iter()
                .filter(|s| s.route == route && s.lane == lane)
                .all(|s| (s.front - front).abs() >= length + t.min_start_gap);
            if clear {
                slots[len] = Slot {
                    route,
                    lane,
                    front,
                    driver: Some(t.driver),
                    speed: 0.0,
                    speed_fraction: None,
                };
                len += 1;
                break;
            }
        }
    }

    // speeds, leaders first within each lane
    let mut order = [0usize; MAX_OTHERS + 1];
    for (i, o) in order.iter_mut().enumerate().take(len) {
        *o = i;
    }
    let order = &mut order[..len];
    order.sort_by(|&a, &b| {
        let (sa, sb) = (&slots[a], &slots[b]);
        (sa.route as u8, sa.lane as u8)
            .cmp(&(sb.route as u8, sb.lane as u8))
            .then(sb.front.total_cmp(&sa.front))
    });
    for k in 0..order.len() {
        let i = order[k];
        let params: &FollowerParams = match slots[i].driver {
            Some(kind) => follower_params(kind, scenario),
            None => &scenario.drivers.ego.follower,
        };
        let stop_point = road.entry() - params.stop_margin;
        let fraction = slots[i].speed_fraction.unwrap_or(params.speed_fraction);
        let mut cap = fraction * scenario.vehicle.speed_limit;
        if slots[i].route == Route::Horizontal || scenario.world.crossing_road_stops() {
            cap = cap.min(safe_start_speed(
                stop_point - slots[i].front,
                params.planned_braking,
                0.0,
            ));
        }
        if k > 0 {
            let j = order[k - 1];
            if slots[j].route == slots[i].route && slots[j].lane == slots[i].lane {
                let leader = Leader {
                    gap: slots[j].front - length - slots[i].front,
                    speed: slots[j].speed,
                };
                cap = cap.min(safe_speed_behind(leader, params, &scenario.vehicle));
            }
        }
        slots[i].speed = if cap > 0.0 {
            rng.random_range(0.0..=cap)
        } else {
            0.0
        };
    }

    let mut others = [None; MAX_OTHERS];
    for (o, s) in others.iter_mut().zip(&slots[1..len]) {
        *o = Some(Placement {
            state: state_in_lane(scenario, s.route, s.lane, s.front, s.speed),
            route: s.route,
            driver: s.driver.unwrap_or(t.driver),
        });
    }
    Start {
        ego: state_in_lane(
            scenario,
            Route::Horizontal,
            ego_lane,
            ego_front,
            slots[0].speed,
        ),
        ego_lane,
        others,
        slow,
    }
}
