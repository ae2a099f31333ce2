//! # wisemove-worlds
//!
//! The `simple_intersection` world (docs/architecture.md, docs/benchmark.md): road geometry, vehicle dynamics, other
//! drivers, all-way-stop priority, scenario sampling, collisions, atomic propositions,
//! traffic rules, observations, episode traces and rendering.
//!
//! Where to find what:
//! - [`scenario`]: every constant, with unit and default ([`Scenario`]);
//! - [`geometry`]: the roads, lanes, stop regions and the intersection ([`Road`]);
//! - [`dynamics`]: the kinematic bicycle with RK4, input clipping and NaN rejection;
//! - [`collision`]: vehicle bodies as oriented boxes, separating axis test;
//! - [`drivers`]: the aggressive/passive/random drivers with their uncertainty, and
//!   the programmed egos;
//! - [`priority`]: the all-way stop's first-come-first-served queue;
//! - [`aps`]: the atomic propositions, each with its exact geometry;
//! - [`rules`]: the traffic rules as LTL properties for the verifier;
//! - [`observation`]: the feature vector and its names;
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
pub mod collision;
pub mod drivers;
pub mod dynamics;
pub mod episode;
pub mod geometry;
pub mod observation;
pub mod priority;
pub mod render;
pub mod rules;
pub mod sampling;
pub mod scenario;
pub mod stats;
pub mod trace;
pub mod world;

pub use aps::{ap_registry, Ap, AP_COUNT, AP_NAMES};
pub use dynamics::{Action, ActionError, VehicleState};
pub use geometry::{Lane, Road, Route};
pub use observation::{Observation, OBSERVATION_LEN, OBSERVATION_NAMES};
pub use sampling::{state_in_lane, Placement};
pub use scenario::{DriverKind, Scenario, ScenarioError, MAX_OTHERS};
pub use stats::{InteractionStats, InteractionSummary};
pub use world::{
    Cause, CollisionPlace, Info, Outcome, OutcomeKind, PlacementError, Step, Vehicle, VehicleFacts,
    VerdictBits, World, WorldError,
};
