//! The world: state, `reset`, `step`, outcomes.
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

/// Why a hand-placed start is unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// More than six other vehicles.
    #[error("{count} other vehicles given, at most {MAX_OTHERS} fit")]
    TooMany {
        /// How many were given.
        count: usize,
    },
    /// A state has a NaN or infinite component, or a negative speed.
    #[error("{who}: state {field} = {value} is not a finite value in range")]
    BadState {
        /// `ego` or `other i` (0-based).
        who: String,
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// An other vehicle's centre is not on its road's width.
    #[error("{who}: its centre is off the {route:?} road's lanes")]
    OffRoad {
        /// `other i` (0-based).
        who: String,
        /// Its road.
        route: Route,
    },
    /// [`World::set_queue_order`] got ids that are not the queued ones, or the world
    /// has already stepped.
    #[error(
        "queue order {given:?} is not a permutation of the queued vehicles {queued:?} at step 0"
    )]
    QueueOrder {
        /// The ids given.
        given: Vec<u32>,
        /// The ids queued.
        queued: Vec<u32>,
    },
    /// Two bodies overlap at the start.
    #[error("{a} and {b} overlap at the start")]
    Overlap {
        /// The first vehicle.
        a: String,
        /// The second vehicle.
        b: String,
    },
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

    /// Starts an episode from a hand-placed state: the ego's `ego` state (any finite
    /// state with v ≥ 0; |ψ| is clamped to its bound) and up to six `others`, whose
    /// ids are 1, 2, ... in the given order. The world's generator is seeded with
    /// `seed` (for the drivers' draws and the arrivals). The target lane is the ego's lane (the right
    /// one if off the road). Errors on a non-finite or negative-speed state, an other
    /// vehicle off its road, or two overlapping bodies.
    ///
    /// Vehicles stopped in their stop region join the queue at step 0, ordered by id
    /// (the ego first); [`World::set_queue_order`] changes that order. A start outside
    /// the drivers' safe envelope (an other vehicle too fast to stop before its line or
    /// too close to the one ahead; see `drivers::safe_start_speed`) is accepted, but its
    /// driver then brakes as hard as it can and may not avoid a collision. An other
    /// vehicle placed past its intersection entry line counts as cleared to go; so
    /// does the ego: with its front past the entry line it counts as having entered
    /// the stop region, stopped there and entered the intersection (the latched APs).
    pub fn place(
        &mut self,
        ego: VehicleState,
        others: &[Placement],
        seed: u64,
    ) -> Result<Observation, PlacementError> {
        if others.len() > MAX_OTHERS {
            return Err(PlacementError::TooMany {
                count: others.len(),
            });
        }
        check_state("ego", &ego)?;
        let mut bodies = [Obb::of_vehicle(&ego, &self.scenario.vehicle); MAX_OTHERS + 1];
        for (i, p) in others.iter().enumerate() {
            let who = || format!("other {i}");
            check_state(&who(), &p.state)?;
            let (_, d) = Road::to_road(p.route, p.state.x, p.state.y);
            let mut s = p.state;
            s.theta = Road::heading(p.route);
            s.psi = 0.0;
            let body = Obb::of_vehicle(&s, &self.scenario.vehicle);
            let (_, dc) = Road::to_road(p.route, body.cx, body.cy);
            if self.road.lane_of(dc).is_none() || self.road.lane_of(d).is_none() {
                return Err(PlacementError::OffRoad {
                    who: who(),
                    route: p.route,
                });
            }
            bodies[i + 1] = body;
        }
        for a in 0..=others.len() {
            for b in a + 1..=others.len() {
                if bodies[a].overlaps(&bodies[b]) {
                    let name = |k: usize| {
                        if k == 0 {
                            "the ego".to_string()
                        } else {
                            format!("other {}", k - 1)
                        }
                    };
                    return Err(PlacementError::Overlap {
                        a: name(a),
                        b: name(b),
                    });
                }
            }
        }
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.seed = seed;
        let mut ego = ego;
        ego.psi = ego.psi.clamp(
            -self.scenario.vehicle.max_steering,
            self.scenario.vehicle.max_steering,
        );
        let body = Obb::of_vehicle(&ego, &self.scenario.vehicle);
        let lane = self.road.lane_of(body.cy).unwrap_or(Lane::Right);
        self.install(ego, others, lane, None);
        Ok(self.obs)
    }

    /// Sets up the episode from checked placements; `slow` overrides one vehicle's
    /// desired speed fraction (the sampled slow leader).
    fn install(
        &mut self,
        ego: VehicleState,
        others: &[Placement],
        ego_lane: Lane,
        slow: Option<(usize, f64)>,
    ) {
        let scenario = Arc::clone(&self.scenario);
        self.step = 0;
        self.ego = ego;
        self.target_lane = ego_lane;
        self.last_action = Action {
            acc: 0.0,
            psi_dot: 0.0,
        };
        // An ego whose front is already past the intersection's entry line came
        // through the all-way stop the way the rules ask: it entered the stop region,
        // stopped there and entered the intersection. Without this a hand-placed start
        // beyond the intersection would carry latches no driven episode can have.
        let front = Obb::of_vehicle(&ego, &scenario.vehicle).front().0;
        let through = front > self.road.entry();
        self.latches = Latches {
            has_entered_stop_region: through,
            has_stopped_in_stop_region: through,
            has_entered_intersection: through,
        };
        self.queue.clear();
        self.outcome = None;
        self.n_others = others.len();
        for (i, p) in others.iter().enumerate() {
            let memory = DriverMemory::new(p.driver, &scenario, &mut self.rng);
            let mut vehicle = Vehicle::on_route(
                i as u32 + 1,
                p.route,
                Lane::Right,
                p.state,
                p.driver,
                memory,
            );
            let body = vehicle.body(&scenario.vehicle);
            let (_, d) = Road::to_road(p.route, body.cx, body.cy);
            vehicle.lane = self.road.lane_of(d).unwrap_or(Lane::Right);
            self.others[i] = vehicle;
            if let Some((_, fraction)) = slow.filter(|(k, _)| *k == i) {
                self.others[i].memory.speed_fraction = fraction;
            }
        }
        self.next_id = others.len() as u32 + 1;
        self.stats = InteractionStats::default();
        self.rules.reset();
        self.percept = Percept::new(&scenario, self.seed);
        self.refresh(&scenario);
        let set = self.rules.step(self.aps);
        self.outcome = self.decide_outcome(set.fired, set.terminate);
        self.update_stats();
        self.obs = observation::observe(self);
        self.perceive(true);
    }

    /// Reorders the stop queue of a freshly placed world (before its first
    /// step): `ids` must list exactly the queued vehicles (ego = 0), in the wanted
    /// priority order. Use it to start, e.g., with others queued ahead of a stopped ego
    /// (placement alone orders vehicles stopped at the start by id). The APs, the
    /// traffic rules' state 0 and the observation are recomputed.
    pub fn set_queue_order(&mut self, ids: &[u32]) -> Result<(), PlacementError> {
        let queued: Vec<u32> = self.queue.ids().collect();
        let mut sorted = ids.to_vec();
        sorted.sort_unstable();
        let mut expected = queued.clone();
        expected.sort_unstable();
        if self.step != 0 || sorted != expected {
            return Err(PlacementError::QueueOrder {
                given: ids.to_vec(),
                queued,
            });
        }
        self.queue.set_order(ids);
        let (bits, latches) = aps::evaluate(self);
        self.aps = bits;
        self.latches = latches;
        self.rules.reset();
        let set = self.rules.step(self.aps);
        self.outcome = self.decide_outcome(set.fired, set.terminate);
        self.obs = observation::observe(self);
        // at a hand-placed start the ego knows the order of those it perceives
        let perceived = self.percept.tracks;
        let seen: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&id| id == EGO_ID || perceived.as_slice().iter().any(|t| t.id == id))
            .collect();
        self.percept.queue.set_order(&seen);
        self.perceive(false);
        Ok(())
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

    /// The cost of a step on which the traffic rules `fired` (bit i: rule i
    /// became FALSE) and, if `collided`, the ego collided: the sum of those rules'
    /// `cost` and `costs.collision`.
    pub fn cost_of(&self, fired: u64, collided: bool) -> f64 {
        let sc = &*self.scenario;
        let mut cost = if collided { sc.costs.collision } else { 0.0 };
        let mut bits = fired;
        // the rules' set is built from `rules.properties` in order: bit i is rule i
        while bits != 0 {
            cost += sc.rules.properties[bits.trailing_zeros() as usize].cost;
            bits &= bits - 1;
        }
        cost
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

    /// The outcome of the current state, by precedence.
    fn decide_outcome(&self, fired: u64, terminate: bool) -> Option<Outcome> {
        let sc = &*self.scenario;
        if let Some(v) = self.others[..self.n_others]
            .iter()
            .zip(&self.facts)
            .find(|(_, f)| f.body.overlaps(&self.ego_body))
            .map(|(v, _)| v)
        {
            let place = if v.route != Route::Horizontal {
                CollisionPlace::Crossing
            } else if self
                .ego_body
                .corners()
                .iter()
                .all(|c| c.0 > self.road.exit())
            {
                CollisionPlace::AfterIntersection
            } else if v.state.x > self.ego.x {
                CollisionPlace::Leader
            } else {
                CollisionPlace::Behind
            };
            return Some(self.outcome_of(Cause::Collision {
                vehicle: v.id,
                place,
            }));
        }
        if terminate {
            let i = (0..self.rules.len())
                .find(|&i| fired >> i & 1 == 1 && self.rules.spec(i).terminates)
                .unwrap_or(0);
            return Some(self.outcome_of(Cause::Rule { rule: i }));
        }
        if !self.aps.get(Ap::OnRoute.bit()) && sc.terminate_on.violation_terminates() {
            return Some(self.outcome_of(Cause::LeftRoad));
        }
        if self.aps.get(Ap::GoalReached.bit()) {
            return Some(self.outcome_of(Cause::Goal));
        }
        if self.step >= sc.max_steps {
            return Some(self.outcome_of(Cause::StepLimit));
        }
        None
    }

    /// `cause` with this world's words for it.
    fn outcome_of(&self, cause: Cause) -> Outcome {
        Outcome {
            cause,
            reason: self.describe(cause),
        }
    }

    /// A cause in words: the vehicle hit, the rule violated with its formula, or
    /// the step limit (an [`Outcome`]'s `reason`).
    pub fn describe(&self, cause: Cause) -> String {
        match cause {
            Cause::Collision { vehicle, .. } => {
                format!("the ego collided with vehicle {vehicle}")
            }
            Cause::Rule { rule } => format!(
                "traffic rule `{}` violated: {}",
                self.rules.name(rule),
                self.rules.spec(rule).formula
            ),
            Cause::LeftRoad => "the ego left the road".to_string(),
            Cause::Goal => "the ego reached the end of the road".to_string(),
            Cause::StepLimit => {
                format!("no other outcome within {} steps", self.scenario.max_steps)
            }
        }
    }

    /// The registry of every world's AP names, in bit order (an AP has the same
    /// bit in every world; [`World::registry`] is this world's).
    pub fn ap_registry() -> &'static wisemove_verifier::ApRegistry {
        aps::ap_registry()
    }

    /// The registry of this world's APs ([`aps::ap_registry_for`]).
    pub fn registry(&self) -> &'static wisemove_verifier::ApRegistry {
        aps::ap_registry_for(self.scenario.world)
    }

    /// Which world this is.
    pub fn kind(&self) -> WorldKind {
        self.scenario.world
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The road layout (geometry queries: lanes, stop regions, intersection).
    pub fn road(&self) -> &Road {
        &self.road
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Steps taken since reset.
    pub fn step_count(&self) -> u32 {
        self.step
    }

    /// The ego's state.
    pub fn ego(&self) -> &VehicleState {
        &self.ego
    }

    /// The ego's body.
    pub fn ego_body(&self) -> &Obb {
        &self.ego_body
    }

    /// The other vehicles as the ego perceives them (the perceived object list, in
    /// id order; see `perception`): what everything that decides reads. Their driver
    /// kind is not perceived (the default stands in) and their memory holds only
    /// the observed stop state. Under perfect perception, the world's own vehicles.
    pub fn others(&self) -> &[Vehicle] {
        if self.percept.active {
            &self.percept.others[..self.percept.n]
        } else {
            &self.others[..self.n_others]
        }
    }

    /// Geometric facts of the perceived vehicles, in the order of [`World::others`].
    pub fn other_facts(&self) -> &[VehicleFacts] {
        if self.percept.active {
            &self.percept.facts[..self.percept.n]
        } else {
            &self.facts[..self.n_others]
        }
    }

    /// The nearest perceived vehicle ahead of the ego in its lane on the horizontal
    /// road (no horizon): its index in [`World::others`] and the gap and speed.
    pub fn ego_leader(&self) -> Option<(usize, Leader)> {
        if self.percept.active {
            self.percept.leader
        } else {
            self.leader
        }
    }

    /// The stop queue as the ego knows it (built from what it perceived; in
    /// `two_way_stop`, the minor road's).
    pub fn queue(&self) -> &StopQueue {
        if self.percept.active {
            &self.percept.queue
        } else {
            &self.queue
        }
    }

    /// The other vehicles present in truth, in id order (for the verifier's side,
    /// traces and rendering; nothing that decides reads them).
    pub fn true_others(&self) -> &[Vehicle] {
        &self.others[..self.n_others]
    }

    /// Geometric facts of the true other vehicles, in the order of
    /// [`World::true_others`].
    pub fn true_other_facts(&self) -> &[VehicleFacts] {
        &self.facts[..self.n_others]
    }

    /// The true stop queue (what the priority rule judges).
    pub fn true_queue(&self) -> &StopQueue {
        &self.queue
    }

    /// The APs of the true state (what the traffic rules judge).
    pub fn true_aps(&self) -> Valuation {
        self.aps
    }

    /// Whether perception is perfect (the perceived side is then the truth).
    pub fn perceives_perfectly(&self) -> bool {
        !self.percept.active
    }

    /// The ego's tracks (empty under perfect perception, where every vehicle is
    /// seen exactly and nothing is tracked).
    pub fn tracks(&self) -> &[Track] {
        self.percept.tracks.as_slice()
    }

    /// Whether the sensor detected true other vehicle `i` (an index in
    /// [`World::true_others`]) on the last step (always under perfect perception).
    pub fn detected(&self, i: usize) -> bool {
        !self.percept.active || self.percept.detected >> i & 1 == 1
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

    /// The ego's lane (of its body's centre), `None` off the road's width.
    pub fn ego_lane(&self) -> Option<Lane> {
        self.road.lane_of(self.ego_body.cy)
    }

    /// Distance from the ego's front bumper to the start of its stop region along x, m
    /// (negative once past it).
    pub fn distance_to_stop_region(&self) -> f64 {
        self.road.stop_region_start() - self.ego_body.front().0
    }

    /// Distance from the ego's front bumper to the intersection's entry line, m.
    pub fn distance_to_intersection(&self) -> f64 {
        self.road.entry() - self.ego_body.front().0
    }

    /// The ego's extent in `route`'s frame (for the other drivers that may follow it).
    pub(crate) fn ego_extent(&self, route: Route) -> &Extent {
        &self.extents[route as usize]
    }

    /// The latched APs of the state before the last evaluation.
    pub(crate) fn latches(&self) -> &Latches {
        &self.latches
    }

    /// The target lane of the `target_lane` and `lane_change_done` APs.
    pub fn target_lane(&self) -> Lane {
        self.target_lane
    }

    /// Sets the target lane and re-evaluates the APs and the observation of the
    /// current state (the traffic rules are not stepped again).
    pub fn set_target_lane(&mut self, lane: Lane) {
        self.target_lane = lane;
        let (bits, latches) = aps::evaluate(self);
        self.aps = bits;
        self.latches = latches;
        self.obs = observation::observe(self);
        self.perceive(false);
    }

    /// The APs of the current state as the ego perceives it: the decision APs that
    /// options, masks and planners read ([`World::true_aps`] is the truth's).
    pub fn aps(&self) -> Valuation {
        if self.percept.active {
            self.percept.aps
        } else {
            self.aps
        }
    }

    /// Whether `ap` holds in the current state as the ego perceives it.
    pub fn ap(&self, ap: Ap) -> bool {
        self.aps().get(ap.bit())
    }

    /// The traffic rules with their current verdicts.
    pub fn rules(&self) -> &PropertySet {
        &self.rules
    }

    /// `(rule name, verdict)` of every traffic rule after the current state.
    pub fn verdicts(&self) -> impl Iterator<Item = (&str, Verdict)> + '_ {
        (0..self.rules.len()).map(|i| (self.rules.name(i), self.rules.verdict(i)))
    }

    /// The observation of the current state, built from what the ego perceives.
    pub fn observation(&self) -> &Observation {
        if self.percept.active {
            &self.percept.obs
        } else {
            &self.obs
        }
    }

    /// What happened around the ego so far in this episode.
    pub fn interaction_stats(&self) -> &InteractionStats {
        &self.stats
    }

    /// The ego's last applied (clipped) input (zero after reset).
    pub fn last_action(&self) -> Action {
        self.last_action
    }

    /// The outcome, once the episode is over.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Whether the episode is over.
    pub fn is_over(&self) -> bool {
        self.outcome.is_some()
    }

    /// Ids of two other vehicles whose bodies overlap, if any (a check for tests and
    /// diagnostics: rule-following drivers never collide with each other).
    pub fn others_overlap(&self) -> Option<(u32, u32)> {
        let n = self.n_others;
        for a in 0..n {
            for b in a + 1..n {
                if self.facts[a].body.overlaps(&self.facts[b].body) {
                    return Some((self.others[a].id, self.others[b].id));
                }
            }
        }
        None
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

fn check_state(who: &str, s: &VehicleState) -> Result<(), PlacementError> {
    for (field, value) in [
        ("x", s.x),
        ("y", s.y),
        ("theta", s.theta),
        ("v", s.v),
        ("psi", s.psi),
    ] {
        if !value.is_finite() || (field == "v" && value < 0.0) {
            return Err(PlacementError::BadState {
                who: who.to_string(),
                field,
                value,
            });
        }
    }
    Ok(())
}
