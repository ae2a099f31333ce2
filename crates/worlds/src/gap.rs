//! Gap acceptance at the `two_way_stop` world's major road.
//!
//! The conflict zone is the intersection square: the minor (horizontal) road crosses
//! both lanes of the major (vertical) road there. A minor-road vehicle whose front
//! is at road coordinate `front_s`, moving at `speed`, *accepts the gap* with margin
//! `m` when, for every major-road vehicle whose rear has not yet left the zone,
//!
//! `earliest_arrival > clearing_time + m`,
//!
//! where `clearing_time` is how long the minor-road vehicle needs until its rear has
//! left the zone, accelerating at its rate `a` up to its top speed (the limit for
//! the ego, its desired speed for an other driver), and
//! `earliest_arrival` is the soonest the major-road vehicle's front can reach the
//! zone, accelerating at `vehicle.max_acceleration` up to the limit plus
//! `aps.speed_tolerance` (no driver is faster); a major-road vehicle already in the
//! zone makes every gap unsafe. Both are worst cases, so a gap accepted by a
//! vehicle that then drives as assumed stays accepted: no major-road driver can
//! close it.

use crate::geometry::Route;
use crate::world::World;

/// How long a vehicle at `speed` needs to cover `distance` (m), accelerating at
/// `acceleration` up to `top_speed`; infinite when it can never get there.
pub fn travel_time(distance: f64, speed: f64, acceleration: f64, top_speed: f64) -> f64 {
    if distance <= 0.0 {
        return 0.0;
    }
    let speed = speed.max(0.0);
    if speed >= top_speed || acceleration <= 0.0 {
        return if speed > 0.0 {
            distance / speed
        } else {
            f64::INFINITY
        };
    }
    // distance covered while reaching the top speed
    let ramp = (top_speed * top_speed - speed * speed) / (2.0 * acceleration);
    if distance <= ramp {
        ((speed * speed + 2.0 * acceleration * distance).sqrt() - speed) / acceleration
    } else {
        (top_speed - speed) / acceleration + (distance - ramp) / top_speed
    }
}

/// How a minor-road vehicle would cross: where it is and how it drives off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Its front bumper's horizontal road coordinate, m.
    pub front_s: f64,
    /// Its speed, m/s.
    pub speed: f64,
    /// The acceleration it drives off with, m/s².
    pub acceleration: f64,
    /// The speed it accelerates up to, m/s.
    pub top_speed: f64,
}

/// Whether a minor-road vehicle crossing as `crossing` says accepts the major
/// road's gap with margin `margin`, s (see the module docs). True in a world
/// without a major road.
pub fn gap_is_safe(world: &World, crossing: Crossing, margin: f64) -> bool {
    let sc = world.scenario();
    if sc.world.crossing_road_stops() {
        return true;
    }
    let road = world.road();
    let (entry, exit) = (road.entry(), road.exit());
    let clear = travel_time(
        exit + sc.vehicle.length - crossing.front_s,
        crossing.speed,
        crossing.acceleration,
        crossing.top_speed,
    );
    let fastest = sc.vehicle.speed_limit + sc.aps.speed_tolerance;
    world
        .slot_others()
        .iter()
        .zip(world.slot_facts())
        .filter(|(v, f)| v.route == Route::Vertical && f.rear_s < exit)
        .all(|(v, f)| {
            f.front_s <= entry
                && travel_time(
                    entry - f.front_s,
                    v.state.v,
                    sc.vehicle.max_acceleration,
                    fastest,
                ) > clear + margin
        })
}

/// The earliest time, s, at which true major-road vehicle `i` (an index in
/// [`World::true_others`]) can reach the conflict zone: 0 inside it, infinite once past
/// it or for a vehicle on the minor road.
pub fn earliest_arrival(world: &World, i: usize) -> f64 {
    let sc = world.scenario();
    let (v, f) = (&world.true_others()[i], &world.true_other_facts()[i]);
    let road = world.road();
    if v.route != Route::Vertical || f.rear_s >= road.exit() {
        return f64::INFINITY;
    }
    travel_time(
        road.entry() - f.front_s,
        v.state.v,
        sc.vehicle.max_acceleration,
        sc.vehicle.speed_limit + sc.aps.speed_tolerance,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn travel_time_covers_the_ramp_and_the_cruise() {
        // from rest at 2 m/s²: 4 m take 2 s
        assert!((travel_time(4.0, 0.0, 2.0, 10.0) - 2.0).abs() < 1e-12);
        // at the top speed already
        assert!((travel_time(20.0, 10.0, 2.0, 10.0) - 2.0).abs() < 1e-12);
        // ramp 0 → 10 m/s covers 25 m in 5 s, then 25 m more at 10 m/s
        assert!((travel_time(50.0, 0.0, 2.0, 10.0) - 7.5).abs() < 1e-12);
        assert_eq!(travel_time(-1.0, 3.0, 2.0, 10.0), 0.0);
        assert_eq!(travel_time(5.0, 0.0, 0.0, 10.0), f64::INFINITY);
    }
}
