//! # wisemove-host
//!
//! What every WiseMove crate needs of the machine it runs on, and nothing of
//! driving or learning:
//!
//! - [`atomic`]: the one atomic file writer (a crash leaves the old file or the new
//!   one, never a torn one);
//! - [`json`]: the one reader and writer of JSON files (the writer through
//!   [`atomic`]) and the one check that a document is a JSON object;
//! - [`checksum`]: the content checksum that checkpoints and policy files record;
//! - [`tensors`]: named `f32` tensors to and from safetensors bytes;
//! - [`memory`]: the memory one run may plan to hold, against which sizes are
//!   checked before work starts.

pub mod atomic;
pub mod checksum;
pub mod json;
pub mod memory;
pub mod tensors;
