//! # wisemove-verifier
//!
//! Linear temporal logic (LTL) for WiseMove: the syntax of the paper's grammar (1),
//! a parser with precise errors, exact incremental three-valued (LTL3) monitors,
//! compiled monitors and property sets with rewards.

mod verdict;

pub use verdict::Verdict;
