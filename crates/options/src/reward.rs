//! The low-level reward of one option step: shaping + additional-LTL rewards +
//! terminal reward (weights in [`crate::params::LowLevelRewards`]).
//!
//! Under the `generic` profile the per-step term is [`generic`] in place of the
//! shaping (weights in [`GenericPenalty`]).
//!
//! Shaping, on every step: `−(w_speed·|v − v_ref|/v_limit + w_over·max(v − v_ref,
//! 0)/v_limit + w_lane·|y − y_target|/lane_width + w_heading·|θ|/π +
//! w_steering·|ψ|/ψ_max + w_comfort·((a/a_max)² + (ψ̇/ψ̇_max)²)/2)`, on the state
//! after the step and the input applied (`a_max` the larger of the acceleration and
//! braking bounds; KeepLane with its own speed weight, ChangeLane with its own lane
//! and heading weights). Terminal: `success` on success and when
//! the ego reaches the world's goal where the spec's `success_at_goal` holds,
//! `failure` on a collision, a traffic-rule violation or a violated precondition,
//! nothing on a timeout, the episode's timeout or the goal reached before the
//! manoeuvre (an additional-LTL violation is paid by its property's own reward).

use wisemove_worlds::geometry::wrap_angle;
use wisemove_worlds::{OutcomeKind, World};

use crate::kind::OptionKind;
use crate::params::{GenericPenalty, LowLevelRewards};
use crate::run::Termination;

/// The speed `kind` aims at on the world's current state, m/s, never above the
/// speed limit less `rewards.speed_margin` (a learner that aims at the limit itself
/// grazes the speed-limit rule and, over many runs, breaks it):
/// KeepLane and ChangeLane that top speed; Follow the vehicle ahead's speed (the
/// top speed without one); Stop the speed from which the planned braking stops at
/// the stop point (0 past it); Wait the same until the ego may enter
/// (`wisemove_worlds::drivers::ego_may_enter`: stopped, holding priority, the way
/// clear and, in `two_way_stop`, a safe gap, or already entered), the top speed
/// after. A Wait handed over short of
/// the line moves up to it while it waits, as the programmed Wait does, so that
/// its crossing starts from the line.
pub fn reference_speed(kind: OptionKind, world: &World, w: &LowLevelRewards) -> f64 {
    let sc = world.scenario();
    let limit = (sc.vehicle.speed_limit - w.speed_margin).max(0.0);
    let follower = &sc.drivers.ego.follower;
    match kind {
        OptionKind::KeepLane | OptionKind::ChangeLane => limit,
        OptionKind::Follow => world
            .ego_leader()
            .map_or(limit, |(_, l)| l.speed.min(limit)),
        OptionKind::Wait if wisemove_worlds::drivers::ego_may_enter(world) => limit,
        OptionKind::Stop | OptionKind::Wait => {
            let d = world.distance_to_intersection() - follower.stop_margin;
            (2.0 * follower.planned_braking * d.max(0.0))
                .sqrt()
                .min(limit)
        }
    }
}

/// The shaping term of the world's current state (after the step).
pub fn shaping(kind: OptionKind, world: &World, w: &LowLevelRewards) -> f64 {
    let v = &world.scenario().vehicle;
    let ego = world.ego();
    let reference = reference_speed(kind, world, w);
    let speed_error = (ego.v - reference).abs() / v.speed_limit;
    // faster than the reference costs more than slower: the reference is below the
    // limit, and the speed-limit rule ends the episode
    let over_speed = (ego.v - reference).max(0.0) / v.speed_limit;
    let t = Tracking::of(world);
    let (speed, lane, heading) = match kind {
        OptionKind::ChangeLane => (w.speed, w.change_lane_lane, w.change_lane_heading),
        OptionKind::KeepLane => (w.keep_lane_speed, w.lane, w.heading),
        _ => (w.speed, w.lane, w.heading),
    };
    -(speed * speed_error
        + w.over_speed * over_speed
        + lane * t.lane_error
        + heading * t.heading_error
        + w.steering * t.steering
        + w.comfort * t.effort)
}

/// The `generic` profile's per-step penalty on the world's current state (after
/// the step), `previous_acc` the acceleration applied the step before (formula in
/// [`GenericPenalty`]'s docs).
pub fn generic(world: &World, previous_acc: f64, w: &GenericPenalty) -> f64 {
    let v = &world.scenario().vehicle;
    let a_max = v.max_acceleration.max(v.max_braking);
    let jerk = ((world.last_action().acc - previous_acc) / (2.0 * a_max)).powi(2);
    let t = Tracking::of(world);
    -(w.effort * t.effort
        + w.jerk * jerk
        + w.steering * t.steering
        + w.lane * t.lane_error
        + w.heading * t.heading_error)
}

/// The normalised terms both per-step rewards charge, read from the world after
/// the step.
struct Tracking {
    /// The body's offset from the target lane's centre, in lane widths.
    lane_error: f64,
    /// The heading's angle to the road, in units of π.
    heading_error: f64,
    /// The steering angle, in units of its limit.
    steering: f64,
    /// The mean of the squared inputs applied, each in units of its limit.
    effort: f64,
}

impl Tracking {
    fn of(world: &World) -> Tracking {
        let v = &world.scenario().vehicle;
        let road = world.road();
        let a = world.last_action();
        Tracking {
            lane_error: (world.ego_body().cy - road.lane_centre(world.target_lane())).abs()
                / road.lane_width,
            heading_error: wrap_angle(world.ego().theta).abs() / std::f64::consts::PI,
            steering: world.ego().psi.abs() / v.max_steering,
            effort: ((a.acc / v.max_acceleration.max(v.max_braking)).powi(2)
                + (a.psi_dot / v.max_steering_rate).powi(2))
                / 2.0,
        }
    }
}

/// The terminal reward of a termination.
pub fn terminal(termination: &Termination, w: &LowLevelRewards) -> f64 {
    match termination {
        // the ego at the world's goal: the option drove it there
        Termination::Success | Termination::EpisodeEnded(OutcomeKind::Success) => w.success,
        Termination::Collision
        | Termination::RuleViolated { .. }
        | Termination::PreconditionViolated => w.failure,
        Termination::AdditionalLtl(_)
        | Termination::Timeout
        | Termination::EpisodeEnded(_)
        | Termination::GoalBeforeManoeuvre => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::OptionParams;
    use wisemove_worlds::{state_in_lane, Lane, Route, Scenario};

    /// A world with only the ego, centred in the right lane 20 m after the road's
    /// start at 5 m/s, its heading turned by `dtheta`.
    fn world_with_heading(dtheta: f64) -> World {
        let sc = Scenario::default();
        let mut world = World::new(sc.clone()).unwrap();
        let start = -world.road().half_length;
        let mut ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 5.0);
        ego.theta += dtheta;
        world.place(ego, &[], 0).unwrap();
        world
    }

    #[test]
    fn a_heading_error_at_the_parallel_tolerance_costs_a_visible_share_of_success() {
        let w = OptionParams::default().rewards;
        let straight = world_with_heading(0.0);
        let tolerance = straight.scenario().aps.parallel_tolerance;
        let turned = world_with_heading(tolerance);
        // the one-second runs of KeepLane and Follow (10 steps) held at the heading
        // tolerance lose at least a tenth of the success reward to the heading term
        for kind in [OptionKind::KeepLane, OptionKind::Follow] {
            let cost = shaping(kind, &straight, &w) - shaping(kind, &turned, &w);
            assert!(
                cost * 10.0 >= 0.1 * w.success,
                "{kind}: heading cost {cost} a step"
            );
        }
    }

    #[test]
    fn shaping_is_zero_on_the_reference_and_grows_with_the_lane_offset() {
        let w = OptionParams::default().rewards;
        let centred = world_with_heading(0.0);
        // KeepLane's reference is the speed limit less the margin: only the speed
        // term remains
        let limit = centred.scenario().vehicle.speed_limit;
        let expected = -w.keep_lane_speed * (limit - w.speed_margin - 5.0).abs() / limit;
        assert!((shaping(OptionKind::KeepLane, &centred, &w) - expected).abs() < 1e-9);
        let sc = Scenario::default();
        let mut off = World::new(sc.clone()).unwrap();
        let start = -off.road().half_length;
        let mut ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 5.0);
        ego.y += 0.5;
        off.place(ego, &[], 0).unwrap();
        let cost =
            shaping(OptionKind::KeepLane, &centred, &w) - shaping(OptionKind::KeepLane, &off, &w);
        let lane_width = off.road().lane_width;
        assert!((cost - w.lane * 0.5 / lane_width).abs() < 1e-9, "{cost}");
    }

    /// The generic penalty: nothing for a car standing centred and straight with
    /// its inputs at zero, whatever its speed and the option; each term in
    /// proportion to what it reads.
    #[test]
    fn the_generic_penalty_is_free_standing_still_and_prices_each_term() {
        let w = OptionParams::default().rewards.generic;
        let sc = Scenario::default();
        let v = &sc.vehicle;
        let at = |speed: f64, dy: f64, psi: f64| {
            let mut world = World::new(sc.clone()).unwrap();
            let start = -world.road().half_length;
            let mut ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, speed);
            ego.y += dy;
            ego.psi = psi;
            world.place(ego, &[], 0).unwrap();
            world
        };
        assert_eq!(generic(&at(0.0, 0.0, 0.0), 0.0, &w), 0.0);
        // no reference speed: driving at any speed costs nothing either
        assert_eq!(generic(&at(9.0, 0.0, 0.0), 0.0, &w), 0.0);
        let lane_width = at(0.0, 0.0, 0.0).road().lane_width;
        let off = generic(&at(0.0, 0.5, 0.0), 0.0, &w);
        assert!((off + w.lane * 0.5 / lane_width).abs() < 1e-12, "{off}");
        let turned = generic(&at(0.0, 0.0, v.max_steering / 2.0), 0.0, &w);
        assert!((turned + w.steering / 2.0).abs() < 1e-12, "{turned}");
        // the input applied last: effort, and jerk against the step before
        let mut braking = at(5.0, 0.0, 0.0);
        braking
            .step(wisemove_worlds::Action {
                acc: -v.max_braking,
                psi_dot: 0.0,
            })
            .unwrap();
        let a_max = v.max_acceleration.max(v.max_braking);
        let effort = w.effort * (v.max_braking / a_max).powi(2) / 2.0;
        let steady = generic(&braking, -v.max_braking, &w);
        let heading = w.heading * wrap_angle(braking.ego().theta).abs() / std::f64::consts::PI;
        let lane = w.lane
            * (braking.ego_body().cy - braking.road().lane_centre(braking.target_lane())).abs()
            / lane_width;
        assert!((steady + effort + heading + lane).abs() < 1e-12, "{steady}");
        let jerk = w.jerk * (v.max_braking / (2.0 * a_max)).powi(2);
        let sudden = generic(&braking, 0.0, &w);
        assert!((sudden - steady + jerk).abs() < 1e-12, "{sudden} {steady}");
    }

    /// Turned wheels cost in proportion to their angle, also at a standstill (where
    /// no other term sees them), and for every option.
    #[test]
    fn turned_wheels_cost_even_at_a_standstill() {
        let w = OptionParams::default().rewards;
        let sc = Scenario::default();
        let at = |psi: f64| {
            let mut world = World::new(sc.clone()).unwrap();
            let mut ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, -7.0, 0.0);
            ego.psi = psi;
            world.place(ego, &[], 0).unwrap();
            world
        };
        let (straight, turned) = (at(0.0), at(-sc.vehicle.max_steering / 2.0));
        for kind in OptionKind::ALL {
            let cost = shaping(kind, &straight, &w) - shaping(kind, &turned, &w);
            assert!((cost - w.steering / 2.0).abs() < 1e-9, "{kind}: {cost}");
        }
    }

    #[test]
    fn driving_faster_than_the_reference_costs_more_than_driving_slower() {
        let w = OptionParams::default().rewards;
        let sc = Scenario::default();
        let reference = sc.vehicle.speed_limit - w.speed_margin;
        let at = |v: f64| {
            let mut world = World::new(sc.clone()).unwrap();
            let start = -world.road().half_length;
            let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, v);
            world.place(ego, &[], 0).unwrap();
            shaping(OptionKind::KeepLane, &world, &w)
        };
        let (on, slower, faster) = (at(reference), at(reference - 1.0), at(reference + 1.0));
        assert!(on.abs() < 1e-9, "{on}");
        let limit = sc.vehicle.speed_limit;
        assert!(
            (slower + w.keep_lane_speed / limit).abs() < 1e-9,
            "{slower}"
        );
        assert!(
            (faster + (w.keep_lane_speed + w.over_speed) / limit).abs() < 1e-9,
            "{faster}"
        );
    }
}
