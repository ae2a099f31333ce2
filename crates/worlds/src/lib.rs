//! # wisemove-worlds
//!
//! The worlds (docs/architecture.md, docs/benchmark.md) behind one [`World`]:
//! `simple_intersection` (the all-way stop) and `two_way_stop` (a stop-controlled
//! road crossing a major road; [`kind`] says what each owns). Road geometry, vehicle
//! dynamics, other drivers, priority and gap acceptance, scenario sampling,
//! collisions, atomic propositions, traffic rules, observations, episode traces and
//! rendering.
//!
//! Where to find what:
//! - [`kind`]: the worlds ([`WorldKind`]), each one [`WorldDefinition`] of what it owns;
//! - [`scenario`]: every constant, with unit and default ([`Scenario`]);
//! - [`gap`]: gap acceptance at the `two_way_stop` world's major road;
//! - [`geometry`]: the roads, lanes, stop regions and the intersection ([`Road`]);
//! - [`dynamics`]: the kinematic bicycle with RK4, input clipping and NaN rejection;
//! - [`collision`]: vehicle bodies as oriented boxes, separating axis test;
//! - [`drivers`]: the aggressive/passive/random drivers with their uncertainty, and
//!   the programmed egos;
//! - [`priority`]: the all-way stop's first-come-first-served queue;
//! - [`aps`]: the atomic propositions, each with its exact geometry;
//! - [`belief`]: what the ego knows ([`belief::Observed`]) and the world a planner
//!   predicts with ([`belief::PredictionModel`], [`belief::believed_world`]);
//! - [`rules`]: the traffic rules as LTL properties for the verifier;
//! - [`observation`]: the feature vector and its names;
//! - [`perception`]: what the ego perceives (range, occluders, noise, misses,
//!   tracks) between the truth and every decision;
//! - [`sampling`]: random episode starts and hand-placed states;
//! - [`world`]: the Gym-like [`World`] (`reset`, `step`, outcomes);
//! - [`stats`]: what happened around the ego (interactions, near misses);
//! - [`episode`]: whole episodes, traces, outcome counts;
//! - [`trace`]: the JSON Lines trace format;
//! - [`render`]: PNG frames, animated GIF and HTML replay of a trace.
//!
//! ```
//! use wisemove_worlds::{episode, Scenario, World};
//! let mut world = World::new(Scenario::default()).unwrap();
//! let trace = episode::record_episode(&mut world, episode::EgoDriverKind::Programmed, 7).unwrap();
//! assert!(trace.outcome.is_some());
//! ```

pub mod aps;
pub mod belief;
pub mod collision;
pub mod drivers;
pub mod dynamics;
pub mod episode;
pub mod gap;
pub mod geometry;
pub mod kind;
pub mod observation;
pub mod outcome;
pub mod perception;
pub mod priority;
pub mod render;
pub mod rules;
pub mod sampling;
pub mod scenario;
pub mod stats;
pub mod trace;
pub mod world;

pub use aps::{ap_names, ap_registry, ap_registry_for, Ap, ApSet, AP_COUNT, AP_NAMES};
pub use belief::{believed_world, prediction_scenario, Observed, ObservedVehicle, PredictionModel};
pub use dynamics::{Action, ActionError, VehicleState};
pub use geometry::{Lane, Road, Route};
pub use kind::{CrossingRoad, WorldDefinition, WorldKind};
pub use observation::{Observation, OBSERVATION_LEN, OBSERVATION_NAMES};
pub use outcome::{Cause, CollisionPlace, Outcome, OutcomeKind, PerOutcome};
pub use sampling::{state_in_lane, Placement};
pub use scenario::{CostParams, DriverKind, Scenario, ScenarioError, TerminateOn, MAX_OTHERS};
pub use stats::{InteractionStats, InteractionSummary};
pub use world::{
    Info, PlacementError, Step, Vehicle, VehicleFacts, VerdictBits, World, WorldError,
};
