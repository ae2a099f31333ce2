//! The option environments' starting states (docs/architecture.md, Options), drawn from a seeded
//! generator. Each attempt resets the world on a fresh seed (random traffic), then
//! places the ego by hand among that traffic; an attempt is rejected when a body
//! would overlap, an other vehicle behind the ego could not stop behind it, the
//! option is not available, or its own condition is not met.
//!
//! - KeepLane: either lane, before the stop region (at least
//!   `starts.keep_lane_stop_distance` before it) or after the intersection
//!   (at least `starts.keep_lane_goal_room` before the road's end), moving;
//!   or (a share `starts.keep_lane_crossing`) at the crossing: the ego drives with
//!   the world's programmed driver through the stop until it has entered the
//!   intersection, then up to `starts.keep_lane_crossing_steps` steps more. That is
//!   where a high level hands over from Wait to KeepLane, often slow: without
//!   these starts a learned KeepLane never sees the intersection nor a slow start.
//!   A share `starts.keep_lane_standstill` of KeepLane starts is at a standstill
//!   (a crossing start brakes to a stop in the intersection first): a high level
//!   may hand KeepLane a stopped ego, and a KeepLane that never learned to drive
//!   off would stand there until the episode times out. A share
//!   `starts.keep_lane_crossing_swerve` of crossing starts swerves for 3–6 steps
//!   (a steering rate drawn within ± `starts.keep_lane_crossing_swerve_rate`,
//!   held) before the hand-over.
//! - Stop: before the stop region, moving, able to stop at the stop point.
//! - Wait: the ego drives to the stop with the world's programmed driver until it
//!   has stopped in the stop region, or (a share `starts.wait_short_of_line`)
//!   brakes at the full rate to halt at a point drawn in the stop region short of
//!   the stop point, where a learned Stop may have halted; with `starts.wait_needs_traffic`,
//!   another vehicle must then be queued ahead of it or crossing, or (`two_way_stop`)
//!   the major road's gap unsafe (so it may not go at once).
//! - Follow: behind a vehicle on the horizontal road, in its lane, the gap in
//!   `[starts.follow_gap_min, starts.follow_gap_max]`.
//! - ChangeLane: either lane, before the stop region or after the intersection,
//!   at `starts.change_lane_min_speed` at least, with room for
//!   `starts.change_lane_room` seconds of driving before the stop region or the
//!   road's end, and the other lane clear for the change (as the programmed policy
//!   judges it: a lane change is started where one is possible).
//!
//! A share `starts.off_centre` of KeepLane and Follow starts (not at the
//! crossing) is off the lane's centre by up to `starts.off_centre_offset`, turned
//! and steering by up to `starts.off_centre_heading`: where a high level hands
//! these options over after a previous run.
//!
//! The ego's lane (where the option does not fix it) is the left one with
//! probability `ego.left_lane_probability`, as in the world's own sampler.
//! A rejected attempt says why ([`Rejection`]); [`NoStart`] carries the last reason.
//!
//! Every start speed is at most what lets the ego keep a safe distance to the
//! vehicle ahead and stop at its stop point (before the intersection), as the
//! world's own sampler does.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use wisemove_worlds::drivers::{
    follower_params, programmed_ego_action, safe_speed_behind, safe_start_speed, Leader,
};
use wisemove_worlds::{state_in_lane, Action, Ap, Lane, Placement, Route, World};

use crate::conditions::OptionLibrary;
use crate::kind::OptionKind;
use crate::programmed::ProgrammedLowLevel;

/// Room kept between a start range's end and what bounds it (the road's start
/// behind the ego's rear, the intersection's exit line), m.
const RANGE_MARGIN: f64 = 0.5;

/// Room kept, beyond the `veh_ahead_too_close` threshold, between a start and the
/// vehicle ahead (so the start is not already too close to it), m.
const TOO_CLOSE_MARGIN: f64 = 0.5;

/// The smallest too-close headway divided by (a zero headway would divide by zero), s.
const MIN_HEADWAY: f64 = 1e-9;

/// No start was found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no {option} start found in {attempts} attempts (scenario too crowded or too small?); the last attempt: {last}")]
pub struct NoStart {
    /// The option.
    pub option: OptionKind,
    /// Attempts made.
    pub attempts: u32,
    /// Why the last attempt was rejected.
    pub last: Rejection,
}

/// Why one attempt at a start was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Rejection {
    /// The drawn start range is empty (the road is too short for it).
    #[error("the start range is empty")]
    EmptyRange,
    /// Follow: no vehicle on the horizontal road to follow.
    #[error("no vehicle to follow")]
    NoLeader,
    /// Follow: the drawn gap puts the ego before the start of the road.
    #[error("the gap to the leader does not fit on the road")]
    GapOffRoad,
    /// The largest safe start speed is below the option's minimum.
    #[error("no safe start speed reaches the option's minimum")]
    TooSlow,
    /// A vehicle behind the ego could not stop behind it.
    #[error("a vehicle behind could not stop behind the ego")]
    UnsafeFollower,
    /// The placement failed (overlapping bodies) or the episode is already over.
    #[error("the placement overlaps or ends the episode at once")]
    Placement,
    /// Wait (KeepLane at the crossing): the approach to the stop (through it)
    /// ended the episode, failed or took too long.
    #[error(
        "the approach to the stop did not end stopped in the stop region (or in the intersection)"
    )]
    Approach,
    /// Wait with `starts.wait_needs_traffic`: nobody ahead in the queue or
    /// crossing, and (`two_way_stop`) the gap is safe.
    #[error("no traffic to wait for")]
    NoTraffic,
    /// Follow: no vehicle ahead within the horizon after the placement.
    #[error("no vehicle ahead after the placement")]
    NoVehicleAhead,
    /// ChangeLane: the other lane is not clear for the change.
    #[error("the other lane is not clear")]
    TargetLaneBlocked,
    /// The option is not available on the start state.
    #[error("the option is not available there")]
    NotAvailable,
}

/// An other vehicle of the reset traffic, as the start is built among it.
#[derive(Clone, Copy, Debug)]
struct Traffic {
    /// Where it is placed again.
    placement: Placement,
    /// Road coordinate of its front bumper, m.
    front_s: f64,
    /// Road coordinate of its rear bumper, m.
    rear_s: f64,
    /// Its lane.
    lane: Lane,
}

impl Traffic {
    /// Whether it drives on the horizontal road (the ego's) in `lane`.
    fn in_ego_lane(&self, lane: Lane) -> bool {
        self.placement.route == Route::Horizontal && self.lane == lane
    }
}

/// Places a start of `kind` into `world`, drawing from `rng`.
pub fn place_start(
    kind: OptionKind,
    library: &OptionLibrary,
    world: &mut World,
    rng: &mut ChaCha8Rng,
) -> Result<(), NoStart> {
    let attempts = library.params().starts.attempts;
    let mut last = Rejection::NotAvailable;
    for _ in 0..attempts {
        let seed: u64 = rng.random();
        match try_start(kind, library, world, rng, seed) {
            Ok(()) => return Ok(()),
            Err(reason) => last = reason,
        }
    }
    Err(NoStart {
        option: kind,
        attempts,
        last,
    })
}

/// The ego's front-bumper position range before the stop region, m.
fn before_range(world: &World) -> (f64, f64) {
    let sc = world.scenario();
    let road = world.road();
    (
        road.start() + sc.vehicle.length + RANGE_MARGIN,
        road.stop_region_start(),
    )
}

/// The ego's front-bumper position range after the intersection, m.
fn after_range(world: &World) -> (f64, f64) {
    let sc = world.scenario();
    let road = world.road();
    (
        road.exit() + sc.vehicle.length + RANGE_MARGIN,
        road.end() - sc.vehicle.length,
    )
}

/// A uniform draw from `[a, b]`; an empty range is a rejection.
fn uniform(rng: &mut ChaCha8Rng, (a, b): (f64, f64)) -> Result<f64, Rejection> {
    if b > a {
        Ok(rng.random_range(a..=b))
    } else {
        Err(Rejection::EmptyRange)
    }
}

/// The largest safe start speed of an ego with its front at `front` in `lane`
/// among `others`.
fn speed_cap(world: &World, others: &[Traffic], lane: Lane, front: f64) -> f64 {
    let sc = world.scenario();
    let f = &sc.drivers.ego.follower;
    let road = world.road();
    let mut cap = f.speed_fraction * sc.vehicle.speed_limit;
    if front <= road.entry() {
        let stop_point = road.entry() - f.stop_margin;
        cap = cap.min(safe_start_speed(stop_point - front, f.planned_braking, 0.0));
    }
    for o in others {
        if o.in_ego_lane(lane) && o.rear_s > front {
            let leader = Leader {
                gap: o.rear_s - front,
                speed: o.placement.state.v,
            };
            cap = cap.min(safe_speed_behind(leader, f, &sc.vehicle));
        }
    }
    cap.max(0.0)
}

/// Whether every other vehicle behind the ego in its lane could stop behind it.
fn followers_safe(world: &World, others: &[Traffic], lane: Lane, front: f64, speed: f64) -> bool {
    let sc = world.scenario();
    let rear = front - sc.vehicle.length;
    others.iter().all(|o| {
        if !o.in_ego_lane(lane) || o.front_s > front {
            return true;
        }
        let fp = follower_params(o.placement.driver, sc);
        let ego = Leader {
            gap: rear - o.front_s,
            speed,
        };
        o.placement.state.v <= safe_speed_behind(ego, fp, &sc.vehicle)
    })
}

/// One attempt at a start of `kind` on the traffic of `seed`: `Ok` with the world
/// placed, or why it was rejected.
fn try_start(
    kind: OptionKind,
    library: &OptionLibrary,
    world: &mut World,
    rng: &mut ChaCha8Rng,
    seed: u64,
) -> Result<(), Rejection> {
    let sp = &library.params().starts;
    world.reset(seed);
    let others: Vec<Traffic> = world
        .others()
        .iter()
        .zip(world.other_facts())
        .map(|(v, f)| Traffic {
            placement: Placement {
                state: v.state,
                route: v.route,
                driver: v.driver,
            },
            front_s: f.front_s,
            rear_s: f.rear_s,
            lane: v.lane,
        })
        .collect();
    let lane = if rng.random_bool(world.scenario().ego.left_lane_probability) {
        Lane::Left
    } else {
        Lane::Right
    };
    let limit = world.scenario().vehicle.speed_limit;
    let before = before_range(world);
    let after = after_range(world);
    let crossing = kind == OptionKind::KeepLane && rng.random_bool(sp.keep_lane_crossing);
    let standstill = kind == OptionKind::KeepLane && rng.random_bool(sp.keep_lane_standstill);
    // where a short-of-the-line Wait start halts (its front), drawn in the stop region
    let short_of_line = if kind == OptionKind::Wait && rng.random_bool(sp.wait_short_of_line) {
        let road = world.road();
        let stop_point = road.entry() - world.scenario().drivers.ego.follower.stop_margin;
        Some(uniform(rng, (road.stop_region_start(), stop_point))?)
    } else {
        None
    };
    let (lane, front) = match kind {
        OptionKind::KeepLane if crossing => (lane, uniform(rng, before)?),
        OptionKind::KeepLane => {
            let b = (before.0, before.1 - sp.keep_lane_stop_distance);
            let a = (after.0, after.1 - sp.keep_lane_goal_room);
            let range = if rng.random_bool(0.5) { b } else { a };
            (lane, uniform(rng, range)?)
        }
        OptionKind::Stop | OptionKind::Wait => (lane, uniform(rng, before)?),
        OptionKind::Follow => {
            let leaders: Vec<&Traffic> = others
                .iter()
                .filter(|o| o.placement.route == Route::Horizontal)
                .collect();
            if leaders.is_empty() {
                return Err(Rejection::NoLeader);
            }
            let leader = leaders[rng.random_range(0..leaders.len())];
            let gap = rng.random_range(sp.follow_gap_min..=sp.follow_gap_max);
            let x = leader.rear_s - gap;
            if x < before.0 {
                return Err(Rejection::GapOffRoad);
            }
            (leader.lane, x)
        }
        OptionKind::ChangeLane => {
            let speed = rng.random_range(sp.change_lane_min_speed.min(limit)..=limit);
            let room = speed * sp.change_lane_room;
            let range = if rng.random_bool(0.5) {
                (before.0, before.1 - room)
            } else {
                (after.0, after.1 - room)
            };
            (lane, uniform(rng, range)?)
        }
    };
    let mut cap = speed_cap(world, &others, lane, front);
    // a start not already too close to the vehicle ahead
    let a = &world.scenario().aps;
    if let Some(ahead) = others
        .iter()
        .filter(|o| o.in_ego_lane(lane) && o.rear_s > front)
        .min_by(|x, y| x.rear_s.total_cmp(&y.rear_s))
    {
        let gap = ahead.rear_s - front;
        cap = cap
            .min((gap - a.too_close_gap - TOO_CLOSE_MARGIN) / a.too_close_headway.max(MIN_HEADWAY));
    }
    let min = match kind {
        OptionKind::Wait => 0.0,
        OptionKind::KeepLane if crossing => 0.0,
        OptionKind::ChangeLane => sp.change_lane_min_speed,
        _ => sp.min_speed,
    };
    if cap < min {
        return Err(Rejection::TooSlow);
    }
    let speed = if standstill && !crossing {
        0.0
    } else {
        rng.random_range(min..=cap)
    };
    if !followers_safe(world, &others, lane, front, speed) {
        return Err(Rejection::UnsafeFollower);
    }
    let mut ego = state_in_lane(world.scenario(), Route::Horizontal, lane, front, speed);
    // the draws only when the share is positive: without off-centre starts the
    // generator's stream (and so every start) is what it was before they existed
    let off_centre = matches!(kind, OptionKind::KeepLane | OptionKind::Follow)
        && !crossing
        && sp.off_centre > 0.0
        && rng.random_bool(sp.off_centre);
    if off_centre {
        let (d, h) = (sp.off_centre_offset, sp.off_centre_heading);
        ego.y += rng.random_range(-d..=d);
        ego.theta = rng.random_range(-h..=h);
        ego.psi = rng.random_range(-h..=h);
    }
    let placements: Vec<Placement> = others.iter().map(|o| o.placement).collect();
    if world.place(ego, &placements, seed).is_err() || world.is_over() {
        return Err(Rejection::Placement);
    }
    if crossing {
        drive_until(world, Ap::HasEnteredIntersection, sp.wait_approach_steps)?;
        let more = rng.random_range(0..=sp.keep_lane_crossing_steps);
        for _ in 0..more {
            if world.step(programmed_ego_action(world)).is_err() || world.is_over() {
                return Err(Rejection::Approach);
            }
        }
        // a share of crossings swerves for a few steps before the hand-over: a
        // learned Wait hands KeepLane over turned and off the lane's centre
        if rng.random_bool(sp.keep_lane_crossing_swerve) {
            let rate = sp.keep_lane_crossing_swerve_rate;
            let rate = rng.random_range(-rate..=rate);
            for _ in 0..rng.random_range(SWERVE_STEPS) {
                let mut action = programmed_ego_action(world);
                action.psi_dot = rate;
                if world.step(action).is_err() || world.is_over() {
                    return Err(Rejection::Approach);
                }
            }
        }
        if standstill {
            brake_to_a_stop(world, sp.wait_approach_steps)?;
        }
    }
    if kind == OptionKind::Wait {
        if let Some(halt) = short_of_line {
            brake_to_halt_at(world, halt, sp.wait_approach_steps)?;
        }
        drive_until(world, Ap::HasStoppedInStopRegion, sp.wait_approach_steps)?;
        // traffic to wait for: one of what the world's rule needs to go is missing
        let traffic = !world
            .kind()
            .definition()
            .clear_to_go
            .iter()
            .all(|ap| world.ap(ap));
        if sp.wait_needs_traffic && !traffic {
            return Err(Rejection::NoTraffic);
        }
    }
    match kind {
        OptionKind::Follow if !world.ap(Ap::VehAhead) => return Err(Rejection::NoVehicleAhead),
        OptionKind::ChangeLane
            if !ProgrammedLowLevel::target_lane_clear(
                world,
                &library.params().programmed,
                lane.other(),
            ) =>
        {
            return Err(Rejection::TargetLaneBlocked)
        }
        _ => {}
    }
    if library.is_available_on(kind, world.aps()) {
        Ok(())
    } else {
        Err(Rejection::NotAvailable)
    }
}

/// How many steps a swerving crossing start swerves (`starts.keep_lane_crossing_swerve`).
const SWERVE_STEPS: std::ops::RangeInclusive<u32> = 3..=6;

/// Drives the ego with the world's programmed driver until full braking would
/// halt its front at `halt` (or it has stopped before), then brakes to a stop,
/// within `max_steps` steps each and without the episode ending.
fn brake_to_halt_at(world: &mut World, halt: f64, max_steps: u32) -> Result<(), Rejection> {
    let braking = world.scenario().vehicle.max_braking;
    for _ in 0..max_steps {
        let (front, v) = (world.ego_body().front().0, world.ego().v);
        if world.ap(Ap::StoppedNow) || halt - front <= v * v / (2.0 * braking) {
            return brake_to_a_stop(world, max_steps);
        }
        if world.step(programmed_ego_action(world)).is_err() || world.is_over() {
            return Err(Rejection::Approach);
        }
    }
    Err(Rejection::Approach)
}

/// Brakes the ego at full braking, steering as the programmed driver does, until
/// it has stopped, within `max_steps` steps and without the episode ending.
fn brake_to_a_stop(world: &mut World, max_steps: u32) -> Result<(), Rejection> {
    let braking = -world.scenario().vehicle.max_braking;
    for _ in 0..max_steps {
        if world.ap(Ap::StoppedNow) {
            return Ok(());
        }
        let steer = programmed_ego_action(world).psi_dot;
        let stepped = world.step(Action {
            acc: braking,
            psi_dot: steer,
        });
        if stepped.is_err() || world.is_over() {
            return Err(Rejection::Approach);
        }
    }
    Err(Rejection::Approach)
}

/// Drives the ego with the world's programmed driver until `goal` holds (it has
/// stopped in the stop region, or entered the intersection), within `max_steps`
/// steps and without the episode ending.
fn drive_until(world: &mut World, goal: Ap, max_steps: u32) -> Result<(), Rejection> {
    let mut k = 0;
    while !world.ap(goal) {
        if world.is_over() || k >= max_steps {
            return Err(Rejection::Approach);
        }
        if world.step(programmed_ego_action(world)).is_err() {
            return Err(Rejection::Approach);
        }
        k += 1;
    }
    if world.is_over() {
        return Err(Rejection::Approach);
    }
    Ok(())
}
