//! What the ego knows, and the world a planner predicts with.
//!
//! The world is the truth: every other driver's kind, desired speed, stop duration,
//! reaction delay and impatience, the scenario's traffic parameters (arrival rates,
//! the chance of a priority jump) and the generator's future draws. A car's planner
//! knows none of that. What it knows is [`Observed`]:
//!
//! - the ego's own state and history: its state, its last applied input, its target
//!   lane, its latched APs (entered and stopped in the stop region, entered the
//!   intersection), the step count and the traffic rules' monitor state (the verdicts
//!   so far are the ego's own record);
//! - the object list of the other vehicles ([`ObservedVehicle`]): id (a track id),
//!   position, speed, acceleration (its speed's change over the last step), heading,
//!   road and lane, and the stop state an observer at the
//!   intersection sees: whether a vehicle has come to a stop at its line, for how
//!   many steps it has stood there, whether it has driven off after its stop; and
//!   the stop queue's order (who stopped first).
//!
//! [`World::observed`] reads these off the perceived object list (`perception`):
//! under perfect perception, the world exactly; it is the one place where the
//! object list is handed to a planner.
//!
//! A planner predicts with a model ([`PredictionModel`]):
//! - `oracle`: a copy of the true world re-seeded (its generator, and the hidden
//!   intentions of the drivers that have not driven off; [`World::reseed`]): it
//!   knows every driver's kind and traits and the true scenario;
//! - `believed`: [`believed_world`] rebuilds a world from the [`Observed`] alone,
//!   with everything hidden drawn from a *believed scenario*
//!   ([`prediction_scenario`]): every vehicle gets the believed traffic's driver
//!   kind and a fresh [`DriverMemory`] (desired speed, stop duration, reaction delay,
//!   impatience), of which only the observed stop state is kept, and a vehicle seen
//!   cruising (moving at a steady speed) is believed to want the speed it drives;
//!   arrivals follow the believed traffic's rates; what the ego cannot see (a
//!   stretch of an approach lane behind an occluder or beyond range) may hold a
//!   vehicle, drawn from the believed traffic's density, so a planner is cautious
//!   about what it cannot see;
//! - `believed_seen_only`: the same rebuilt world trusting the picture: nothing
//!   is assumed where the ego cannot see (the same as `believed` under perfect
//!   perception);
//! - `constant_velocity`: the same rebuilt world, with every vehicle (and every
//!   arrival) a [`DriverKind::ConstantVelocity`] driver that keeps its lane and its
//!   observed speed, braking only for what is ahead of it: it does not know that
//!   drivers stop at their lines.
//!
//! What the ego knows of the scenario is its own side: the road, its vehicle, `dt`,
//! the step limit, the APs' constants, the traffic rules, the rewards and its own
//! driver parameters; what it believes is the other road users' side: the
//! `traffic` block, the `drivers` block but for `drivers.ego`, and, in the `gap`
//! block, `impatient_time_margin` and `major_arrival_rate` ([`prediction_scenario`]).

use std::sync::Arc;

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use wisemove_verifier::{PropertySet, Valuation};

use crate::aps::Latches;
use crate::drivers::{DriverMemory, Leader};
use crate::dynamics::{Action, VehicleState};
use crate::geometry::{Lane, Road, Route};
use crate::observation;
use crate::perception::{Percept, Tracks, UnseenStretch};
use crate::priority::StopQueue;
use crate::scenario::{DriverKind, Scenario, MAX_OTHERS};
use crate::stats::InteractionStats;
use crate::world::{Extent, Vehicle, VehicleFacts, World};

/// How a planner (MCTS, the shield) predicts the world it simulates; see the
/// module docs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictionModel {
    /// A re-seeded copy of the true world: the reference paper's setting, which
    /// knows every hidden driver trait and the true scenario.
    Oracle,
    /// A world rebuilt from what the ego observes, the hidden rest drawn from the
    /// believed scenario, and what the ego cannot see filled from the believed
    /// traffic (vehicles that may hide behind an occluder or beyond range).
    #[default]
    Believed,
    /// As `believed`, but trusting the picture: nothing is assumed where the ego
    /// cannot see (the same as `believed` under perfect perception).
    BelievedSeenOnly,
    /// A world rebuilt from what the ego observes in which every other vehicle
    /// keeps its lane and speed, braking only for what is ahead of it.
    ConstantVelocity,
}

impl PredictionModel {
    /// Every model, in this order.
    pub const ALL: [PredictionModel; 4] = [
        PredictionModel::Oracle,
        PredictionModel::Believed,
        PredictionModel::BelievedSeenOnly,
        PredictionModel::ConstantVelocity,
    ];

    /// Its name in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            PredictionModel::Oracle => "oracle",
            PredictionModel::Believed => "believed",
            PredictionModel::BelievedSeenOnly => "believed_seen_only",
            PredictionModel::ConstantVelocity => "constant_velocity",
        }
    }

    /// The model named `name`; the error lists the names.
    pub fn from_name(name: &str) -> Result<PredictionModel, String> {
        PredictionModel::ALL
            .into_iter()
            .find(|m| m.as_str() == name)
            .ok_or_else(|| {
                format!(
                    "unknown prediction model `{name}`; expected one of: {}",
                    PredictionModel::ALL.map(|m| m.as_str()).join(", ")
                )
            })
    }

    /// Whether it rebuilds the world from the observed objects (and so takes a
    /// believed scenario).
    pub fn rebuilds(self) -> bool {
        !matches!(self, PredictionModel::Oracle)
    }

    /// Whether its rebuilt world fills what the ego cannot see
    /// ([`believed_world`]'s `unseen`).
    pub fn fills_unseen(self) -> bool {
        matches!(
            self,
            PredictionModel::Believed | PredictionModel::ConstantVelocity
        )
    }
}

impl std::fmt::Display for PredictionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One other vehicle as the ego observes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservedVehicle {
    /// Its track id (stable while it is observed).
    pub id: u32,
    /// Its position, heading and speed (others never steer).
    pub state: VehicleState,
    /// The road it drives on.
    pub route: Route,
    /// Its lane.
    pub lane: Lane,
    /// It has come to a stop in its stop region.
    pub has_stopped: bool,
    /// Steps it has stood stopped in its stop region.
    pub stopped_steps: u32,
    /// It has driven off towards the intersection after its stop (or drives on a
    /// road without a stop, or is past its line).
    pub started: bool,
    /// Its acceleration over the last step (its speed's change), m/s².
    pub acceleration: f64,
}

impl Default for ObservedVehicle {
    fn default() -> Self {
        let v = Vehicle::default();
        ObservedVehicle {
            id: v.id,
            state: v.state,
            route: v.route,
            lane: v.lane,
            has_stopped: false,
            stopped_steps: 0,
            started: false,
            acceleration: v.acceleration,
        }
    }
}

/// Everything the ego knows at one step (see the module docs); what
/// [`believed_world`] rebuilds a world from.
#[derive(Clone)]
pub struct Observed {
    /// The step count.
    pub step: u32,
    /// The ego's state.
    pub ego: VehicleState,
    /// The ego's last applied input.
    pub last_action: Action,
    /// The lane the ego is to keep or change to.
    pub target_lane: Lane,
    /// The ego's latched APs.
    pub(crate) latches: Latches,
    /// The traffic rules' monitors, after this step.
    pub(crate) rules: PropertySet,
    /// The stop queue as the ego knows it, in priority order.
    pub(crate) queue: StopQueue,
    /// The ego's tracks (empty under perfect perception).
    pub(crate) tracks: Tracks,
    others: [ObservedVehicle; MAX_OTHERS],
    count: usize,
}

impl std::fmt::Debug for Observed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Observed")
            .field("step", &self.step)
            .field("ego", &self.ego)
            .field("target_lane", &self.target_lane)
            .field("others", &self.others())
            .field("queue", &self.queue.ids().collect::<Vec<_>>())
            .finish_non_exhaustive()
    }
}

impl Observed {
    /// The other vehicles observed, in the world's order.
    pub fn others(&self) -> &[ObservedVehicle] {
        &self.others[..self.count]
    }

    /// The observed vehicles, mutably (for tests that build twin states).
    pub fn others_mut(&mut self) -> &mut [ObservedVehicle] {
        &mut self.others[..self.count]
    }

    /// The stop queue's ids in priority order (the ego is 0).
    pub fn queue_ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.queue.ids()
    }
}

impl World {
    /// What the ego knows of this state (see the module docs): its own state and
    /// history, and the perceived object list of the other vehicles with the stop
    /// queue as the ego knows it (see `perception`).
    pub fn observed(&self) -> Observed {
        let mut others = [ObservedVehicle::default(); MAX_OTHERS];
        for (o, v) in others.iter_mut().zip(self.others()) {
            *o = ObservedVehicle {
                id: v.id,
                state: v.state,
                route: v.route,
                lane: v.lane,
                has_stopped: v.memory.has_stopped,
                stopped_steps: v.memory.stopped_steps,
                started: v.memory.started(),
                acceleration: v.acceleration,
            };
        }
        Observed {
            step: self.step,
            ego: self.ego,
            last_action: self.last_action,
            target_lane: self.target_lane,
            latches: self.latches,
            rules: self.rules.clone(),
            queue: *self.queue(),
            tracks: self.percept.tracks,
            others,
            count: self.others().len(),
        }
    }

    /// The scenario, shared (planners key their believed scenario on it).
    pub fn shared_scenario(&self) -> &Arc<Scenario> {
        &self.scenario
    }
}

/// The scenario a rebuilt world runs: the ego's side of `known` (the true
/// scenario), the other road users' side of `belief` (see the module docs); under
/// [`PredictionModel::ConstantVelocity`] every vehicle, arrivals included, is a
/// constant-velocity driver. Both must be of the same world.
pub fn prediction_scenario(
    known: &Scenario,
    belief: &Scenario,
    model: PredictionModel,
) -> Scenario {
    let mut s = known.clone();
    s.traffic = belief.traffic.clone();
    let ego = s.drivers.ego.clone();
    s.drivers = belief.drivers.clone();
    s.drivers.ego = ego;
    if let (Some(g), Some(b)) = (s.gap.as_mut(), belief.gap.as_ref()) {
        g.impatient_time_margin = b.impatient_time_margin;
        g.major_arrival_rate = b.major_arrival_rate;
    }
    if model == PredictionModel::ConstantVelocity {
        s.traffic.driver = DriverKind::ConstantVelocity;
    }
    s
}

/// Whether `o` is believed to cruise at the speed it wants: it moves and its
/// speed changes by no more than three standard deviations of the believed
/// drivers' acceleration noise (what a driver holding its desired speed shows).
/// A slow vehicle ahead is then predicted to stay slow rather than to speed up to
/// a drawn desired speed. A vehicle on the step it appeared (placed, or just
/// arrived) has no speed change yet and counts as cruising: it is believed to keep
/// the speed it is first seen at.
fn cruising(o: &ObservedVehicle, sc: &Scenario) -> bool {
    let noise = sc.drivers.uncertainty.acceleration_noise;
    o.state.v > sc.aps.stopped_speed && o.acceleration.abs() <= 3.0 * noise + 1e-9
}

/// The world a planner simulates under a rebuilding model: built from `observed`
/// (consumed: its rule monitors become the world's) and `scenario` alone (a
/// [`prediction_scenario`]), with every hidden trait drawn from a generator seeded
/// with `seed`. Every other vehicle gets the scenario's traffic driver kind and a
/// fresh memory of it, of which the observed stop state is kept (stopped at the
/// line, for how long, driven off); a vehicle seen cruising (moving, its speed
/// steady within three standard deviations of the believed drivers' acceleration
/// noise) and every constant-velocity driver want their observed speed, the others
/// a drawn one. The ego's state, history, tracks and rule monitors are the
/// observed ones.
///
/// What the ego cannot see is filled from `unseen` (the stretches of approach
/// lanes out of its sight, [`crate::perception::unseen_stretches`]; empty: the
/// picture is trusted as it is): each stretch holds a vehicle of the believed
/// traffic with probability `1 − exp(−ρ·L)` (L its length, ρ the block's
/// `unseen_density` or the believed traffic's [`prior_density`]), placed at the
/// stretch's end nearest the intersection (the nearest it could hide), at its drawn
/// desired speed capped, as for an arrival, to what lets it stop at its line and
/// behind the vehicle ahead of it. A stretch with a vehicle already in it is left
/// as it is.
pub fn believed_world(
    observed: Observed,
    scenario: &Arc<Scenario>,
    seed: u64,
    unseen: &[UnseenStretch],
) -> World {
    let sc = Arc::clone(scenario);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let driver = sc.traffic.driver;
    let road = Road::new(&sc);
    let mut others = [Vehicle::default(); MAX_OTHERS];
    let mut next_id = 1;
    for (slot, o) in others.iter_mut().zip(observed.others()) {
        let mut memory = DriverMemory::new(driver, &sc, &mut rng);
        memory.has_stopped = o.has_stopped;
        memory.stopped_steps = o.stopped_steps;
        if o.started {
            memory.go = true;
            memory.delay_steps = 0;
        }
        if driver == DriverKind::ConstantVelocity || cruising(o, &sc) {
            memory.speed_fraction = o.state.v / sc.vehicle.speed_limit;
        }
        *slot = Vehicle::on_route(o.id, o.route, o.lane, o.state, driver, memory);
        slot.acceleration = o.acceleration;
        next_id = next_id.max(o.id + 1);
    }
    for t in observed.tracks.as_slice() {
        next_id = next_id.max(t.id + 1);
    }
    let mut count = observed.count;
    if !unseen.is_empty() {
        let density = sc
            .perception
            .unseen_density
            .unwrap_or_else(|| prior_density(&sc));
        let params = crate::drivers::follower_params(driver, &sc);
        let length = sc.vehicle.length;
        for stretch in unseen {
            if count >= MAX_OTHERS {
                break;
            }
            let span = stretch.front_s - stretch.start_s;
            let chance = 1.0 - (-density * span).exp();
            if chance <= 0.0 || !rng.random_bool(chance.min(1.0)) {
                continue;
            }
            let memory = DriverMemory::new(driver, &sc, &mut rng);
            // the vehicles of its lane, by road coordinate of their rear and front
            let mut leader: Option<Leader> = None;
            let mut occupied = false;
            for v in &others[..count] {
                if v.route != stretch.route || v.lane != stretch.lane {
                    continue;
                }
                let (s, _) = Road::to_road(v.route, v.state.x, v.state.y);
                let centre = s + sc.vehicle.wheelbase / 2.0;
                let (rear, front) = (centre - length / 2.0, centre + length / 2.0);
                if front > stretch.start_s - sc.traffic.min_start_gap
                    && rear < stretch.front_s + sc.traffic.min_start_gap
                {
                    occupied = true;
                }
                let gap = rear - stretch.front_s;
                if gap >= 0.0 && leader.is_none_or(|l| gap < l.gap) {
                    leader = Some(Leader {
                        gap,
                        speed: v.state.v,
                    });
                }
            }
            if occupied {
                continue;
            }
            let mut speed = memory.speed_fraction * sc.vehicle.speed_limit;
            if let Some(l) = leader {
                speed = speed.min(crate::drivers::safe_speed_behind(l, params, &sc.vehicle));
            }
            if stretch.route == Route::Horizontal || sc.world.crossing_road_stops() {
                let room = road.entry() - params.stop_margin - stretch.front_s;
                speed = speed.min(crate::drivers::safe_start_speed(
                    room,
                    params.planned_braking,
                    0.0,
                ));
            }
            let state = crate::sampling::state_in_lane(
                &sc,
                stretch.route,
                stretch.lane,
                stretch.front_s,
                speed.max(0.0),
            );
            others[count] =
                Vehicle::on_route(next_id, stretch.route, stretch.lane, state, driver, memory);
            next_id += 1;
            count += 1;
        }
    }
    let mut percept = Percept::new(&sc, seed);
    percept.tracks = observed.tracks;
    percept.queue = observed.queue;
    let mut world = World {
        road,
        rng,
        seed,
        step: observed.step,
        ego: observed.ego,
        ego_body: crate::collision::Obb::of_vehicle(&observed.ego, &sc.vehicle),
        extents: [Extent::default(); 2],
        target_lane: observed.target_lane,
        last_action: observed.last_action,
        latches: observed.latches,
        others,
        n_others: count,
        next_id,
        stats: InteractionStats::default(),
        facts: [VehicleFacts::default(); MAX_OTHERS],
        queue: observed.queue,
        leader: None,
        aps: Valuation(0),
        rules: observed.rules,
        obs: observation::Observation::default(),
        outcome: None,
        percept,
        scenario: sc,
    };
    let sc = Arc::clone(&world.scenario);
    // the facts, the ego's leader and the APs of this state; the queue is already
    // this step's, so its update changes nothing; the rules are not stepped again
    world.refresh(&sc);
    world.obs = observation::observe(&world);
    // the ego's perceived side of this state: its tracks as they are
    world.perceive(false);
    world
}

/// The believed traffic's density of vehicles per metre of lane: its mean number
/// of other vehicles at an episode's start (`traffic.min_others` and
/// `traffic.max_others` averaged) over the length of the four lanes.
pub fn prior_density(sc: &Scenario) -> f64 {
    let t = &sc.traffic;
    let mean = (t.min_others + t.max_others.min(MAX_OTHERS)) as f64 / 2.0;
    mean / (4.0 * 2.0 * sc.road.half_length)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{state_in_lane, Placement};

    /// Runs a random episode of the programmed ego for `steps` steps (or until it
    /// ends) from `seed`.
    fn midway(scenario: Scenario, seed: u64, steps: u32) -> World {
        let mut world = World::new(scenario).unwrap();
        world.reset(seed);
        for _ in 0..steps {
            if world.is_over() {
                break;
            }
            let a = crate::drivers::programmed_ego_action(&world);
            world.step(a).unwrap();
        }
        world
    }

    /// The positions and speeds of every vehicle, the ego first.
    fn kinematics(w: &World) -> Vec<(u32, f64, f64, f64)> {
        let e = w.ego();
        std::iter::once((0, e.x, e.y, e.v))
            .chain(
                w.others()
                    .iter()
                    .map(|o| (o.id, o.state.x, o.state.y, o.state.v)),
            )
            .collect()
    }

    #[test]
    fn a_believed_world_shows_the_ego_what_the_true_one_does() {
        let mut checked = 0;
        for seed in 0..40 {
            let world = midway(Scenario::default(), seed, 5 * (seed as u32 % 30));
            if world.is_over() {
                continue;
            }
            let sc = Arc::new(prediction_scenario(
                world.scenario(),
                &Scenario::default(),
                PredictionModel::Believed,
            ));
            let believed = believed_world(world.observed(), &sc, seed ^ 0xABCD, &[]);
            assert_eq!(believed.observation(), world.observation(), "seed {seed}");
            assert_eq!(believed.aps(), world.aps(), "seed {seed}");
            assert_eq!(kinematics(&believed), kinematics(&world));
            assert_eq!(
                believed.queue().ids().collect::<Vec<_>>(),
                world.queue().ids().collect::<Vec<_>>()
            );
            assert_eq!(believed.step_count(), world.step_count());
            assert!(believed.outcome().is_none());
            checked += 1;
        }
        assert!(checked > 20, "{checked}");
    }

    /// Two worlds that share what the ego observes and differ in every hidden
    /// trait and in the traffic's scenario.
    fn twins() -> (World, World) {
        let mut a_sc = Scenario::default();
        a_sc.drivers.uncertainty.priority_jump_probability = 0.0;
        let mut b_sc = Scenario::default();
        b_sc.traffic.driver = DriverKind::Passive;
        b_sc.traffic.arrival_rate = 0.5;
        b_sc.drivers.uncertainty.priority_jump_probability = 1.0;
        b_sc.drivers.uncertainty.reaction_delay_min = 0.1;
        b_sc.drivers.uncertainty.reaction_delay_max = 0.2;
        let ego = state_in_lane(&a_sc, Route::Horizontal, Lane::Right, -12.0, 4.0);
        let place = |sc: &Scenario, driver| {
            vec![
                Placement {
                    state: state_in_lane(sc, Route::Vertical, Lane::Right, -6.0, 0.0),
                    route: Route::Vertical,
                    driver,
                },
                Placement {
                    state: state_in_lane(sc, Route::Horizontal, Lane::Left, -25.0, 6.0),
                    route: Route::Horizontal,
                    driver,
                },
            ]
        };
        let a =
            World::with_state(a_sc.clone(), ego, &place(&a_sc, DriverKind::Aggressive), 1).unwrap();
        let b =
            World::with_state(b_sc.clone(), ego, &place(&b_sc, DriverKind::Passive), 2).unwrap();
        (a, b)
    }

    #[test]
    fn twins_observed_alike_are_believed_alike_and_truly_differ() {
        let (a, b) = twins();
        assert_eq!(a.observation(), b.observation());
        let belief = Scenario::default();
        for model in [PredictionModel::Believed, PredictionModel::ConstantVelocity] {
            let mut copies = [a.clone(), b.clone()].map(|w| {
                let sc = Arc::new(prediction_scenario(w.scenario(), &belief, model));
                believed_world(w.observed(), &sc, 7, &[])
            });
            for _ in 0..80 {
                for c in &mut copies {
                    if !c.is_over() {
                        let act = crate::drivers::programmed_ego_action(c);
                        c.step(act).unwrap();
                    }
                }
                assert_eq!(kinematics(&copies[0]), kinematics(&copies[1]), "{model}");
            }
        }
        // the truths themselves part ways: their hidden traits and scenarios differ
        let (mut a, mut b) = (a, b);
        let mut parted = false;
        for _ in 0..80 {
            for w in [&mut a, &mut b] {
                if !w.is_over() {
                    let act = crate::drivers::programmed_ego_action(w);
                    w.step(act).unwrap();
                }
            }
            parted |= kinematics(&a) != kinematics(&b);
        }
        assert!(parted);
    }

    #[test]
    fn constant_velocity_drivers_run_the_stop_that_believed_ones_make() {
        let (a, _) = twins();
        let belief = Scenario::default();
        let front = |model| {
            let sc = Arc::new(prediction_scenario(a.scenario(), &belief, model));
            let mut w = believed_world(a.observed(), &sc, 3, &[]);
            // the vehicle in the left lane approaching at 6 m/s, 25 m before the line
            for _ in 0..60 {
                w.step(Action {
                    acc: -2.0,
                    psi_dot: 0.0,
                })
                .unwrap();
            }
            w.others().iter().find(|o| o.id == 2).map(|o| o.state.x)
        };
        let entry = Road::new(&a.scenario().clone()).entry();
        let believed = front(PredictionModel::Believed).unwrap();
        assert!(believed < entry, "{believed} {entry}");
        // the constant-velocity one drove on through (or off the road)
        assert!(front(PredictionModel::ConstantVelocity).is_none_or(|x| x > entry));
    }

    #[test]
    fn a_vehicle_seen_cruising_is_believed_to_keep_its_speed() {
        let sc = Scenario::default();
        let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, -40.0, 0.0);
        let slow = Placement {
            state: state_in_lane(&sc, Route::Horizontal, Lane::Left, -30.0, 2.0),
            route: Route::Horizontal,
            driver: DriverKind::Aggressive,
        };
        let world = World::with_state(sc.clone(), ego, &[slow], 4).unwrap();
        let belief = Arc::new(prediction_scenario(&sc, &sc, PredictionModel::Believed));
        let speed_after = |acceleration: f64| {
            let mut observed = world.observed();
            observed.others_mut()[0].acceleration = acceleration;
            let mut w = believed_world(observed, &belief, 9, &[]);
            for _ in 0..20 {
                w.step(Action {
                    acc: 0.0,
                    psi_dot: 0.0,
                })
                .unwrap();
            }
            w.others()[0].state.v
        };
        // steady: it wants the 2 m/s it drives; speeding up: a drawn desired speed
        assert!((speed_after(0.0) - 2.0).abs() < 0.5, "{}", speed_after(0.0));
        assert!(speed_after(1.5) > 4.0, "{}", speed_after(1.5));
    }

    #[test]
    fn the_prediction_scenario_keeps_the_ego_side_and_takes_the_traffic_side() {
        let mut known = Scenario::default();
        known.vehicle.speed_limit = 9.0;
        known.drivers.ego.lateral_gain = 0.3;
        known.traffic.arrival_rate = 0.4;
        known.drivers.uncertainty.priority_jump_probability = 0.7;
        let belief = Scenario::default();
        let s = prediction_scenario(&known, &belief, PredictionModel::Believed);
        assert_eq!(s.vehicle.speed_limit, 9.0);
        assert_eq!(s.drivers.ego.lateral_gain, 0.3);
        assert_eq!(s.traffic.arrival_rate, belief.traffic.arrival_rate);
        assert_eq!(s.drivers.uncertainty, belief.drivers.uncertainty);
        let cv = prediction_scenario(&known, &belief, PredictionModel::ConstantVelocity);
        assert_eq!(cv.traffic.driver, DriverKind::ConstantVelocity);
        assert_eq!(
            PredictionModel::from_name("constant_velocity"),
            Ok(PredictionModel::ConstantVelocity)
        );
        assert!(PredictionModel::from_name("clone")
            .unwrap_err()
            .contains("oracle, believed, believed_seen_only, constant_velocity"));
    }
}
