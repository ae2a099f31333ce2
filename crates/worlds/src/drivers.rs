//! The drivers: the rule-following longitudinal model of the other vehicles
//! (aggressive, passive, random) with its per-vehicle uncertainty, their decision
//! at the stop line; and, re-exported from their own module, the two programmed
//! egos (the rule-following ego driver [`programmed_ego_action`] and the random
//! one, [`RandomEgo`]).
//!
//! # The longitudinal model
//!
//! Parameters ([`FollowerParams`]): desired speed (`speed_fraction` × limit, times a
//! per-vehicle draw), standstill gap `g0` (`min_gap`), planned braking `b`
//! (`planned_braking`), time headway `h`, the stop point (`stop_margin` before the
//! entry line), the wait at the stop and the creep speed.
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
//! The acceleration noise ([`DriverUncertainty::acceleration_noise`]) perturbs the
//! tracking of the desired speed only: it never takes a driver above its safe speed.
//!
//! # The decision at the stop ([`drive_other`])
//!
//! A driver is *cleared to go* once it has stopped in its stop region, stayed
//! stopped for its stop duration (its kind's `stop_wait` plus a draw), no other
//! (non-ego) vehicle is in the intersection or cleared for it, and either it holds
//! priority (heads the all-way-stop queue), or it is *impatient* (drawn once per
//! stop with [`DriverUncertainty::priority_jump_probability`]) and the intersection
//! is empty, the ego included. In the `two_way_stop` world the major road's drivers
//! never stop (they are cleared from the start); a minor-road driver holds priority
//! when it heads the minor road's queue and accepts the gap (`gap`) with
//! `gap.time_margin` plus its reaction delay, and an impatient one goes out of turn
//! when the intersection is empty and it accepts the gap with
//! `gap.impatient_time_margin` plus its reaction delay. It then starts off after its reaction delay (a draw)
//! and keeps going. It never changes lanes and never yields to the ego beyond the
//! rule: it brakes for the ego only when the ego's body is ahead of it inside its
//! lane, never for an ego that is about to cross its path. Vehicles cleared for the
//! intersection block each other's clearance, and a driver on the `two_way_stop`
//! world's major road brakes for an other minor-road vehicle crossing its lane
//! (`leader_of`), so two other drivers never collide.

mod ego;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::aps::Ap;
use crate::gap;
use crate::geometry::{Road, Route};
use crate::kind::CrossingRoad;
#[cfg(doc)]
use crate::scenario::DriverUncertainty;
use crate::scenario::{DriverKind, FollowerParams, Scenario, VehicleParams};
use crate::world::World;

pub use ego::{
    ego_acceleration, ego_may_enter, lane_keeping_rate, programmed_ego_action,
    rule_following_action, RandomEgo, Steering,
};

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
    /// Noise added to the acceleration that tracks the desired speed, m/s² (0 for a
    /// noiseless driver); it never raises the speed above the safe one.
    pub noise: f64,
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

/// The fastest a vehicle driven by `params` may go behind `leader` and still stop
/// behind it with its planned braking, keeping its minimum gap
/// ([`safe_start_speed`] of the [`leader_room`]).
pub fn safe_speed_behind(leader: Leader, params: &FollowerParams, vehicle: &VehicleParams) -> f64 {
    safe_start_speed(
        leader_room(leader, params, vehicle),
        params.planned_braking,
        params.headway,
    )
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
    let mut safe = f64::INFINITY;
    if let Some(leader) = situation.leader {
        let room = leader_room(leader, params, vehicle);
        safe = safe.min(safe_next_speed(
            room,
            v,
            params.planned_braking,
            params.headway,
            dt,
        ));
    }
    if let Some(distance) = situation.stop_distance {
        safe = safe.min(safe_next_speed(
            distance,
            v,
            params.planned_braking,
            0.0,
            dt,
        ));
    }
    let desired = situation.desired_speed;
    let acc = if desired <= safe {
        // tracking the desired speed: the noise applies, the safe speed still bounds it
        ((desired - v) / dt + situation.noise).min((safe - v) / dt)
    } else if safe < params.creep_speed {
        -v / dt
    } else {
        (safe - v) / dt
    };
    acc.max(-vehicle.max_braking)
        .min(params.max_acceleration)
        .max(-v / dt)
}

/// What an other driver remembers between steps, and what was drawn for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverMemory {
    /// It has stopped in its stop region.
    pub has_stopped: bool,
    /// It is cleared to enter the intersection (stays so).
    pub go: bool,
    /// It was cleared without holding priority (an impatient driver that jumped it).
    pub jumped: bool,
    /// Steps it has spent stopped in its stop region.
    pub stopped_steps: u32,
    /// Steps it must spend stopped there before it may go (drawn).
    pub wait_steps: u32,
    /// Steps still to pass between being cleared and starting off (drawn).
    pub delay_steps: u32,
    /// Whether it goes without priority when it has stopped and sees the
    /// intersection empty (drawn).
    pub impatient: bool,
    /// Its current desired speed as a fraction of the limit (drawn).
    pub speed_fraction: f64,
}

impl DriverMemory {
    /// A fresh memory for a driver of `kind`, its uncertain traits drawn from `rng`
    /// in a fixed order (preferred speed, stop duration, reaction delay, impatience).
    pub fn new(kind: DriverKind, scenario: &Scenario, rng: &mut ChaCha8Rng) -> DriverMemory {
        let params = follower_params(kind, scenario);
        let u = &scenario.drivers.uncertainty;
        let speed_fraction = match kind {
            DriverKind::Random => {
                rng.random_range(scenario.drivers.random.min_speed_fraction..=1.0)
            }
            DriverKind::Aggressive | DriverKind::Passive | DriverKind::ConstantVelocity => {
                params.speed_fraction * rng.random_range(1.0 - u.speed_spread..=1.0)
            }
        };
        // a constant-velocity driver never holds at a line: it is cleared from the start
        let cleared = kind == DriverKind::ConstantVelocity;
        let mut memory = DriverMemory {
            has_stopped: false,
            go: cleared,
            jumped: false,
            stopped_steps: 0,
            wait_steps: 0,
            delay_steps: 0,
            impatient: false,
            speed_fraction,
        };
        memory.draw_intentions(kind, scenario, rng);
        if cleared {
            memory.delay_steps = 0;
        }
        memory
    }

    /// Draws the traits that decide what the driver does at the stop: stop
    /// duration, reaction delay and impatience.
    fn draw_intentions(&mut self, kind: DriverKind, scenario: &Scenario, rng: &mut ChaCha8Rng) {
        let params = follower_params(kind, scenario);
        let u = &scenario.drivers.uncertainty;
        let stop = rng.random_range(u.stop_duration_min..=u.stop_duration_max);
        self.wait_steps = seconds_to_steps(params.stop_wait + stop, scenario.dt);
        let delay = rng.random_range(u.reaction_delay_min..=u.reaction_delay_max);
        self.delay_steps = seconds_to_steps(delay, scenario.dt);
        self.impatient = rng.random_bool(u.priority_jump_probability);
    }

    /// Whether it has started off towards the intersection after being cleared.
    pub fn started(&self) -> bool {
        self.go && self.delay_steps == 0
    }

    /// Forgets what an observer cannot know of a driver that has not started off
    /// yet (a decision taken but not acted on, its stop duration, reaction delay and
    /// impatience) and draws it anew from `rng`: a planning copy of the world must
    /// not know the real drivers' intentions.
    pub fn redraw_hidden(&mut self, kind: DriverKind, scenario: &Scenario, rng: &mut ChaCha8Rng) {
        if self.started() {
            return;
        }
        self.go = false;
        self.jumped = false;
        self.draw_intentions(kind, scenario, rng);
    }
}

impl Default for DriverMemory {
    fn default() -> Self {
        DriverMemory {
            has_stopped: false,
            go: false,
            jumped: false,
            stopped_steps: 0,
            wait_steps: 0,
            delay_steps: 0,
            impatient: false,
            speed_fraction: 1.0,
        }
    }
}

/// Whole steps covering `seconds`.
pub fn seconds_to_steps(seconds: f64, dt: f64) -> u32 {
    (seconds / dt - 1e-9).ceil().max(0.0) as u32
}

/// The longitudinal parameters of a driver kind.
pub fn follower_params(kind: DriverKind, scenario: &Scenario) -> &FollowerParams {
    match kind {
        DriverKind::Aggressive | DriverKind::ConstantVelocity => &scenario.drivers.aggressive,
        DriverKind::Passive => &scenario.drivers.passive,
        DriverKind::Random => &scenario.drivers.random.base,
    }
}

/// What an other driver sees on one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverView {
    /// Its speed, m/s.
    pub speed: f64,
    /// Road coordinate of its front bumper, m.
    pub front_s: f64,
    /// Its front is in its stop region and it is stopped.
    pub stopped_in_stop_region: bool,
    /// It is the first vehicle of its lane before the intersection (only then may
    /// it be cleared).
    pub at_line: bool,
    /// It drives on a road without a stop (the `two_way_stop` world's major road):
    /// it is cleared from the start and never holds at a line.
    pub never_stops: bool,
    /// It may go by the rule once stopped: it heads the all-way-stop queue
    /// (`simple_intersection`), or heads the minor road's queue and accepts the
    /// major road's gap with `gap.time_margin` plus its reaction delay
    /// (`two_way_stop`).
    pub right_of_way: bool,
    /// An impatient driver may go without `right_of_way`: the intersection is
    /// empty, the ego included (`simple_intersection`), and it accepts the gap
    /// with `gap.impatient_time_margin` plus its reaction delay (`two_way_stop`).
    pub impatient_may_go: bool,
    /// No other non-ego vehicle is in the intersection or cleared for it (on the
    /// `two_way_stop` world, cleared on the minor road: the major road's vehicles
    /// are always cleared, and the gap accounts for them).
    pub intersection_free: bool,
    /// The nearest vehicle ahead in its lane (the ego included when its body is
    /// ahead inside this lane).
    pub leader: Option<Leader>,
}

/// What other vehicle `i` (an index in [`World::others`]) sees on the world's
/// current state: its own facts, whether it may go (by its world's rule: the queue's
/// head, or the head of the minor road's queue with a safe gap; the intersection
/// free of other non-ego vehicles and of vehicles cleared for it) and its leader
/// ([`leader_of`]).
pub(crate) fn view_of(world: &World, i: usize) -> DriverView {
    let sc = world.scenario();
    let others = world.true_others();
    let facts = world.true_other_facts();
    let (v, f) = (&others[i], facts[i]);
    let entry = world.road().entry();
    let intersection_free = others.iter().zip(facts).enumerate().all(|(j, (w, g))| {
        j == i
            || !(g.in_intersection
                || (w.memory.go
                    && g.front_s <= entry
                    && (w.route == Route::Horizontal || sc.world.crossing_road_stops())))
    });
    let holds_priority = world.true_queue().head() == Some(v.id);
    let intersection_empty = intersection_free && !world.true_aps().get(Ap::InIntersection.bit());
    let (never_stops, right_of_way, impatient_may_go) = match sc.world.definition().crossing_road {
        CrossingRoad::Stops => (false, holds_priority, intersection_empty),
        CrossingRoad::Major if v.route == Route::Vertical => (true, true, true),
        // the gap matters only to a driver that has stopped (or stops now) at the line
        // and is not cleared yet: [`drive_other`] reads it only then
        CrossingRoad::Major
            if v.memory.go
                || !f.first_in_lane
                || !(v.memory.has_stopped
                    || (f.in_stop_region && v.state.v <= sc.aps.stopped_speed)) =>
        {
            (false, false, false)
        }
        CrossingRoad::Major => {
            let g = sc.gap_params();
            let delay = v.memory.delay_steps as f64 * sc.dt;
            let crossing = gap::Crossing {
                front_s: f.front_s,
                speed: v.state.v,
                acceleration: follower_params(v.driver, sc).max_acceleration,
                top_speed: v.memory.speed_fraction * sc.vehicle.speed_limit,
            };
            let accepts = |margin: f64| gap::gap_is_safe(world, crossing, margin + delay);
            (
                false,
                holds_priority && accepts(g.time_margin),
                intersection_empty && accepts(g.impatient_time_margin),
            )
        }
    };
    DriverView {
        speed: v.state.v,
        front_s: f.front_s,
        stopped_in_stop_region: f.in_stop_region && v.state.v <= sc.aps.stopped_speed,
        at_line: f.first_in_lane,
        never_stops,
        right_of_way,
        impatient_may_go,
        intersection_free,
        leader: leader_of(world, i),
    }
}

/// The nearest vehicle ahead of other vehicle `i` in its lane: another vehicle of
/// its lane, or the ego if the ego's body reaches into its lane (overlaps the
/// lane's band laterally) ahead of it; on the `two_way_stop` world's major road
/// also a minor-road vehicle crossing (driven off from its line, or in the
/// intersection) that has not cleared its lane (at
/// speed 0 along the lane: where its body is once inside the lane, at the entry
/// line while short of it).
fn leader_of(world: &World, i: usize) -> Option<Leader> {
    let others = world.true_others();
    let facts = world.true_other_facts();
    let (v, f) = (&others[i], &facts[i]);
    let road = world.road();
    let mut best: Option<Leader> = None;
    let mut consider = |gap: f64, speed: f64| {
        if best.is_none_or(|b| gap < b.gap) {
            best = Some(Leader { gap, speed });
        }
    };
    let s_centre = (f.front_s + f.rear_s) / 2.0;
    for (j, (w, g)) in others.iter().zip(facts).enumerate() {
        if j != i && w.route == v.route && w.lane == v.lane && g.rear_s + g.front_s > 2.0 * s_centre
        {
            consider(g.rear_s - f.front_s, w.state.v);
        }
    }
    let e = world.ego_extent(v.route);
    let centre = road.lane_centre(v.lane);
    let half_lane = road.lane_width / 2.0;
    if e.s_centre > s_centre && e.d_max > centre - half_lane && e.d_min < centre + half_lane {
        consider(e.s_min - f.front_s, e.speed);
    }
    // On a major road, a minor-road vehicle that has driven off from its line or is in
    // the intersection, and has not yet cleared this lane, is an obstacle that does
    // not move along it: inside the lane, where its body is; still short of it, at
    // the entry line (the driver sees it crossing). It took a gap that a vehicle
    // arriving since could not see.
    if !world.scenario().world.crossing_road_stops() && v.route == Route::Vertical {
        let entry = road.entry();
        for (w, g) in others.iter().zip(facts) {
            let crossing = g.in_intersection || (w.memory.started() && g.front_s <= entry);
            if w.route != Route::Horizontal || !crossing {
                continue;
            }
            let (mut s_min, mut d_min, mut d_max) =
                (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
            for (x, y) in g.body.corners() {
                let (s, d) = Road::to_road(Route::Vertical, x, y);
                s_min = s_min.min(s);
                d_min = d_min.min(d);
                d_max = d_max.max(d);
            }
            // minor-road vehicles drive towards larger d (+x)
            let in_lane = d_max > centre - half_lane && d_min < centre + half_lane;
            if in_lane && s_min > s_centre {
                consider(s_min - f.front_s, 0.0);
            } else if !in_lane && d_max <= centre - half_lane && f.front_s <= entry {
                consider(entry - f.front_s, 0.0);
            }
        }
    }
    best
}

/// One step of an other driver of `kind`: updates its memory (stop, clearance,
/// reaction delay) and returns its acceleration. Draws from `rng` in a fixed order:
/// the random driver's extra wait and speed redraw, then the acceleration noise.
pub fn drive_other(
    kind: DriverKind,
    scenario: &Scenario,
    memory: &mut DriverMemory,
    view: &DriverView,
    rng: &mut ChaCha8Rng,
) -> f64 {
    let sc = scenario;
    let params = follower_params(kind, sc);
    let m = memory;
    if kind == DriverKind::ConstantVelocity {
        // no stop, no queue, no noise: its desired speed, braking for its leader only
        let situation = Situation {
            speed: view.speed,
            desired_speed: m.speed_fraction * sc.vehicle.speed_limit,
            leader: view.leader,
            stop_distance: None,
            noise: 0.0,
        };
        return longitudinal_acceleration(params, &situation, &sc.vehicle, sc.dt);
    }
    let road = Road::new(sc);
    if view.stopped_in_stop_region {
        if !m.has_stopped && kind == DriverKind::Random {
            let extra = rng.random_range(0.0..=sc.drivers.random.max_extra_wait);
            m.wait_steps += seconds_to_steps(extra, sc.dt);
        }
        m.has_stopped = true;
        m.stopped_steps += 1;
    }
    if kind == DriverKind::Random && rng.random_bool(sc.drivers.random.redraw_probability) {
        m.speed_fraction = rng.random_range(sc.drivers.random.min_speed_fraction..=1.0);
    }
    if !m.go
        && m.has_stopped
        && view.at_line
        && m.stopped_steps >= m.wait_steps
        && view.intersection_free
    {
        if view.right_of_way {
            m.go = true;
        } else if m.impatient && view.impatient_may_go {
            m.go = true;
            m.jumped = true;
        }
    }
    // a vehicle past the entry line (hand-placed there, or one that could not stop)
    // is cleared at once: stopping inside the intersection would block it for good;
    // so is one on a road without a stop
    if !m.started() && (view.front_s > road.entry() || view.never_stops) {
        m.go = true;
        m.delay_steps = 0;
    }
    let holding = !m.started();
    if m.go && m.delay_steps > 0 {
        m.delay_steps -= 1;
    }
    let sigma = sc.drivers.uncertainty.acceleration_noise;
    let noise = if sigma > 0.0 {
        sigma * standard_normal(rng)
    } else {
        0.0
    };
    let stop_point = road.entry() - params.stop_margin;
    let situation = Situation {
        speed: view.speed,
        desired_speed: m.speed_fraction * sc.vehicle.speed_limit,
        leader: view.leader,
        stop_distance: holding.then_some(stop_point - view.front_s),
        noise,
    };
    longitudinal_acceleration(params, &situation, &sc.vehicle, sc.dt)
}

/// A standard normal draw.
pub(crate) fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(rand_distr::StandardNormal)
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
                noise: 0.0,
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
                noise: 0.0,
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
}
