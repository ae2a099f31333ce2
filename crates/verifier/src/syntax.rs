//! The abstract syntax of formulas, exactly as the user wrote them (before any
//! normalisation), and its fully parenthesised printer.

use std::fmt;

/// The reserved words of the grammar; none of them can name an AP.
pub const KEYWORDS: [&str; 9] = ["F", "G", "X", "U", "not", "and", "or", "true", "false"];

/// Whether `s` is a reserved keyword.
pub fn is_keyword(s: &str) -> bool {
    KEYWORDS.contains(&s)
}

/// A parsed LTL formula of the paper's grammar (1) plus `true` and `false`.
///
/// `Display` prints it fully parenthesised in the input syntax, e.g.
/// `(G (a => b))`; printing and re-parsing gives the same tree.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Formula {
    /// `true`.
    True,
    /// `false`.
    False,
    /// An atomic proposition: its bit index in the registry and its name.
    Ap {
        /// Bit index in the [`ApRegistry`](crate::ApRegistry).
        index: usize,
        /// The AP's name.
        name: String,
    },
    /// `not φ`.
    Not(Box<Formula>),
    /// `φ and ψ`.
    And(Box<Formula>, Box<Formula>),
    /// `φ or ψ`.
    Or(Box<Formula>, Box<Formula>),
    /// `φ => ψ`.
    Implies(Box<Formula>, Box<Formula>),
    /// `X φ`: φ holds at the next state (strong: false at the last state of a finite trace).
    Next(Box<Formula>),
    /// `F φ`: φ holds now or at some later state.
    Eventually(Box<Formula>),
    /// `G φ`: φ holds now and at every later state.
    Globally(Box<Formula>),
    /// `φ U ψ`: ψ holds at some state and φ at every state before it.
    Until(Box<Formula>, Box<Formula>),
}

impl Formula {
    /// The AP indices this formula mentions, sorted and without repeats.
    pub fn aps(&self) -> Vec<usize> {
        let mut out = Vec::new();
        self.collect_aps(&mut out);
        out.sort_unstable();
        out.dedup();
        out
    }

    fn collect_aps(&self, out: &mut Vec<usize>) {
        match self {
            Formula::True | Formula::False => {}
            Formula::Ap { index, .. } => out.push(*index),
            Formula::Not(a) | Formula::Next(a) | Formula::Eventually(a) | Formula::Globally(a) => {
                a.collect_aps(out)
            }
            Formula::And(a, b)
            | Formula::Or(a, b)
            | Formula::Implies(a, b)
            | Formula::Until(a, b) => {
                a.collect_aps(out);
                b.collect_aps(out);
            }
        }
    }
}

impl fmt::Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Formula::True => f.write_str("true"),
            Formula::False => f.write_str("false"),
            Formula::Ap { name, .. } => f.write_str(name),
            Formula::Not(a) => write!(f, "(not {a})"),
            Formula::Next(a) => write!(f, "(X {a})"),
            Formula::Eventually(a) => write!(f, "(F {a})"),
            Formula::Globally(a) => write!(f, "(G {a})"),
            Formula::And(a, b) => write!(f, "({a} and {b})"),
            Formula::Or(a, b) => write!(f, "({a} or {b})"),
            Formula::Implies(a, b) => write!(f, "({a} => {b})"),
            Formula::Until(a, b) => write!(f, "({a} U {b})"),
        }
    }
}
