//! Compiled monitors: a formula becomes a deterministic automaton once; a step is a
//! table lookup on the formula's AP bits.
//!
//! States are residuals (see [`crate::residual`]) reached by progression from the
//! formula. Each state's LTL3 verdict is decided exactly once, when the state is
//! created: TRUE iff the negation of the residual is unsatisfiable, FALSE iff the
//! residual is unsatisfiable, UNDECIDED otherwise ([`crate::sat`]).
//!
//! A transition entry packs the target, its verdict and the LTLf verdict of a
//! trace that ends with this step: `row << 3 | finite << 2 | verdict`, where `row`
//! is the target state's first index in the eager table (`state << column bits`),
//! or the plain state number when the automaton is lazy. So an eager step is
//! `table[(entry >> 3) | column]`.
//!
//! The column is the valuation's window of raw bits that holds all the formula's
//! APs when that window is at most [`CompileLimits::dense_max_aps`] bits wide (one
//! shift and mask), else the formula's AP bits gathered by per-byte lookups. A
//! state's transitions depend only on the APs it reads in the current state, so
//! only one transition per valuation of those is computed and shared.
//!
//! The table is built at compile time when the columns fit
//! [`CompileLimits::dense_max_aps`], the table [`CompileLimits::dense_max_entries`]
//! and the work [`CompileLimits::eager_max_transitions`]. Otherwise the automaton
//! is built lazily: transitions are computed on first use and cached behind a
//! mutex shared by all clones of the monitor. Should a lazy monitor hit a size
//! limit mid-run, it answers UNDECIDED (sound, no longer exact) until reset.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::ap::{ApRegistry, Valuation};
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
    /// (the table has 2^k columns; also the widest raw bit window used as the
    /// column). Default 12; values above 20 count as 20.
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
    /// Most transitions computed at compile time; a formula needing more gets
    /// the rest of its table built lazily (bounds compile time). Default 65,536.
    pub eager_max_transitions: usize,
}

impl Default for CompileLimits {
    fn default() -> Self {
        CompileLimits {
            dense_max_aps: 12,
            dense_max_entries: 1 << 22,
            max_states: 1 << 20,
            max_clauses: 4096,
            max_tableau_states: 100_000,
            eager_max_transitions: 1 << 16,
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
/// Hard caps on [`CompileLimits::dense_max_aps`] and
/// [`CompileLimits::dense_max_entries`]: rows must fit the 29 state bits of an entry.
const MAX_DENSE_APS: usize = 20;
const MAX_DENSE_ENTRIES: usize = 1 << 28;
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
    /// Per state: the formula's APs (local bits) its transitions depend on.
    read: Vec<u64>,
    max_states: usize,
    /// Entries name their target by `state << row_shift` (the table row of an
    /// eager automaton; 0 when lazy).
    row_shift: u32,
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
            read: Vec::new(),
            max_states: limits.max_states.min(FAILED_STATE as usize),
            row_shift: 0,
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
        let read = self
            .prog
            .read_now_dnf(&self.arena, &self.states[id as usize]);
        self.read.push(read);
        Ok(id)
    }

    /// The exact LTL3 verdict of a residual.
    fn decide(&mut self, d: &Dnf) -> Result<Verdict, VerifierError> {
        let f = dnf_formula(&mut self.arena, d);
        if !self.sat.satisfiable(&mut self.arena, f)? {
            return Ok(Verdict::False);
        }
        let nf = self.arena.neg(f);
        if !self.sat.satisfiable(&mut self.arena, nf)? {
            return Ok(Verdict::True);
        }
        Ok(Verdict::Undecided)
    }

    /// The packed entry of the transition from state number `s` on projected valuation `p`.
    fn transition(&mut self, s: u32, p: u64) -> Result<u32, VerifierError> {
        let r = self.states[s as usize].clone();
        let next = self.prog.progress_dnf(&self.arena, &r, p)?;
        let finite = self.prog.last_state_dnf(&self.arena, &r, p);
        let to = self.state(next)?;
        Ok((to << self.row_shift) << STATE_SHIFT
            | if finite { FINITE_BIT } else { 0 }
            | code(self.verdicts[to as usize]))
    }
}

/// How a valuation selects a column of the transition table.
enum Columns {
    /// The formula's APs all lie within the bits `shift ..= shift + log2(mask + 1)`:
    /// the column is that window of raw bits (one shift and one mask per step).
    Window { shift: u32, mask: u64 },
    /// Otherwise the column is the formula's k AP bits, gathered by one lookup per
    /// byte of the valuation that holds some of them: (byte shift, byte -> bits).
    Gather(Vec<(u32, Box<[u64; 256]>)>),
}

impl Columns {
    /// The columns for the (sorted) `aps` and the number of column bits.
    fn new(aps: &[usize], max_window: usize) -> (Columns, u32) {
        let (lo, hi) = match (aps.first(), aps.last()) {
            (Some(&lo), Some(&hi)) => (lo, hi),
            _ => return (Columns::Window { shift: 0, mask: 0 }, 0),
        };
        let span = hi - lo + 1;
        if span <= max_window {
            let mask = (1u64 << span) - 1;
            return (
                Columns::Window {
                    shift: lo as u32,
                    mask,
                },
                span as u32,
            );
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
        (Columns::Gather(tables), aps.len() as u32)
    }

    #[inline(always)]
    fn column(&self, v: u64) -> u64 {
        match self {
            Columns::Window { shift, mask } => (v >> shift) & mask,
            Columns::Gather(tables) => tables
                .iter()
                .fold(0, |acc, (shift, t)| acc | t[((v >> shift) & 0xff) as usize]),
        }
    }

    /// The formula's k AP bits (bit j = its j-th AP) of column `col`.
    fn projected(&self, aps: &[usize], col: u64) -> u64 {
        match self {
            Columns::Window { shift, .. } => aps.iter().enumerate().fold(0, |acc, (j, &ap)| {
                acc | ((col >> (ap as u32 - shift)) & 1) << j
            }),
            Columns::Gather(_) => col,
        }
    }
}

struct Lazy {
    builder: Builder,
    /// Entry per (state, column).
    by_column: HashMap<(u32, u64), u32>,
    /// Entry per (state, valuation of the APs the state reads).
    by_projection: HashMap<(u32, u64), u32>,
}

/// A compiled monitor's shared automaton: an eager table or a lazily grown one.
struct Automaton {
    columns: Columns,
    aps: Vec<usize>,
    /// Eager table, `dense[row | column]` with `row = state << column bits`;
    /// empty when lazy.
    dense: Vec<u32>,
    /// Lazy construction (entries then hold the plain state number).
    lazy: Option<Box<Mutex<Lazy>>>,
    states: usize,
}

impl Automaton {
    fn build(f: &Formula, limits: &CompileLimits) -> Result<Automaton, VerifierError> {
        let aps = f.aps();
        let mut builder = Builder::new(f, &aps, limits)?;
        let max_aps = limits.dense_max_aps.min(MAX_DENSE_APS);
        let (columns, width) = Columns::new(&aps, max_aps);
        let max_entries = limits.dense_max_entries.min(MAX_DENSE_ENTRIES);
        if width as usize <= max_aps {
            builder.row_shift = width;
            let cols = 1usize << width;
            let col_proj: Vec<u64> = (0..cols as u64)
                .map(|c| columns.projected(&aps, c))
                .collect();
            let mut dense: Vec<u32> = Vec::new();
            let mut by_proj: Vec<u32> = vec![0; 1 << aps.len()];
            let mut budget = limits.eager_max_transitions;
            let mut s = 0;
            'eager: while s < builder.states.len()
                && builder.states.len().saturating_mul(cols) <= max_entries
            {
                // Only the APs the state reads now matter: one transition per
                // valuation of those, shared by every column that agrees on them.
                let mask = builder.read[s];
                let mut q = 0u64;
                loop {
                    if budget == 0 {
                        break 'eager;
                    }
                    budget -= 1;
                    by_proj[q as usize] = builder.transition(s as u32, q)?;
                    q = q.wrapping_sub(mask) & mask;
                    if q == 0 {
                        break;
                    }
                }
                dense.extend(col_proj.iter().map(|&p| by_proj[(p & mask) as usize]));
                s += 1;
            }
            if s == builder.states.len() {
                return Ok(Automaton {
                    columns,
                    aps,
                    states: builder.states.len(),
                    dense,
                    lazy: None,
                });
            }
        }
        builder.row_shift = 0;
        Ok(Automaton {
            columns,
            aps,
            states: builder.states.len(),
            dense: Vec::new(),
            lazy: Some(Box::new(Mutex::new(Lazy {
                builder,
                by_column: HashMap::new(),
                by_projection: HashMap::new(),
            }))),
        })
    }

    fn lazy_step(&self, lazy: &Mutex<Lazy>, state: u32, col: u64) -> u32 {
        if state == FAILED_STATE {
            return FAILED_STATE << STATE_SHIFT | CODE_UNDECIDED;
        }
        let mut l = lazy.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(&e) = l.by_column.get(&(state, col)) {
            return e;
        }
        let p = self.columns.projected(&self.aps, col) & l.builder.read[state as usize];
        if let Some(&e) = l.by_projection.get(&(state, p)) {
            l.by_column.insert((state, col), e);
            return e;
        }
        match l.builder.transition(state, p) {
            Ok(e) => {
                l.by_column.insert((state, col), e);
                l.by_projection.insert((state, p), e);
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
        let col = a.columns.column(v.0);
        let row = self.entry >> STATE_SHIFT;
        self.entry = match &a.lazy {
            None => a.dense[row as usize | col as usize],
            Some(l) => a.lazy_step(l, row, col),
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
        match &self.automaton.lazy {
            None => self.automaton.states,
            Some(l) => l
                .lock()
                .map_or(self.automaton.states, |l| l.builder.states.len()),
        }
    }

    /// Whether the whole transition table was built at compile time.
    pub fn is_eager(&self) -> bool {
        self.automaton.lazy.is_none()
    }
}

/// Checks that every AP of `f` is the registry's AP of that index.
fn check_aps(f: &Formula, reg: &ApRegistry) -> Result<(), VerifierError> {
    match f {
        Formula::True | Formula::False => Ok(()),
        Formula::Ap { index, name } => {
            if reg.name(*index) == Some(name.as_str()) {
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
