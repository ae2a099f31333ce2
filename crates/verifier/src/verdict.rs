//! The three-valued verdict of an LTL3 monitor.

use std::fmt;

use serde::{Deserialize, Serialize};

/// What a monitor knows about a formula after a finite prefix of the trace.
///
/// `True` and `False` are final: once every (or no) infinite continuation of the
/// prefix satisfies the formula, no further state can change that.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Every infinite continuation of the prefix satisfies the formula.
    True,
    /// No infinite continuation of the prefix satisfies the formula.
    False,
    /// Some continuations satisfy it and some do not.
    Undecided,
}

impl Verdict {
    /// The lower-case name used in JSON and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::True => "true",
            Verdict::False => "false",
            Verdict::Undecided => "undecided",
        }
    }

    /// Whether the verdict is final (`True` or `False`).
    pub fn is_decided(self) -> bool {
        self != Verdict::Undecided
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
