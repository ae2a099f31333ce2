//! # wisemove-worlds
//!
//! The `simple_intersection` world: road geometry, vehicle dynamics, other drivers,
//! all-way-stop priority, scenario sampling, collisions, atomic propositions,
//! observations, episode traces and rendering.

pub mod render;
pub mod trace;
