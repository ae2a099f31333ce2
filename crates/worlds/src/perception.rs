//! What the ego perceives: the perception model between the true world and every
//! decision.
//!
//! The world is the truth. The ego's sensor sits `sensor_ahead` ahead of its
//! body's centre (by default at the centre, where a driver's eyes or a roof sensor
//! are) and sees an other vehicle when some part of its body is in sight: one of five
//! points of its body (the four corners and the centre) is within the sensor's
//! `range` and the segment from the sensor to it crosses no occluder (a building:
//! an axis-aligned rectangle beside the roads; vehicles do not hide each other).
//! A vehicle in sight is still missed on a step with probability
//! `miss_probability`. What is detected is measured with Gaussian noise on its
//! position (each axis), speed (kept ≥ 0) and heading.
//!
//! Detections update a *track* per vehicle (its id is the track id: association
//! is taken as solved). A track not detected on a step coasts, keeping its speed
//! along its road, for at most `memory` seconds, and is then dropped; so is a
//! track coasting past its road's end. A track keeps the stop state an observer
//! sees: whether the vehicle was seen stopped in its stop region, for how many
//! steps, and whether it was seen driving off (its front past the point, just
//! short of the line, where drivers hold; a vehicle on a road without a stop
//! counts as driven off).
//!
//! The *perceived object list* is the tracks in id order. Everything that decides
//! reads it: the decision APs and the observation are evaluated on the world with
//! its other vehicles replaced by the perceived ones and its stop queue by the
//! ego's own, built from what it perceived ([`World::aps`],
//! [`World::observation`], [`World::others`], …), and the planners' believed world
//! is rebuilt from it ([`World::observed`]). The traffic rules, collisions,
//! outcomes and scores read the truth ([`World::true_aps`], [`World::true_others`]).
//!
//! With perfect perception (the default: unlimited range, no occluders, no noise,
//! no misses) the perceived list is the truth and nothing of this runs: the
//! accessors read the world's own state. Perception draws from its own generator,
//! seeded from the episode's, so a perception setting never changes the world's
//! traffic.
//!
//! What the ego cannot see is not assumed empty by the planners that fill it
//! ([`unseen_stretches`], used by `belief::believed_world`): each stretch of an
//! approach lane out of sight may hold a vehicle, with the chance of the traffic
//! prior's density over its length.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use wisemove_verifier::Valuation;

use crate::collision::Obb;
use crate::drivers::{standard_normal, DriverMemory, Leader};
use crate::dynamics::VehicleState;
use crate::geometry::{Aabb, Lane, Road, Route};
use crate::observation::{self, Observation};
use crate::priority::StopQueue;
use crate::scenario::{DriverKind, Scenario, ScenarioError, MAX_OTHERS};
use crate::world::{Vehicle, VehicleFacts, World};

/// The scenario's `perception` block: what the ego's sensor sees (see the module
/// docs). The default is perfect perception.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionParams {
    /// Where the sensor sits, m ahead of the ego body's centre along its heading
    /// (in [-length/2, length/2]; the front bumper is `vehicle.length / 2`).
    /// Default 0.0: the centre, about where a driver's eyes or a roof sensor are.
    pub sensor_ahead: f64,
    /// Sensor range, m, from the sensor to a point of the other body; `null` (the
    /// default): unlimited.
    pub range: Option<f64>,
    /// Buildings that block the line of sight; none by default.
    pub occluders: Vec<Occluder>,
    /// Measurement noise (standard deviations); none by default.
    pub noise: PerceptionNoise,
    /// Chance, per step and vehicle in sight, that the sensor misses it, in [0, 1].
    /// Default 0.
    pub miss_probability: f64,
    /// How long a track not detected coasts before it is dropped, s (≥ 0).
    /// Default 2.0.
    pub memory: f64,
    /// Density of vehicles the planners' believed world assumes on a lane out of
    /// sight, per metre of lane (≥ 0); `null` (the default): the believed traffic's
    /// own, its mean number of vehicles at the start over the length of all lanes.
    pub unseen_density: Option<f64>,
}

impl Default for PerceptionParams {
    fn default() -> Self {
        PerceptionParams {
            sensor_ahead: 0.0,
            range: None,
            occluders: Vec::new(),
            noise: PerceptionNoise::default(),
            miss_probability: 0.0,
            memory: 2.0,
            unseen_density: None,
        }
    }
}

/// Standard deviations of the measurement noise.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionNoise {
    /// On each coordinate of the position, m. Default 0.
    pub position: f64,
    /// On the speed, m/s. Default 0.
    pub speed: f64,
    /// On the heading, rad. Default 0.
    pub heading: f64,
}

/// An axis-aligned rectangle that blocks the line of sight, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Occluder {
    /// Smallest x.
    pub x_min: f64,
    /// Largest x.
    pub x_max: f64,
    /// Smallest y.
    pub y_min: f64,
    /// Largest y.
    pub y_max: f64,
}

impl Occluder {
    /// As a box.
    pub fn aabb(&self) -> Aabb {
        Aabb {
            xmin: self.x_min,
            xmax: self.x_max,
            ymin: self.y_min,
            ymax: self.y_max,
        }
    }

    /// Whether the segment from `a` to `b` passes through its interior (slab test;
    /// touching an edge does not block).
    pub fn blocks(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, d, lo, hi) in [
            (a.0, b.0 - a.0, self.x_min, self.x_max),
            (a.1, b.1 - a.1, self.y_min, self.y_max),
        ] {
            if d.abs() < 1e-12 {
                if p <= lo || p >= hi {
                    return false;
                }
                continue;
            }
            let (mut u, mut v) = ((lo - p) / d, (hi - p) / d);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            t0 = t0.max(u);
            t1 = t1.min(v);
            if t0 >= t1 {
                return false;
            }
        }
        true
    }
}

impl PerceptionParams {
    /// Whether this is perfect perception: unlimited range, no occluders, no noise
    /// and no misses (the track memory and the unseen density then never matter).
    pub fn is_perfect(&self) -> bool {
        self.range.is_none()
            && self.occluders.is_empty()
            && self.noise == PerceptionNoise::default()
            && self.miss_probability == 0.0
    }

    /// Whether every field has its default (the block is then not written).
    pub fn is_default(&self) -> bool {
        *self == PerceptionParams::default()
    }

    /// Where the sensor of an ego with body `ego` is.
    pub fn sensor(&self, ego: &Obb) -> (f64, f64) {
        self.sensor_from((ego.cx, ego.cy), ego.axis)
    }

    /// Where the sensor is for an ego body centred at `centre` heading along the
    /// unit vector `axis`.
    pub fn sensor_from(&self, centre: (f64, f64), axis: (f64, f64)) -> (f64, f64) {
        (
            centre.0 + axis.0 * self.sensor_ahead,
            centre.1 + axis.1 * self.sensor_ahead,
        )
    }

    /// Whether the point `p` is in sight of a sensor at `sensor`: within range
    /// and with no occluder on the way.
    pub fn sees_point(&self, sensor: (f64, f64), p: (f64, f64)) -> bool {
        if let Some(range) = self.range {
            let (dx, dy) = (p.0 - sensor.0, p.1 - sensor.1);
            if dx * dx + dy * dy > range * range {
                return false;
            }
        }
        !self.occluders.iter().any(|o| o.blocks(sensor, p))
    }

    /// Whether some part of `body` is in sight of a sensor at `sensor` (one of its
    /// corners or its centre).
    pub fn sees(&self, sensor: (f64, f64), body: &Obb) -> bool {
        self.sees_point(sensor, (body.cx, body.cy))
            || body.corners().iter().any(|&c| self.sees_point(sensor, c))
    }

    /// Checks the block's values against the rest of `sc` (its roads and vehicle);
    /// the error names the field (`perception.occluders[2]`). An occluder may not
    /// overlap a road's surface.
    pub fn validate(&self, sc: &Scenario) -> Result<(), ScenarioError> {
        let road = &Road::new(sc);
        let invalid = |field: String, message: String| ScenarioError::World { field, message };
        let finite_non_negative = |field: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    format!("perception.{field}"),
                    format!("= {v}: must be a non-negative finite number"),
                ))
            }
        };
        if let Some(range) = self.range {
            if !(range.is_finite() && range > 0.0) {
                return Err(invalid(
                    "perception.range".into(),
                    format!("= {range}: must be a positive finite number (null: unlimited)"),
                ));
            }
        }
        let half = sc.vehicle.length / 2.0;
        if !(self.sensor_ahead.is_finite() && self.sensor_ahead.abs() <= half) {
            return Err(invalid(
                "perception.sensor_ahead".into(),
                format!(
                    "= {}: must be within the ego's body, in [-{half}, {half}] (vehicle.length / 2)",
                    self.sensor_ahead
                ),
            ));
        }
        finite_non_negative("noise.position", self.noise.position)?;
        finite_non_negative("noise.speed", self.noise.speed)?;
        finite_non_negative("noise.heading", self.noise.heading)?;
        finite_non_negative("memory", self.memory)?;
        if let Some(d) = self.unseen_density {
            finite_non_negative("unseen_density", d)?;
        }
        let p = self.miss_probability;
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(invalid(
                "perception.miss_probability".into(),
                format!("= {p}: must be a probability in [0, 1]"),
            ));
        }
        for (i, o) in self.occluders.iter().enumerate() {
            let field = || format!("perception.occluders[{i}]");
            let values = [o.x_min, o.x_max, o.y_min, o.y_max];
            if values.iter().any(|v| !v.is_finite()) {
                return Err(invalid(field(), "has a non-finite coordinate".into()));
            }
            if o.x_max <= o.x_min || o.y_max <= o.y_min {
                return Err(invalid(
                    field(),
                    format!(
                        "has no area (x {}..{}, y {}..{}): x_max must exceed x_min and y_max y_min",
                        o.x_min, o.x_max, o.y_min, o.y_max
                    ),
                ));
            }
            for route in [Route::Horizontal, Route::Vertical] {
                let s = road.surface(route);
                let overlaps =
                    o.x_min < s.xmax && o.x_max > s.xmin && o.y_min < s.ymax && o.y_max > s.ymin;
                if overlaps {
                    return Err(invalid(
                        field(),
                        format!(
                            "overlaps the {} road's surface (x {}..{}, y {}..{}); \
                             occluders stand beside the roads",
                            match route {
                                Route::Horizontal => "horizontal",
                                Route::Vertical => "vertical",
                            },
                            s.xmin,
                            s.xmax,
                            s.ymin,
                            s.ymax
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// One tracked vehicle: what the ego last perceived of it (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// Its track id (the vehicle's id).
    pub id: u32,
    /// Its perceived state (coasted while not detected).
    pub state: VehicleState,
    /// Its road.
    pub route: Route,
    /// Its lane, from its perceived position.
    pub lane: Lane,
    /// The step it was last detected.
    pub seen_step: u32,
    /// Its speed's change over the last step it was detected on both, m/s² (0
    /// otherwise).
    pub acceleration: f64,
    /// It was seen stopped in its stop region.
    pub has_stopped: bool,
    /// Steps it was seen stopped in its stop region.
    pub stopped_steps: u32,
    /// It was seen past the point where drivers hold at their line (driving off;
    /// a vehicle creeping up behind the queue has not), or drives on a road
    /// without a stop.
    pub started: bool,
}

impl Default for Track {
    fn default() -> Self {
        Track {
            id: 0,
            state: VehicleState::default(),
            route: Route::Horizontal,
            lane: Lane::Right,
            seen_step: 0,
            acceleration: 0.0,
            has_stopped: false,
            stopped_steps: 0,
            started: false,
        }
    }
}

/// The ego's tracks (at most [`MAX_OTHERS`], in id order); fixed size, so copying
/// a world never allocates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tracks {
    tracks: [Track; MAX_OTHERS],
    len: usize,
}

/// One detection: a vehicle's id, road and measured state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Detection {
    pub(crate) id: u32,
    pub(crate) route: Route,
    pub(crate) lane: Lane,
    pub(crate) state: VehicleState,
}

impl Tracks {
    /// The tracks, in id order.
    pub fn as_slice(&self) -> &[Track] {
        &self.tracks[..self.len]
    }

    /// One step of tracking on `step`: the `detections` update (or open) their
    /// tracks; the others coast one step and are dropped after `memory` seconds
    /// or past their road's end. When the list is full, a detection replaces the
    /// track not detected for longest.
    pub(crate) fn update(
        &mut self,
        step: u32,
        detections: &[Detection],
        sc: &Scenario,
        road: &Road,
    ) {
        let dt = sc.dt;
        let memory_steps = (sc.perception.memory / dt).round() as u32;
        let mut updated = [false; MAX_OTHERS];
        for d in detections {
            let at = match self.tracks[..self.len].iter().position(|t| t.id == d.id) {
                Some(k) => k,
                None => {
                    let k = if self.len < MAX_OTHERS {
                        self.len += 1;
                        self.len - 1
                    } else {
                        // the oldest track not detected on this step
                        match (0..self.len)
                            .filter(|&k| !updated[k])
                            .min_by_key(|&k| self.tracks[k].seen_step)
                        {
                            Some(k) => k,
                            None => continue,
                        }
                    };
                    let stops = d.route == Route::Horizontal || sc.world.crossing_road_stops();
                    self.tracks[k] = Track {
                        id: d.id,
                        state: d.state,
                        route: d.route,
                        lane: d.lane,
                        seen_step: step,
                        acceleration: 0.0,
                        has_stopped: false,
                        stopped_steps: 0,
                        started: !stops,
                    };
                    updated[k] = true;
                    observe_stop(&mut self.tracks[k], sc, road);
                    continue;
                }
            };
            let t = &mut self.tracks[at];
            t.acceleration = if t.seen_step + 1 == step {
                (d.state.v - t.state.v) / dt
            } else {
                0.0
            };
            t.state = d.state;
            t.lane = d.lane;
            t.seen_step = step;
            updated[at] = true;
            observe_stop(t, sc, road);
        }
        let mut kept = 0;
        for (k, &was_updated) in updated.iter().enumerate().take(self.len) {
            let mut t = self.tracks[k];
            if !was_updated {
                if step.saturating_sub(t.seen_step) > memory_steps {
                    continue;
                }
                let (s, c) = Road::heading(t.route).sin_cos();
                t.state.x += t.state.v * c * dt;
                t.state.y += t.state.v * s * dt;
                t.acceleration = 0.0;
                // gone once its rear has passed the road's end, as the world drops it
                if body_centre_s(&t, sc) - sc.vehicle.length / 2.0 > road.end() {
                    continue;
                }
            }
            self.tracks[kept] = t;
            kept += 1;
        }
        self.len = kept;
        self.tracks[..self.len].sort_unstable_by_key(|t| t.id);
    }
}

/// Updates a just-detected track's stop state from its perceived state.
fn observe_stop(t: &mut Track, sc: &Scenario, road: &Road) {
    let body = Obb::of_vehicle(&t.state, &sc.vehicle);
    let (s, d) = Road::to_road(t.route, body.cx, body.cy);
    let front = s + sc.vehicle.length / 2.0;
    let stops = t.route == Route::Horizontal || sc.world.crossing_road_stops();
    let stopped = t.state.v <= sc.aps.stopped_speed;
    if stops && road.s_in_stop_region(front) && d.abs() <= road.lane_width && stopped {
        t.has_stopped = true;
        t.stopped_steps += 1;
    }
    // a driver holds at its stop point, just short of the line (creeping up to it
    // behind the queue is not driving off): past that point it has driven off
    if front > road.entry() - DRIVE_OFF_MARGIN {
        t.started = true;
    }
}

/// The road coordinate of a track's body centre (its state is the rear axle's), m.
fn body_centre_s(t: &Track, sc: &Scenario) -> f64 {
    let body = Obb::of_vehicle(&t.state, &sc.vehicle);
    Road::to_road(t.route, body.cx, body.cy).0
}

/// How far before the intersection's entry line a vehicle's front must be for the
/// ego to see it as driving off, m: just past where a default driver holds
/// (`stop_margin` 0.5 m before the line).
const DRIVE_OFF_MARGIN: f64 = 0.4;

/// A measurement of `state` with the block's noise (drawn only where a standard
/// deviation is positive, in the order x, y, speed, heading).
pub(crate) fn measured(
    p: &PerceptionParams,
    state: VehicleState,
    rng: &mut ChaCha8Rng,
) -> VehicleState {
    let n = &p.noise;
    let mut draw = |sigma: f64| {
        if sigma > 0.0 {
            sigma * standard_normal(rng)
        } else {
            0.0
        }
    };
    VehicleState {
        x: state.x + draw(n.position),
        y: state.y + draw(n.position),
        v: (state.v + draw(n.speed)).max(0.0),
        theta: state.theta + draw(n.heading),
        psi: state.psi,
    }
}

/// Whether the sensor misses a vehicle in sight on this step.
pub(crate) fn missed(p: &PerceptionParams, rng: &mut ChaCha8Rng) -> bool {
    p.miss_probability > 0.0 && rng.random_bool(p.miss_probability)
}

/// A stretch of an approach lane out of the sensor's sight, before the
/// intersection: a vehicle with its front at `front_s` (its road coordinate) is
/// wholly out of sight, as is every position down to `start_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnseenStretch {
    /// The road.
    pub route: Route,
    /// The lane.
    pub lane: Lane,
    /// The road coordinate of the stretch's upstream end, m.
    pub start_s: f64,
    /// The largest front-bumper coordinate at which a vehicle is wholly out of
    /// sight (the nearest to the intersection it could hide), m.
    pub front_s: f64,
}

/// Where a vehicle could be out of the ego's sight on the lanes that lead into the
/// intersection (every lane of both roads, from its start to the intersection's
/// entry): per lane, each maximal run of positions, sampled every metre of the
/// front bumper, at which a vehicle's body would be wholly out of sight of a
/// sensor at `sensor`. Empty under perfect perception.
pub fn unseen_stretches(sc: &Scenario, road: &Road, sensor: (f64, f64)) -> Vec<UnseenStretch> {
    let p = &sc.perception;
    let mut out = Vec::new();
    if p.range.is_none() && p.occluders.is_empty() {
        return out;
    }
    let length = sc.vehicle.length;
    let first = road.start() + length;
    let last = road.entry();
    let steps = ((last - first).max(0.0)).floor() as usize;
    for route in [Route::Horizontal, Route::Vertical] {
        for lane in [Lane::Right, Lane::Left] {
            let mut run: Option<(f64, f64)> = None;
            for k in 0..=steps {
                let front = first + k as f64;
                let hidden = {
                    let state = crate::sampling::state_in_lane(sc, route, lane, front, 0.0);
                    let body = Obb::of_vehicle(&state, &sc.vehicle);
                    !p.sees(sensor, &body)
                };
                match (&mut run, hidden) {
                    (Some((_, end)), true) => *end = front,
                    (None, true) => run = Some((front - length, front)),
                    (Some((start, end)), false) => {
                        out.push(UnseenStretch {
                            route,
                            lane,
                            start_s: *start,
                            front_s: *end,
                        });
                        run = None;
                    }
                    (None, false) => {}
                }
            }
            if let Some((start, end)) = run {
                out.push(UnseenStretch {
                    route,
                    lane,
                    start_s: start,
                    front_s: end,
                });
            }
        }
    }
    out
}

/// The ego's perception state inside a world: its generator, its tracks, and the
/// decision side evaluated on the perceived object list (the other vehicles, their
/// facts, the ego's own stop queue and leader, the decision APs and the
/// observation). Inert under perfect perception. Fixed size.
#[derive(Clone, Debug)]
pub(crate) struct Percept {
    /// Whether perception is not perfect (else the decision side is the truth).
    pub(crate) active: bool,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) tracks: Tracks,
    /// Bit i: the world's other vehicle i was detected on the last step.
    pub(crate) detected: u64,
    pub(crate) others: [Vehicle; MAX_OTHERS],
    pub(crate) facts: [VehicleFacts; MAX_OTHERS],
    pub(crate) n: usize,
    pub(crate) queue: StopQueue,
    pub(crate) leader: Option<(usize, Leader)>,
    pub(crate) aps: Valuation,
    pub(crate) obs: Observation,
}

/// The perception generator's seed for an episode's `seed` (its own stream, so
/// that perception never shifts the world's draws).
pub(crate) fn perception_seed(seed: u64) -> u64 {
    seed ^ 0x5045_5243_4550_5431
}

impl Percept {
    /// The state of a fresh episode of `scenario` from `seed`.
    pub(crate) fn new(scenario: &Scenario, seed: u64) -> Percept {
        Percept {
            active: !scenario.perception.is_perfect(),
            rng: ChaCha8Rng::seed_from_u64(perception_seed(seed)),
            tracks: Tracks::default(),
            detected: 0,
            others: [Vehicle::default(); MAX_OTHERS],
            facts: [VehicleFacts::default(); MAX_OTHERS],
            n: 0,
            queue: StopQueue::new(),
            leader: None,
            aps: Valuation(0),
            obs: Observation::default(),
        }
    }
}

/// What the evaluation of the decision side overwrites in a world: its vehicle
/// slots and what is derived from them.
struct Slots {
    others: [Vehicle; MAX_OTHERS],
    facts: [VehicleFacts; MAX_OTHERS],
    n_others: usize,
    queue: StopQueue,
    leader: Option<(usize, Leader)>,
    aps: Valuation,
    latches: crate::aps::Latches,
    obs: Observation,
}

impl Slots {
    fn of(w: &World) -> Slots {
        Slots {
            others: w.others,
            facts: w.facts,
            n_others: w.n_others,
            queue: w.queue,
            leader: w.leader,
            aps: w.aps,
            latches: w.latches,
            obs: w.obs,
        }
    }

    fn restore(self, w: &mut World) {
        w.others = self.others;
        w.facts = self.facts;
        w.n_others = self.n_others;
        w.queue = self.queue;
        w.leader = self.leader;
        w.aps = self.aps;
        w.latches = self.latches;
        w.obs = self.obs;
    }
}

impl World {
    /// One step of perception (see the module docs): when `measure`, the sensor
    /// detects and the tracks update; then the decision side is evaluated on the
    /// perceived object list. Nothing under perfect perception.
    pub(crate) fn perceive(&mut self, measure: bool) {
        if !self.percept.active {
            return;
        }
        let scenario = Arc::clone(&self.scenario);
        let sc = &*scenario;
        let p = &sc.perception;
        if measure {
            let sensor = p.sensor(&self.ego_body);
            let mut detections = [Detection {
                id: 0,
                route: Route::Horizontal,
                lane: Lane::Right,
                state: VehicleState::default(),
            }; MAX_OTHERS];
            let (mut n, mut detected) = (0, 0u64);
            for i in 0..self.n_others {
                let (v, f) = (&self.others[i], &self.facts[i]);
                if !p.sees(sensor, &f.body) || missed(p, &mut self.percept.rng) {
                    continue;
                }
                let state = measured(p, v.state, &mut self.percept.rng);
                let (_, d) = Road::to_road(v.route, state.x, state.y);
                detections[n] = Detection {
                    id: v.id,
                    route: v.route,
                    lane: self.road.lane_of(d).unwrap_or(v.lane),
                    state,
                };
                n += 1;
                detected |= 1 << i;
            }
            let road = self.road;
            self.percept
                .tracks
                .update(self.step, &detections[..n], sc, &road);
            self.percept.detected = detected;
        }
        let mut perceived = [Vehicle::default(); MAX_OTHERS];
        let tracks = self.percept.tracks.as_slice();
        for (slot, t) in perceived.iter_mut().zip(tracks) {
            let mut memory = DriverMemory {
                has_stopped: t.has_stopped,
                stopped_steps: t.stopped_steps,
                ..DriverMemory::default()
            };
            if t.started {
                memory.go = true;
                memory.delay_steps = 0;
            }
            // the driver's kind is not perceived; the default one stands in
            *slot = Vehicle::on_route(
                t.id,
                t.route,
                t.lane,
                t.state,
                DriverKind::Aggressive,
                memory,
            )
            .with_heading(t.state.theta);
            slot.acceleration = t.acceleration;
        }
        let n = tracks.len();
        // evaluate with the perceived vehicles and the ego's own queue in the world's
        // place, then put the truth back
        let truth = Slots::of(self);
        self.others = perceived;
        self.n_others = n;
        self.queue = self.percept.queue;
        self.refresh(sc);
        self.obs = observation::observe(self);
        let pc = &mut self.percept;
        pc.others = self.others;
        pc.facts = self.facts;
        pc.n = n;
        pc.queue = self.queue;
        pc.leader = self.leader;
        pc.aps = self.aps;
        pc.obs = self.obs;
        truth.restore(self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn building() -> Occluder {
        Occluder {
            x_min: -40.0,
            x_max: -6.0,
            y_min: 6.0,
            y_max: 40.0,
        }
    }

    #[test]
    fn a_building_blocks_the_segments_through_it_only() {
        let b = building();
        assert!(b.blocks((-30.0, -2.0), (-2.0, 30.0)));
        assert!(!b.blocks((-5.0, -2.0), (-2.0, 30.0)));
        assert!(!b.blocks((-30.0, -2.0), (-20.0, 3.0)));
        // along an edge is not through it
        assert!(!b.blocks((-50.0, 6.0), (0.0, 6.0)));
        // wholly inside is blocked
        assert!(b.blocks((-20.0, 20.0), (-10.0, 10.0)));
    }

    /// A track as a detection of a vehicle with its front bumper at `front_s`.
    fn track_with_front(sc: &Scenario, route: Route, front_s: f64, speed: f64) -> Track {
        Track {
            state: crate::sampling::state_in_lane(sc, route, Lane::Right, front_s, speed),
            route,
            ..Track::default()
        }
    }

    #[test]
    fn a_track_is_placed_by_its_body_not_its_rear_axle() {
        let sc = Scenario::default();
        let road = Road::new(&sc);
        // stopped with its front just inside the stop region: it has stopped there
        let mut t = track_with_front(&sc, Route::Horizontal, road.stop_region_start() + 0.3, 0.0);
        observe_stop(&mut t, &sc, &road);
        assert!(t.has_stopped && !t.started);
        // held just short of its stop point: not yet driving off
        let hold = road.entry() - DRIVE_OFF_MARGIN;
        let mut t = track_with_front(&sc, Route::Horizontal, hold - 0.2, 0.0);
        observe_stop(&mut t, &sc, &road);
        assert!(!t.started);
        let mut t = track_with_front(&sc, Route::Horizontal, hold + 0.2, 2.0);
        observe_stop(&mut t, &sc, &road);
        assert!(t.started);
        // its rear at the road's end: still there, a step later gone
        let rear_at_end = road.end() + sc.vehicle.length;
        let t = track_with_front(&sc, Route::Horizontal, rear_at_end - 0.05, 5.0);
        assert!(body_centre_s(&t, &sc) - sc.vehicle.length / 2.0 <= road.end());
        let t = track_with_front(&sc, Route::Horizontal, rear_at_end + 0.05, 5.0);
        assert!(body_centre_s(&t, &sc) - sc.vehicle.length / 2.0 > road.end());
    }

    #[test]
    fn range_and_occluders_decide_sight() {
        let p = PerceptionParams {
            range: Some(20.0),
            occluders: vec![building()],
            ..PerceptionParams::default()
        };
        assert!(!p.is_perfect());
        assert!(PerceptionParams::default().is_perfect());
        assert!(p.sees_point((0.0, 0.0), (19.0, 0.0)));
        assert!(!p.sees_point((0.0, 0.0), (21.0, 0.0)));
        assert!(!p.sees_point((-12.0, -2.0), (-2.0, 15.0)));
    }

    #[test]
    fn bad_blocks_name_their_field() {
        let sc = Scenario::default();
        let check = |p: PerceptionParams| p.validate(&sc).unwrap_err().to_string();
        let on_road = Occluder {
            x_min: -10.0,
            x_max: -5.0,
            y_min: -2.0,
            y_max: 10.0,
        };
        let flat = Occluder {
            y_max: 6.0,
            ..building()
        };
        let e = check(PerceptionParams {
            occluders: vec![building(), building(), on_road],
            ..Default::default()
        });
        assert!(
            e.contains("perception.occluders[2]") && e.contains("overlaps"),
            "{e}"
        );
        let e = check(PerceptionParams {
            occluders: vec![flat],
            ..Default::default()
        });
        assert!(
            e.contains("perception.occluders[0]") && e.contains("no area"),
            "{e}"
        );
        let e = check(PerceptionParams {
            range: Some(-1.0),
            ..Default::default()
        });
        assert!(e.contains("perception.range"), "{e}");
        let e = check(PerceptionParams {
            miss_probability: 1.5,
            ..Default::default()
        });
        assert!(e.contains("perception.miss_probability"), "{e}");
        let e = check(PerceptionParams {
            noise: PerceptionNoise {
                speed: f64::NAN,
                ..Default::default()
            },
            ..Default::default()
        });
        assert!(e.contains("perception.noise.speed"), "{e}");
    }
}
