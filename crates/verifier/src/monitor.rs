//! Compiled monitors: a formula becomes a deterministic automaton once; a step is a
//! table lookup on the formula's AP bits.
//!
//! States are residuals (see [`crate::residual`]) reached by progression from the
//! formula. Each state's LTL3 verdict is decided exactly once, when the state is
//! created: TRUE iff the negation of the residual is unsatisfiable, FALSE iff the
//! residual is unsatisfiable, UNDECIDED otherwise ([`crate::sat`]).
//!
//! A transition entry packs the next state, its verdict and the LTLf verdict of a
//! trace that ends with this step: `next << 3 | finite << 2 | verdict`.
//!
//! When the formula uses at most [`CompileLimits::dense_max_aps`] APs (and the
//! table stays within [`CompileLimits::dense_max_entries`]), the whole table is
//! built at compile time: `table[state << k | projected valuation]`. Otherwise the
//! automaton is built lazily: transitions are computed on first use and cached
//! behind a mutex shared by all clones of the monitor. Should a lazy monitor hit a
//! size limit mid-run, it answers UNDECIDED (sound, no longer exact) until reset.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::ap::ApRegistry;
use crate::arena::Arena;
use crate::error::VerifierError;
use crate::parser::parse;
use crate::residual::{dnf_formula, Dnf, Progressor};
use crate::sat::Sat;
use crate::syntax::Formula;
use crate::verdict::Verdict;

/// Size limits of monitor compilation (defaults suit every formula of the paper
/// with a wide margin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompileLimits {
    /// Most distinct APs a formula may use for its table to be built eagerly
    /// (the table has 2^k columns). Default 12.
    pub dense_max_aps: usize,
    /// Most entries (states × 2^k) of an eagerly built table; beyond it the rest
    /// is built lazily. Default 4,194,304 (16 MiB).
    pub dense_max_entries: usize,
    /// Most monitor states (residuals). Default 1,048,576.
    pub max_states: usize,
    /// Most clauses in one residual's disjunctive normal form. Default 4096.
    pub max_clauses: usize,
    /// Most states of the tableau of one satisfiability check. Default 100,000.
    pub max_tableau_states: usize,
}

impl Default for CompileLimits {
    fn default() -> Self {
        CompileLimits {
            dense_max_aps: 12,
            dense_max_entries: 1 << 22,
            max_states: 1 << 20,
            max_clauses: 4096,
            max_tableau_states: 100_000,
        }
    }
}

const CODE_TRUE: u32 = 0;
const CODE_FALSE: u32 = 1;
const CODE_UNDECIDED: u32 = 2;
const FINITE_BIT: u32 = 1 << 2;
const STATE_SHIFT: u32 = 3;
/// Decoding of the two verdict bits of an entry.
const VERDICTS: [Verdict; 4] = [
    Verdict::True,
    Verdict::False,
    Verdict::Undecided,
    Verdict::Undecided,
];
/// State of a lazy monitor that hit a size limit; it stays there until reset.
const FAILED_STATE: u32 = u32::MAX >> STATE_SHIFT;

fn code(v: Verdict) -> u32 {
    match v {
        Verdict::True => CODE_TRUE,
        Verdict::False => CODE_FALSE,
        Verdict::Undecided => CODE_UNDECIDED,
    }
}

/// Builds states and transitions; owned by the automaton when it is lazy.
struct Builder {
    arena: Arena,
    prog: Progressor,
    sat: Sat,
    states: Vec<Dnf>,
    ids: HashMap<Dnf, u32>,
    verdicts: Vec<Verdict>,
    max_states: usize,
}

impl Builder {
    fn new(f: &Formula, aps: &[usize], limits: &CompileLimits) -> Result<Builder, VerifierError> {
        let mut arena = Arena::new();
        let root = arena.add_formula(f, true);
        let prog = Progressor::new(aps, limits.max_clauses);
        let mut b = Builder {
            arena,
            prog,
            sat: Sat::new(limits.max_tableau_states),
            states: Vec::new(),
            ids: HashMap::new(),
            verdicts: Vec::new(),
            max_states: limits.max_states.min(FAILED_STATE as usize),
        };
        let d = b.prog.dnf_of(&b.arena, root)?;
        b.state(d)?;
        Ok(b)
    }

    /// The id of residual `d`, deciding its verdict if it is new.
    fn state(&mut self, d: Dnf) -> Result<u32, VerifierError> {
        if let Some(&id) = self.ids.get(&d) {
            return Ok(id);
        }
        if self.states.len() >= self.max_states {
            return Err(VerifierError::TooComplex {
                what: "monitor states",
                limit: self.max_states,
            });
        }
        let verdict = self.decide(&d)?;
        let id = self.states.len() as u32;
        self.states.push(d.clone());
        self.ids.insert(d, id);
        self.verdicts.push(verdict);
        Ok(id)
    }

    /// The exact LTL3 verdict of a residual.
    fn decide(&mut self, d: &Dnf) -> Result<Verdict, VerifierError> {
        let f = dnf_formula(&mut self.arena, d);
        if !self.sat.satisfiable(&self.arena, f)? {
            return Ok(Verdict::False);
        }
        let nf = self.arena.neg(f);
        if !self.sat.satisfiable(&self.arena, nf)? {
            return Ok(Verdict::True);
        }
        Ok(Verdict::Undecided)
    }

    /// The packed entry of the transition from state `s` on projected valuation `p`.
    fn transition(&mut self, s: u32, p: u64) -> Result<u32, VerifierError> {
        let r = self.states[s as usize].clone();
        let next = self.prog.progress_dnf(&self.arena, &r, p)?;
        let finite = self.prog.last_state_dnf(&self.arena, &r, p);
        let to = self.state(next)?;
        Ok(to << STATE_SHIFT
            | if finite { FINITE_BIT } else { 0 }
            | code(self.verdicts[to as usize]))
    }
}

/// How a full valuation is reduced to the formula's own k AP bits.
enum Projection {
    /// The formula's APs are the contiguous bits `shift .. shift + k`.
    Shift { shift: u32, mask: u64 },
    /// Per byte of the valuation that holds some of the APs: its shift and a
    /// lookup of that byte's contribution.
    Bytes(Vec<(u32, Box<[u64; 256]>)>),
}

impl Projection {
    fn new(aps: &[usize]) -> Projection {
        let contiguous = aps.windows(2).all(|w| w[1] == w[0] + 1);
        if contiguous {
            let shift = aps.first().map_or(0, |&a| a as u32);
            let mask = if aps.len() >= 64 {
                u64::MAX
            } else {
                (1u64 << aps.len()) - 1
            };
            return Projection::Shift { shift, mask };
        }
        let mut tables: Vec<(u32, Box<[u64; 256]>)> = Vec::new();
        for (j, &ap) in aps.iter().enumerate() {
            let byte = (ap / 8) as u32 * 8;
            if tables.last().map(|t| t.0) != Some(byte) {
                tables.push((byte, Box::new([0; 256])));
            }
            if let Some((_, table)) = tables.last_mut() {
                for (b, slot) in table.iter_mut().enumerate() {
                    if (b >> (ap % 8)) & 1 == 1 {
                        *slot |= 1 << j;
                    }
                }
            }
        }
        Projection::Bytes(tables)
    }

    #[inline(always)]
    fn project(&self, v: u64) -> u64 {
        match self {
            Projection::Shift { shift, mask } => (v >> shift) & mask,
            Projection::Bytes(tables) => tables
                .iter()
                .fold(0, |acc, (shift, t)| acc | t[((v >> shift) & 0xff) as usize]),
        }
    }
}

struct Lazy {
    builder: Builder,
    cache: HashMap<(u32, u64), u32>,
}

enum Table {
    Dense(Vec<u32>),
    Lazy(Box<Mutex<Lazy>>),
}

/// A compiled monitor's shared, immutable (or lazily growing) automaton.
struct Automaton {
    k: u32,
    projection: Projection,
    table: Table,
    states: usize,
}

impl Automaton {
    fn build(f: &Formula, limits: &CompileLimits) -> Result<Automaton, VerifierError> {
        let aps = f.aps();
        let k = aps.len() as u32;
        let mut builder = Builder::new(f, &aps, limits)?;
        let projection = Projection::new(&aps);
        if aps.len() <= limits.dense_max_aps {
            let cols = 1usize << k;
            let mut table: Vec<u32> = Vec::new();
            let mut s = 0;
            let mut dense = true;
            while s < builder.states.len() {
                if (builder.states.len()).saturating_mul(cols) > limits.dense_max_entries {
                    dense = false;
                    break;
                }
                for p in 0..cols as u64 {
                    table.push(builder.transition(s as u32, p)?);
                }
                s += 1;
            }
            if dense {
                return Ok(Automaton {
                    k,
                    projection,
                    states: builder.states.len(),
                    table: Table::Dense(table),
                });
            }
        }
        let states = builder.states.len();
        Ok(Automaton {
            k,
            projection,
            states,
            table: Table::Lazy(Box::new(Mutex::new(Lazy {
                builder,
                cache: HashMap::new(),
            }))),
        })
    }

    fn lazy_step(lazy: &Mutex<Lazy>, state: u32, p: u64) -> u32 {
        if state == FAILED_STATE {
            return FAILED_STATE << STATE_SHIFT | CODE_UNDECIDED;
        }
        let mut l = lazy.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(&e) = l.cache.get(&(state, p)) {
            return e;
        }
        match l.builder.transition(state, p) {
            Ok(e) => {
                l.cache.insert((state, p), e);
                e
            }
            Err(_) => FAILED_STATE << STATE_SHIFT | CODE_UNDECIDED,
        }
    }
}

/// An exact incremental LTL3 monitor of one formula, compiled to an automaton.
///
/// `Clone` is cheap (a shared pointer and a `u32`); [`Monitor::step`] allocates
/// nothing when the table was built eagerly (every formula with at most
/// [`CompileLimits::dense_max_aps`] APs).
#[derive(Clone)]
pub struct Monitor {
    automaton: Arc<Automaton>,
    /// The last transition entry (or the initial pseudo-entry).
    entry: u32,
}

/// Entry before any state: state 0, LTLf false, verdict undecided.
const INITIAL_ENTRY: u32 = CODE_UNDECIDED;

impl Monitor {
    /// Parses `src` against `reg` and compiles it.
    pub fn compile(src: &str, reg: &ApRegistry) -> Result<Monitor, VerifierError> {
        let f = parse(src, reg)?;
        Monitor::from_formula(&f, reg)
    }

    /// Compiles a parsed formula with the default [`CompileLimits`].
    pub fn from_formula(f: &Formula, reg: &ApRegistry) -> Result<Monitor, VerifierError> {
        Monitor::with_limits(f, reg, &CompileLimits::default())
    }

    /// Compiles a parsed formula; its APs must be those of `reg` (same index and name).
    pub fn with_limits(
        f: &Formula,
        reg: &ApRegistry,
        limits: &CompileLimits,
    ) -> Result<Monitor, VerifierError> {
        check_aps(f, reg)?;
        Ok(Monitor {
            automaton: Arc::new(Automaton::build(f, limits)?),
            entry: INITIAL_ENTRY,
        })
    }

    /// Feeds the next state and returns the verdict of the prefix seen so far.
    #[inline]
    pub fn step(&mut self, v: Valuation) -> Verdict {
        let a = &*self.automaton;
        let p = a.projection.project(v.0);
        let state = self.entry >> STATE_SHIFT;
        self.entry = match &a.table {
            Table::Dense(t) => t[((state as usize) << a.k) | p as usize],
            Table::Lazy(l) => Automaton::lazy_step(l, state, p),
        };
        VERDICTS[(self.entry & 3) as usize]
    }

    /// The LTL3 verdict of the states fed so far (`Undecided` before any state).
    #[inline]
    pub fn verdict(&self) -> Verdict {
        VERDICTS[(self.entry & 3) as usize]
    }

    /// The LTLf verdict of the states fed so far, taken as a complete finite
    /// trace (`X` is false at its last state). `false` before any state: LTLf is
    /// defined on non-empty traces only.
    #[inline]
    pub fn finite_verdict(&self) -> bool {
        self.entry & FINITE_BIT != 0
    }

    /// Forgets every state fed: back to the start of a trace.
    #[inline]
    pub fn reset(&mut self) {
        self.entry = INITIAL_ENTRY;
    }

    /// Number of automaton states built (all of them when the table is eager).
    pub fn state_count(&self) -> usize {
        match &self.automaton.table {
            Table::Dense(_) => self.automaton.states,
            Table::Lazy(l) => l
                .lock()
                .map_or(self.automaton.states, |l| l.builder.states.len()),
        }
    }

    /// Whether the whole transition table was built at compile time.
    pub fn is_eager(&self) -> bool {
        matches!(self.automaton.table, Table::Dense(_))
    }
}

use crate::ap::Valuation;

/// Checks that every AP of `f` is the registry's AP of that index.
fn check_aps(f: &Formula, reg: &ApRegistry) -> Result<(), VerifierError> {
    match f {
        Formula::True | Formula::False => Ok(()),
        Formula::Ap { index, name } => {
            if reg.names().get(*index) == Some(name) {
                Ok(())
            } else {
                Err(VerifierError::ApMismatch {
                    name: name.clone(),
                    index: *index,
                })
            }
        }
        Formula::Not(a) | Formula::Next(a) | Formula::Eventually(a) | Formula::Globally(a) => {
            check_aps(a, reg)
        }
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Implies(a, b) | Formula::Until(a, b) => {
            check_aps(a, reg)?;
            check_aps(b, reg)
        }
    }
}
