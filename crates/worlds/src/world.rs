//! The world: state, `reset`, `step`; placing vehicles (`place`), judging a state
//! (`judge`) and reading it (`read`) are its submodules.
//!
//! One step, in order: the ego's input is checked and applied (clipped, see
//! `dynamics`); every other driver decides on the current state (`drivers`); all
//! vehicles move (RK4); vehicles whose rear has passed their road's end leave the
//! world; the stop queue is updated; new vehicles may arrive at the road
//! starts (`traffic.arrival_rate`); the APs are evaluated; the traffic rules are
//! stepped; the outcome is decided; the interaction statistics
//! (`stats::InteractionStats`) are updated; the observation is built.
//!
//! Outcomes, by precedence on one step: **collision** (the ego's body overlaps an
//! other's) > **violation** (a traffic rule became FALSE, or the ego left the road) >
//! **success** (`goal_reached`) > **timeout** (`max_steps` steps taken). The state
//! after `reset` is checked the same way (a hand-placed start may already be over).
//!
//! `World: Clone` copies fixed-size arrays and bumps reference counts; stepping never
//! allocates (except the reason string of a final outcome). A planner's copy should
//! be [`World::reseed`]ed so that it does not see the real world's future draws nor
//! the other drivers' hidden intentions.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use wisemove_verifier::{PropertySet, Valuation, Verdict, VerifierError};

use crate::aps::{self, Ap, Latches};
use crate::collision::Obb;
use crate::drivers::{self, DriverMemory, Leader};
use crate::dynamics::{applied_action, rk4_step, straight_step, Action, ActionError, VehicleState};
use crate::geometry::{Lane, Road, Route};
use crate::kind::{CrossingRoad, WorldKind};
use crate::observation::{self, Observation};
use crate::outcome::{Cause, CollisionPlace, Outcome, OutcomeKind};
use crate::perception::{Percept, Track};
use crate::priority::{QueueCandidate, StopQueue, EGO_ID};
use crate::rules;
use crate::sampling::{self, Placement};
use crate::scenario::{DriverKind, Scenario, ScenarioError, MAX_OTHERS};
use crate::stats::InteractionStats;

mod judge;
mod place;
mod read;

pub use place::PlacementError;

/// An other (non-ego) vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    /// Stable id within the episode (1, 2, ...; the ego is 0).
    pub id: u32,
    /// Its state.
    pub state: VehicleState,
    /// The road it drives on.
    pub route: Route,
    /// Its lane (it never changes lanes).
    pub lane: Lane,
    /// Its driver.
    pub driver: DriverKind,
    /// What its driver remembers.
    pub memory: DriverMemory,
    /// Its acceleration over the last step, m/s² (0 on the step it appeared).
    pub acceleration: f64,
    /// (cos θ, sin θ) of its fixed heading.
    dir: (f64, f64),
}

impl Vehicle {
    /// A vehicle of `route` (the one constructor of every other vehicle): its heading
    /// is set to the road's and its steering angle to zero, whatever `state` says
    /// (other vehicles never steer).
    pub(crate) fn on_route(
        id: u32,
        route: Route,
        lane: Lane,
        state: VehicleState,
        driver: DriverKind,
        memory: DriverMemory,
    ) -> Vehicle {
        let theta = Road::heading(route);
        let (sin, cos) = theta.sin_cos();
        Vehicle {
            id,
            state: VehicleState {
                theta,
                psi: 0.0,
                ..state
            },
            route,
            lane,
            driver,
            memory,
            acceleration: 0.0,
            dir: (cos, sin),
        }
    }

    /// The same vehicle seen heading `theta` (a perceived heading; the world's own
    /// vehicles keep their road's).
    pub(crate) fn with_heading(mut self, theta: f64) -> Vehicle {
        self.state.theta = theta;
        let (sin, cos) = theta.sin_cos();
        self.dir = (cos, sin);
        self
    }

    /// Its body.
    pub fn body(&self, vehicle: &crate::scenario::VehicleParams) -> Obb {
        Obb::with_direction(&self.state, self.dir, vehicle)
    }
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            id: 0,
            state: VehicleState::default(),
            route: Route::Horizontal,
            lane: Lane::Right,
            driver: DriverKind::Aggressive,
            memory: DriverMemory::default(),
            acceleration: 0.0,
            dir: (1.0, 0.0),
        }
    }
}

/// Per-step geometric facts about an other vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleFacts {
    /// Its body.
    pub body: Obb,
    /// Road coordinate of its front bumper, m.
    pub front_s: f64,
    /// Road coordinate of its rear bumper, m.
    pub rear_s: f64,
    /// Its front is in its stop region.
    pub in_stop_region: bool,
    /// Its body overlaps the intersection square.
    pub in_intersection: bool,
    /// No vehicle of its lane (the ego included) is ahead of it before the
    /// intersection: it is the one at the line, that may queue and go.
    pub first_in_lane: bool,
}

impl Default for VehicleFacts {
    fn default() -> Self {
        VehicleFacts {
            body: Obb {
                cx: 0.0,
                cy: 0.0,
                axis: (1.0, 0.0),
                half_length: 0.0,
                half_width: 0.0,
            },
            front_s: 0.0,
            rear_s: 0.0,
            in_stop_region: false,
            in_intersection: false,
            first_in_lane: true,
        }
    }
}

/// The ego's extent in one road's frame (for others that may follow it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Extent {
    /// Road coordinate of the body's centre, m.
    pub(crate) s_centre: f64,
    /// Smallest road coordinate of the body's corners, m.
    pub(crate) s_min: f64,
    /// Smallest lateral coordinate of the body's corners, m.
    pub(crate) d_min: f64,
    /// Largest lateral coordinate of the body's corners, m.
    pub(crate) d_max: f64,
    /// Speed along the road, m/s (never negative).
    pub(crate) speed: f64,
}

/// What a step reports besides the observation.
#[derive(Clone, Debug, PartialEq)]
pub struct Info {
    /// The outcome, on the step the episode ends.
    pub outcome: Option<Outcome>,
    /// The APs of the new state as the ego perceives it (what options and planners
    /// decide on; [`World::aps`]).
    pub aps: Valuation,
    /// The APs of the true new state (what the traffic rules judge;
    /// [`World::true_aps`]); the same as `aps` under perfect perception.
    pub true_aps: Valuation,
    /// Bit i set: traffic rule i acted on this step (see [`World::rules`]).
    pub fired: u64,
    /// The verdict of every traffic rule after the new state.
    pub verdicts: VerdictBits,
    /// Steps taken since reset.
    pub step: u32,
    /// The step's cost: the weighted count of what was violated on it, each
    /// traffic rule that became FALSE (`fired`, at its `cost`) and a collision (at
    /// `costs.collision`); see [`World::cost_of`].
    pub cost: f64,
}

/// The verdicts of a property set as two bit sets (bit i: property i).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct VerdictBits {
    /// Properties whose verdict is TRUE.
    pub true_bits: u64,
    /// Properties whose verdict is FALSE.
    pub false_bits: u64,
}

impl VerdictBits {
    /// The verdicts of every property of `set`.
    pub fn of(set: &PropertySet) -> VerdictBits {
        let mut bits = VerdictBits::default();
        for i in 0..set.len() {
            match set.verdict(i) {
                Verdict::True => bits.true_bits |= 1 << i,
                Verdict::False => bits.false_bits |= 1 << i,
                Verdict::Undecided => {}
            }
        }
        bits
    }

    /// The verdict of property `i`.
    pub fn get(self, i: usize) -> Verdict {
        if self.true_bits >> i & 1 == 1 {
            Verdict::True
        } else if self.false_bits >> i & 1 == 1 {
            Verdict::False
        } else {
            Verdict::Undecided
        }
    }
}

/// The result of [`World::step`].
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The observation of the new state.
    pub obs: Observation,
    /// Reward of this step: rule rewards + outcome reward + `rewards.per_step`.
    pub reward: f64,
    /// The episode ended (success, collision or violation).
    pub terminated: bool,
    /// The episode hit its step limit (timeout).
    pub truncated: bool,
    /// Outcome, APs, rules that fired.
    pub info: Info,
}

/// Why a world could not be built or placed.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The traffic rules do not compile.
    #[error("traffic rules: {0}")]
    Rules(#[from] VerifierError),
    /// A hand-placed start is unusable.
    #[error("placement: {0}")]
    Placement(#[from] PlacementError),
}

/// A world of either kind ([`WorldKind`], chosen by the scenario's `world`): the
/// one interface that options, planners, learners, evaluation and rendering use.
#[derive(Clone)]
pub struct World {
    pub(crate) scenario: Arc<Scenario>,
    pub(crate) road: Road,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) seed: u64,
    pub(crate) step: u32,
    pub(crate) ego: VehicleState,
    pub(crate) ego_body: Obb,
    pub(crate) extents: [Extent; 2],
    pub(crate) target_lane: Lane,
    pub(crate) last_action: Action,
    pub(crate) latches: Latches,
    pub(crate) others: [Vehicle; MAX_OTHERS],
    pub(crate) n_others: usize,
    /// The id the next arriving vehicle gets.
    pub(crate) next_id: u32,
    pub(crate) stats: InteractionStats,
    pub(crate) facts: [VehicleFacts; MAX_OTHERS],
    pub(crate) queue: StopQueue,
    pub(crate) leader: Option<(usize, Leader)>,
    pub(crate) aps: Valuation,
    pub(crate) rules: PropertySet,
    pub(crate) obs: Observation,
    pub(crate) outcome: Option<Outcome>,
    /// What the ego perceives (inert under perfect perception).
    pub(crate) percept: Percept,
}

impl World {
    /// A world for `scenario` (checked), reset with seed 0.
    pub fn new(scenario: Scenario) -> Result<World, WorldError> {
        scenario.validate()?;
        let rules = rules::traffic_rules(&scenario)?;
        let road = Road::new(&scenario);
        let ego = VehicleState {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            v: 0.0,
            psi: 0.0,
        };
        let ego_body = Obb::of_vehicle(&ego, &scenario.vehicle);
        let percept = Percept::new(&scenario, 0);
        let mut world = World {
            scenario: Arc::new(scenario),
            road,
            rng: ChaCha8Rng::seed_from_u64(0),
            seed: 0,
            step: 0,
            ego,
            ego_body,
            extents: [Extent::default(); 2],
            target_lane: Lane::Right,
            last_action: Action {
                acc: 0.0,
                psi_dot: 0.0,
            },
            latches: Latches::default(),
            others: [Vehicle::default(); MAX_OTHERS],
            n_others: 0,
            next_id: 1,
            stats: InteractionStats::default(),
            facts: [VehicleFacts::default(); MAX_OTHERS],
            queue: StopQueue::new(),
            leader: None,
            aps: Valuation(0),
            rules,
            obs: Observation::default(),
            outcome: None,
            percept,
        };
        world.reset(0);
        Ok(world)
    }

    /// A world for `scenario` started from a hand-placed state (see [`World::place`]).
    pub fn with_state(
        scenario: Scenario,
        ego: VehicleState,
        others: &[Placement],
        seed: u64,
    ) -> Result<World, WorldError> {
        let mut world = World::new(scenario)?;
        world.place(ego, others, seed)?;
        Ok(world)
    }

    /// Starts a new random episode (see `sampling`) from `seed`; returns the first
    /// observation.
    pub fn reset(&mut self, seed: u64) -> Observation {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.seed = seed;
        let start = sampling::sample_start(&self.scenario, &mut self.rng);
        let mut placed = [Placement {
            state: start.ego,
            route: Route::Horizontal,
            driver: DriverKind::Aggressive,
        }; MAX_OTHERS];
        let mut n = 0;
        for p in start.others.iter().flatten() {
            placed[n] = *p;
            n += 1;
        }
        self.install(start.ego, &placed[..n], start.ego_lane, start.slow);
        self.obs
    }

    /// Re-seeds the world's generator and redraws, from it, what an observer cannot
    /// know of the other drivers (the intentions of those that have not started off
    /// from their stop yet: stop duration, reaction delay, impatience; see
    /// `DriverMemory::redraw_hidden`), so that a copy made for planning neither
    /// shares the real world's future draws nor knows the real drivers' minds.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.percept.rng = ChaCha8Rng::seed_from_u64(crate::perception::perception_seed(seed));
        let scenario = Arc::clone(&self.scenario);
        for v in &mut self.others[..self.n_others] {
            v.memory.redraw_hidden(v.driver, &scenario, &mut self.rng);
        }
    }

    /// Advances one step with the ego's `action` (clipped to its bounds). Errors on a
    /// NaN or infinite input, or when the episode is already over; the world is then
    /// unchanged.
    pub fn step(&mut self, action: Action) -> Result<Step, ActionError> {
        if let Some(o) = &self.outcome {
            return Err(ActionError::EpisodeOver {
                outcome: o.kind().as_str(),
            });
        }
        let scenario = Arc::clone(&self.scenario);
        let sc = &*scenario;
        let dt = sc.dt;
        let applied = applied_action(&self.ego, action, &sc.vehicle, dt)?;

        let mut accs = [0.0f64; MAX_OTHERS];
        for (i, acc) in accs.iter_mut().enumerate().take(self.n_others) {
            *acc = self.drive_other(i, sc);
        }
        self.ego = rk4_step(&self.ego, applied, &sc.vehicle, dt);
        for (v, &acc) in self.others[..self.n_others].iter_mut().zip(&accs) {
            let before = v.state.v;
            v.state = straight_step(&v.state, acc, v.dir, dt);
            v.acceleration = (v.state.v - before) / dt;
        }
        self.last_action = applied;
        self.step += 1;
        self.remove_departed(sc);
        self.refresh(sc);
        if self.arrivals(sc) {
            self.refresh(sc);
        }
        let set = self.rules.step(self.aps);
        let outcome = self.decide_outcome(set.fired, set.terminate);
        self.update_stats();
        self.obs = observation::observe(self);
        self.perceive(true);

        let r = &sc.rewards;
        let mut reward = set.reward + r.per_step;
        let (mut terminated, mut truncated) = (false, false);
        if let Some(o) = &outcome {
            match o.kind() {
                OutcomeKind::Success => reward += r.success,
                OutcomeKind::Collision => reward += r.collision,
                OutcomeKind::Violation => {}
                OutcomeKind::Timeout => reward += r.timeout,
            }
            terminated = o.kind() != OutcomeKind::Timeout;
            truncated = o.kind() == OutcomeKind::Timeout;
        }
        let collided = outcome
            .as_ref()
            .is_some_and(|o| o.kind() == OutcomeKind::Collision);
        let cost = self.cost_of(set.fired, collided);
        self.outcome = outcome.clone();
        Ok(Step {
            obs: *self.observation(),
            reward,
            terminated,
            truncated,
            info: Info {
                outcome,
                aps: self.aps(),
                true_aps: self.aps,
                fired: set.fired,
                verdicts: VerdictBits::of(&self.rules),
                step: self.step,
                cost,
            },
        })
    }

    /// The acceleration other vehicle `i`'s driver picks on the current state (and
    /// the update of its memory); see [`drivers::view_of`] and
    /// [`drivers::drive_other`].
    fn drive_other(&mut self, i: usize, sc: &Scenario) -> f64 {
        let view = drivers::view_of(self, i);
        let v = &mut self.others[i];
        drivers::drive_other(v.driver, sc, &mut v.memory, &view, &mut self.rng)
    }

    /// New vehicles at the road starts: per road, a draw with probability
    /// `traffic.arrival_rate × dt` (`gap.major_arrival_rate × dt` on a major
    /// crossing road, [`CrossingRoad::Major`]), then a lane draw; the vehicle enters with its
    /// rear at the road's start if fewer than `traffic.max_others` others are present
    /// and it keeps `traffic.min_start_gap` to the last vehicle of that lane (the ego
    /// included), at the largest speed up to its desired one that is safe behind it.
    /// Returns whether one arrived. Needs the facts of the current state.
    fn arrivals(&mut self, sc: &Scenario) -> bool {
        let t = &sc.traffic;
        let mut arrived = false;
        for route in [Route::Horizontal, Route::Vertical] {
            let rate = match (route, sc.world.definition().crossing_road) {
                (Route::Horizontal, _) | (Route::Vertical, CrossingRoad::Stops) => t.arrival_rate,
                (Route::Vertical, CrossingRoad::Major) => sc.gap_params().major_arrival_rate,
            };
            if rate <= 0.0 || !self.rng.random_bool(rate * sc.dt) {
                continue;
            }
            let lane = if self.rng.random_bool(0.5) {
                Lane::Left
            } else {
                Lane::Right
            };
            let memory = DriverMemory::new(t.driver, sc, &mut self.rng);
            if self.n_others >= t.max_others.min(MAX_OTHERS) {
                continue;
            }
            let front = self.road.start() + sc.vehicle.length;
            let mut leader: Option<Leader> = None;
            let mut keep = |rear: f64, speed: f64| {
                if leader.is_none_or(|l| rear - front < l.gap) {
                    leader = Some(Leader {
                        gap: rear - front,
                        speed,
                    });
                }
            };
            for (w, g) in self.others[..self.n_others].iter().zip(&self.facts) {
                if w.route == route && w.lane == lane {
                    keep(g.rear_s, w.state.v);
                }
            }
            let e = &self.extents[route as usize];
            let centre = self.road.lane_centre(lane);
            let half_lane = self.road.lane_width / 2.0;
            if e.d_max > centre - half_lane && e.d_min < centre + half_lane {
                keep(e.s_min, e.speed);
            }
            let params = drivers::follower_params(t.driver, sc);
            let mut speed = memory.speed_fraction * sc.vehicle.speed_limit;
            if let Some(l) = leader {
                if l.gap < t.min_start_gap {
                    continue;
                }
                speed = speed.min(drivers::safe_speed_behind(l, params, &sc.vehicle));
            }
            if route == Route::Horizontal || sc.world.crossing_road_stops() {
                let stop_room = self.road.entry() - params.stop_margin - front;
                speed = speed.min(drivers::safe_start_speed(
                    stop_room,
                    params.planned_braking,
                    0.0,
                ));
            }
            let state = crate::sampling::state_in_lane(sc, route, lane, front, speed.max(0.0));
            self.others[self.n_others] =
                Vehicle::on_route(self.next_id, route, lane, state, t.driver, memory);
            self.next_id += 1;
            self.n_others += 1;
            arrived = true;
        }
        arrived
    }

    /// Updates the episode's [`InteractionStats`] with the current state.
    fn update_stats(&mut self) {
        let sc = &*self.scenario;
        let st = &mut self.stats;
        let aps = self.aps;
        st.leader |= aps.get(Ap::VehAhead.bit());
        let ego_in_region = aps.get(Ap::InStopRegion.bit());
        let ego_inside = aps.get(Ap::InIntersection.bit());
        if ego_in_region && aps.get(Ap::StoppedNow.bit()) {
            let ahead = self.queue.position(crate::priority::EGO_ID).unwrap_or(0) > 0;
            st.waited |=
                ahead || !aps.get(Ap::IntersectionIsClear.bit()) || !aps.get(Ap::GapIsSafe.bit());
        }
        if !sc.world.crossing_road_stops() {
            let waiting = ego_in_region && aps.get(Ap::StoppedNow.bit()) && !ego_inside;
            let entry = self.road.entry();
            for (v, f) in self.others[..self.n_others].iter().zip(&self.facts) {
                let crossed_in = f.front_s > entry && f.front_s - v.state.v * sc.dt <= entry;
                if waiting && v.route == Route::Vertical && crossed_in {
                    self.stats.gaps_rejected += 1;
                }
            }
            if ego_inside && self.stats.accepted_gap.is_none() {
                let gap = (0..self.n_others)
                    .map(|i| crate::gap::earliest_arrival(self, i))
                    .fold(f64::INFINITY, f64::min);
                self.stats.accepted_gap = Some(gap);
            }
        }
        let st = &mut self.stats;
        for (k, (v, f)) in self.others[..self.n_others]
            .iter()
            .zip(&self.facts)
            .enumerate()
        {
            st.priority_jump |= v.memory.jumped;
            if v.route == Route::Vertical && f.in_intersection && (ego_in_region || ego_inside) {
                st.crossing = true;
            }
            let (dx, dy) = (f.body.cx - self.ego_body.cx, f.body.cy - self.ego_body.cy);
            st.min_distance = st.min_distance.min((dx * dx + dy * dy).sqrt());
            if let Some((i, l)) = self.leader {
                let closing = self.ego.v - l.speed;
                if i == k && closing > 0.0 && l.gap <= sc.aps.ahead_horizon {
                    st.min_ttc = st.min_ttc.min(l.gap.max(0.0) / closing);
                }
            }
        }
    }

    /// Drops the vehicles whose rear has passed their road's end.
    fn remove_departed(&mut self, sc: &Scenario) {
        let end = self.road.end();
        let off = sc.vehicle.wheelbase / 2.0 - sc.vehicle.length / 2.0;
        let mut kept = 0;
        for i in 0..self.n_others {
            let v = self.others[i];
            let (s, _) = Road::to_road(v.route, v.state.x, v.state.y);
            if s + off <= end {
                self.others[kept] = v;
                kept += 1;
            }
        }
        self.n_others = kept;
    }

    /// Recomputes bodies, facts, the queue, the ego's leader and the APs.
    pub(crate) fn refresh(&mut self, sc: &Scenario) {
        let road = self.road;
        self.ego_body = Obb::of_vehicle(&self.ego, &sc.vehicle);
        let corners = self.ego_body.corners();
        for route in [Route::Horizontal, Route::Vertical] {
            let mut e = Extent {
                s_centre: Road::to_road(route, self.ego_body.cx, self.ego_body.cy).0,
                s_min: f64::INFINITY,
                d_min: f64::INFINITY,
                d_max: f64::NEG_INFINITY,
                speed: (self.ego.v * along(route, self.ego_body.axis)).max(0.0),
            };
            for &(x, y) in &corners {
                let (s, d) = Road::to_road(route, x, y);
                e.s_min = e.s_min.min(s);
                e.d_min = e.d_min.min(d);
                e.d_max = e.d_max.max(d);
            }
            self.extents[route as usize] = e;
        }
        let half_length = sc.vehicle.length / 2.0;
        for (v, f) in self.others[..self.n_others]
            .iter()
            .zip(self.facts.iter_mut())
        {
            let body = v.body(&sc.vehicle);
            let (s, d) = Road::to_road(v.route, body.cx, body.cy);
            let (front_s, rear_s) = (s + half_length, s - half_length);
            *f = VehicleFacts {
                body,
                front_s,
                rear_s,
                in_stop_region: (v.route == Route::Horizontal || sc.world.crossing_road_stops())
                    && road.s_in_stop_region(front_s)
                    && d.abs() <= road.lane_width,
                in_intersection: front_s > road.entry() && rear_s < road.exit(),
                first_in_lane: true,
            };
        }
        // the queue, on the ego's and the others' stop-region facts
        // only the first vehicle of a lane, with nobody of its lane ahead of it before
        // the intersection (the ego included), is at the line: it alone may join the
        // queue or be cleared to go
        let entry = road.entry();
        let ego_lane = road.lane_of(self.ego_body.cy);
        let ego_front = self.ego_body.front().0;
        for k in 0..self.n_others {
            let (v, f) = (&self.others[k], &self.facts[k]);
            let behind_other = self.other_ahead_before_entry(v.route, v.lane, f.front_s, Some(k));
            let behind_ego = v.route == Route::Horizontal
                && ego_lane == Some(v.lane)
                && ego_front > f.front_s
                && ego_front <= entry;
            self.facts[k].first_in_lane = !behind_other && !behind_ego;
        }
        let (fx, fy) = self.ego_body.front();
        let ego_first = !ego_lane
            .is_some_and(|lane| self.other_ahead_before_entry(Route::Horizontal, lane, fx, None));
        let mut candidates = [QueueCandidate {
            id: EGO_ID,
            in_stop_region: road.stop_region(Route::Horizontal).contains(fx, fy),
            stopped: self.ego.v <= sc.aps.stopped_speed && ego_first,
        }; MAX_OTHERS + 1];
        for (k, (v, f)) in self.others[..self.n_others]
            .iter()
            .zip(&self.facts)
            .enumerate()
        {
            candidates[k + 1] = QueueCandidate {
                id: v.id,
                in_stop_region: f.in_stop_region,
                stopped: v.state.v <= sc.aps.stopped_speed && f.first_in_lane,
            };
        }
        self.queue.update(self.step, &candidates[..=self.n_others]);
        self.leader = aps::ego_leader(self);
        let (bits, latches) = aps::evaluate(self);
        self.aps = bits;
        self.latches = latches;
    }

    /// Whether an other vehicle of `route`'s `lane` (but `except`) has its front
    /// ahead of road coordinate `front_s` and not past the intersection's entry line:
    /// a vehicle with one there is not the first of its lane (the one test of
    /// "first in lane", for the others and the ego alike).
    fn other_ahead_before_entry(
        &self,
        route: Route,
        lane: Lane,
        front_s: f64,
        except: Option<usize>,
    ) -> bool {
        let entry = self.road.entry();
        self.others[..self.n_others]
            .iter()
            .zip(&self.facts)
            .enumerate()
            .any(|(j, (w, g))| {
                Some(j) != except
                    && w.route == route
                    && w.lane == lane
                    && g.front_s > front_s
                    && g.front_s <= entry
            })
    }

    /// The vehicles in the world's slots (the truth, or the perceived list while
    /// the decision side is evaluated); what the APs, the observation and the
    /// drivers read.
    pub(crate) fn slot_others(&self) -> &[Vehicle] {
        &self.others[..self.n_others]
    }

    /// The facts of [`World::slot_others`].
    pub(crate) fn slot_facts(&self) -> &[VehicleFacts] {
        &self.facts[..self.n_others]
    }

    /// The ego's extent in `route`'s frame (for the other drivers that may follow it).
    pub(crate) fn ego_extent(&self, route: Route) -> &Extent {
        &self.extents[route as usize]
    }

    /// The latched APs of the state before the last evaluation.
    pub(crate) fn latches(&self) -> &Latches {
        &self.latches
    }
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("seed", &self.seed)
            .field("step", &self.step)
            .field("ego", &self.ego)
            .field("others", &self.others())
            .field("aps", &self.aps)
            .field("outcome", &self.outcome)
            .finish_non_exhaustive()
    }
}

/// cos of the angle between the unit vector `axis` and `route`'s driving direction.
fn along(route: Route, axis: (f64, f64)) -> f64 {
    match route {
        Route::Horizontal => axis.0,
        Route::Vertical => -axis.1,
    }
}
