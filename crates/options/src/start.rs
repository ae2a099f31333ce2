//! The option environments' starting states (docs/architecture.md, Options), drawn from a seeded
//! generator. Each attempt resets the world on a fresh seed (random traffic), then
//! places the ego by hand among that traffic; an attempt is rejected when a body
//! would overlap, an other vehicle behind the ego could not stop behind it, the
//! option is not available, or its own condition is not met.
//!
//! - KeepLane: either lane, before the stop region (at least
//!   `starts.keep_lane_stop_distance` before it) or after the intersection, moving.
//! - Stop: before the stop region, moving, able to stop at the stop point.
//! - Wait: the ego drives to the stop with the world's programmed driver until it
//!   has stopped in the stop region; with `starts.wait_needs_traffic`, another
//!   vehicle must then be queued ahead of it or crossing (so it may not go at once).
//! - Follow: behind a vehicle on the horizontal road, in its lane, the gap in
//!   `[starts.follow_gap_min, starts.follow_gap_max]`.
//! - ChangeLane: either lane, before the stop region or after the intersection,
//!   at `starts.change_lane_min_speed` at least, with room for
//!   `starts.change_lane_room` seconds of driving before the stop region or the
//!   road's end, and the other lane clear for the change (as the programmed policy
//!   judges it: a lane change is started where one is possible).
//!
//! Every start speed is at most what lets the ego keep a safe distance to the
//! vehicle ahead and stop at its stop point (before the intersection), as the
//! world's own sampler does.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use wisemove_worlds::drivers::{
    follower_params, leader_room, programmed_ego_action, safe_start_speed, Leader,
};
use wisemove_worlds::{state_in_lane, Ap, Lane, Placement, Route, World};

use crate::conditions::OptionLibrary;
use crate::kind::OptionKind;
use crate::programmed::ProgrammedLowLevel;

/// No start was found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no {option} start found in {attempts} attempts (scenario too crowded or too small?)")]
pub struct NoStart {
    /// The option.
    pub option: OptionKind,
    /// Attempts made.
    pub attempts: u32,
}

/// Places a start of `kind` into `world`, drawing from `rng`.
pub fn place_start(
    kind: OptionKind,
    library: &OptionLibrary,
    world: &mut World,
    rng: &mut ChaCha8Rng,
) -> Result<(), NoStart> {
    let attempts = library.params().starts.attempts;
    for _ in 0..attempts {
        let seed: u64 = rng.random();
        if try_start(kind, library, world, rng, seed) {
            return Ok(());
        }
    }
    Err(NoStart {
        option: kind,
        attempts,
    })
}

/// The ego's front-bumper position range before the stop region, m.
fn before_range(world: &World) -> (f64, f64) {
    let sc = world.scenario();
    let road = world.road();
    (
        road.start() + sc.vehicle.length + 0.5,
        road.stop_region_start(),
    )
}

/// The ego's front-bumper position range after the intersection, m.
fn after_range(world: &World) -> (f64, f64) {
    let sc = world.scenario();
    let road = world.road();
    (
        road.exit() + sc.vehicle.length + 0.5,
        road.end() - sc.vehicle.length,
    )
}

fn uniform(rng: &mut ChaCha8Rng, (a, b): (f64, f64)) -> Option<f64> {
    (b > a).then(|| rng.random_range(a..=b))
}

/// The largest safe start speed of an ego with its front at `front` in `lane`
/// among `others`.
fn speed_cap(world: &World, others: &[(Placement, f64, f64, Lane)], lane: Lane, front: f64) -> f64 {
    let sc = world.scenario();
    let f = &sc.drivers.ego.follower;
    let road = world.road();
    let mut cap = f.speed_fraction * sc.vehicle.speed_limit;
    if front <= road.entry() {
        let stop_point = road.entry() - f.stop_margin;
        cap = cap.min(safe_start_speed(stop_point - front, f.planned_braking, 0.0));
    }
    for (p, _, rear_s, l) in others {
        if p.route == Route::Horizontal && *l == lane && *rear_s > front {
            let room = leader_room(
                Leader {
                    gap: rear_s - front,
                    speed: p.state.v,
                },
                f,
                &sc.vehicle,
            );
            cap = cap.min(safe_start_speed(room, f.planned_braking, f.headway));
        }
    }
    cap.max(0.0)
}

/// Whether every other vehicle behind the ego in its lane could stop behind it.
fn followers_safe(
    world: &World,
    others: &[(Placement, f64, f64, Lane)],
    lane: Lane,
    front: f64,
    speed: f64,
) -> bool {
    let sc = world.scenario();
    let rear = front - sc.vehicle.length;
    others.iter().all(|(p, front_s, _, l)| {
        if p.route != Route::Horizontal || *l != lane || *front_s > front {
            return true;
        }
        let fp = follower_params(p.driver, sc);
        let room = leader_room(
            Leader {
                gap: rear - front_s,
                speed,
            },
            fp,
            &sc.vehicle,
        );
        p.state.v <= safe_start_speed(room, fp.planned_braking, fp.headway)
    })
}

fn try_start(
    kind: OptionKind,
    library: &OptionLibrary,
    world: &mut World,
    rng: &mut ChaCha8Rng,
    seed: u64,
) -> bool {
    let sp = &library.params().starts;
    world.reset(seed);
    let others: Vec<(Placement, f64, f64, Lane)> = world
        .others()
        .iter()
        .zip(world.other_facts())
        .map(|(v, f)| {
            (
                Placement {
                    state: v.state,
                    route: v.route,
                    driver: v.driver,
                },
                f.front_s,
                f.rear_s,
                v.lane,
            )
        })
        .collect();
    let lane = if rng.random_bool(0.5) {
        Lane::Left
    } else {
        Lane::Right
    };
    let limit = world.scenario().vehicle.speed_limit;
    let before = before_range(world);
    let after = after_range(world);
    let (lane, front) = match kind {
        OptionKind::KeepLane => {
            let b = (before.0, before.1 - sp.keep_lane_stop_distance);
            let range = if rng.random_bool(0.5) { b } else { after };
            match uniform(rng, range) {
                Some(x) => (lane, x),
                None => return false,
            }
        }
        OptionKind::Stop | OptionKind::Wait => match uniform(rng, before) {
            Some(x) => (lane, x),
            None => return false,
        },
        OptionKind::Follow => {
            let leaders: Vec<&(Placement, f64, f64, Lane)> = others
                .iter()
                .filter(|o| o.0.route == Route::Horizontal)
                .collect();
            if leaders.is_empty() {
                return false;
            }
            let leader = leaders[rng.random_range(0..leaders.len())];
            let gap = rng.random_range(sp.follow_gap_min..=sp.follow_gap_max);
            let x = leader.2 - gap;
            if x < before.0 {
                return false;
            }
            (leader.3, x)
        }
        OptionKind::ChangeLane => {
            let speed = rng.random_range(sp.change_lane_min_speed.min(limit)..=limit);
            let room = speed * sp.change_lane_room;
            let range = if rng.random_bool(0.5) {
                (before.0, before.1 - room)
            } else {
                (after.0, after.1 - room)
            };
            match uniform(rng, range) {
                Some(x) => (lane, x),
                None => return false,
            }
        }
    };
    let mut cap = speed_cap(world, &others, lane, front);
    {
        // start not already too close to the vehicle ahead
        let a = &world.scenario().aps;
        if let Some((_, _, rear_s, _)) = others
            .iter()
            .filter(|o| o.0.route == Route::Horizontal && o.3 == lane && o.2 > front)
            .min_by(|x, y| x.2.total_cmp(&y.2))
        {
            let gap = rear_s - front;
            cap = cap.min((gap - a.too_close_gap - 0.5) / a.too_close_headway.max(1e-9));
        }
    }
    let min = match kind {
        OptionKind::Wait => 0.0,
        OptionKind::ChangeLane => sp.change_lane_min_speed,
        _ => sp.min_speed,
    };
    if cap < min {
        return false;
    }
    let speed = rng.random_range(min..=cap);
    if !followers_safe(world, &others, lane, front, speed) {
        return false;
    }
    let ego = state_in_lane(world.scenario(), Route::Horizontal, lane, front, speed);
    let placements: Vec<Placement> = others.iter().map(|o| o.0).collect();
    if world.place(ego, &placements, seed).is_err() || world.is_over() {
        return false;
    }
    if kind == OptionKind::Wait {
        let mut k = 0;
        while !world.ap(Ap::HasStoppedInStopRegion) {
            if world.is_over() || k >= sp.wait_approach_steps {
                return false;
            }
            if world.step(programmed_ego_action(world)).is_err() {
                return false;
            }
            k += 1;
        }
        if world.is_over() {
            return false;
        }
        let traffic = !world.ap(Ap::HighestPriority) || !world.ap(Ap::IntersectionIsClear);
        if sp.wait_needs_traffic && !traffic {
            return false;
        }
    }
    match kind {
        OptionKind::Follow if !world.ap(Ap::VehAhead) => return false,
        OptionKind::ChangeLane
            if !ProgrammedLowLevel::target_lane_clear(
                world,
                &library.params().programmed,
                lane.other(),
            ) =>
        {
            return false
        }
        _ => {}
    }
    library.is_available_on(kind, world.aps())
}
