//! # wisemove-options
//!
//! Options (manoeuvres): KeepLane, Stop, Wait, Follow and ChangeLane, their LTL
//! conditions, option-level training environments, programmed policies and the JSON
//! hierarchy.
