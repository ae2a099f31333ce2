//! # wisemove-verifier
//!
//! Linear temporal logic (LTL) for WiseMove: the syntax of the paper's grammar (1),
//! a parser with precise errors, exact incremental three-valued (LTL3) monitors,
//! compiled monitors and property sets with rewards.
//!
//! ## Grammar
//!
//! In EBNF, lowest precedence first (whitespace separates tokens and is otherwise
//! ignored):
//!
//! ```text
//! formula     = implication , [ "U" , formula ] ;          (* right-associative *)
//! implication = disjunction , [ "=>" , implication ] ;     (* right-associative *)
//! disjunction = conjunction , { "or" , conjunction } ;     (* left-associative *)
//! conjunction = unary , { "and" , unary } ;                (* left-associative *)
//! unary       = "not" , unary
//!             | ( "F" | "G" | "X" ) , formula              (* extends as far right as possible *)
//!             | primary ;
//! primary     = "true" | "false" | ap | "(" , formula , ")" ;
//! ap          = letter , { letter | digit | "_" } ;        (* registered, not a keyword *)
//! ```
//!
//! Keywords `F G X U not and or true false` are reserved. So precedence, tightest
//! first, is `not`, `and`, `or`, `=>`, `U`; `G a => b` is `G (a => b)` and
//! `a U b => c` is `a U (b => c)`, as in the original WiseMove.
//!
//! ## Semantics
//!
//! Over the states s0 s1 s2 … fed to a [`Monitor`], the verdict after each state is
//! the exact LTL3 verdict: `True` if every infinite continuation satisfies the
//! formula, `False` if none does, `Undecided` otherwise. [`Monitor::finite_verdict`]
//! gives the LTLf verdict of the states fed so far as a complete trace (`X` false
//! at the last state; `F`, `U` need their witness within the trace; `G` holds to
//! the end).
//!
//! ## How a monitor is built
//!
//! A formula is put in negation normal form in a hash-consed arena (`R` is the
//! dual of `U`, a weak next the dual of `X` so that LTLf stays exact). Its monitor
//! states are the *residuals* reached by progression, kept in a canonical
//! disjunctive normal form so there are finitely many. Each state's LTL3 verdict is
//! decided once, when it is created, by a tableau satisfiability check of the
//! residual and of its negation (a generalised Büchi emptiness test on strongly
//! connected components). The transitions form a table indexed by the state and
//! the formula's own AP bits, so [`Monitor::step`] is one lookup; formulas over
//! more than [`CompileLimits::dense_max_aps`] APs build the table lazily instead.
//! [`CompileLimits`] bounds every size; beyond them compiling is an error.
//!
//! ```
//! use wisemove_verifier::{ApRegistry, Monitor, Valuation, Verdict};
//! let reg = ApRegistry::new(["in_stop_region", "has_stopped_in_stop_region"]).unwrap();
//! let mut m = Monitor::compile(
//!     "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))", &reg).unwrap();
//! assert_eq!(m.step(Valuation(0b01)), Verdict::Undecided); // in the stop region
//! assert_eq!(m.step(Valuation(0b00)), Verdict::False);     // left it without stopping
//! ```

mod ap;
mod arena;
mod error;
mod monitor;
mod parser;
mod property;
mod residual;
mod sat;
mod syntax;
mod verdict;

pub use ap::{ApRegistry, Valuation, MAX_APS};
pub use error::VerifierError;
pub use monitor::{CompileLimits, Monitor};
pub use parser::{parse, parse_open, ParseError, MAX_DEPTH};
pub use property::{Mode, PropertySet, PropertySpec, RuleRow, SetStep, MAX_PROPERTIES};
pub use syntax::{is_keyword, Formula, KEYWORDS};
pub use verdict::Verdict;
