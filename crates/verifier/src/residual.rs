//! Residual formulas in canonical disjunctive normal form, and progression.
//!
//! A monitor state is what remains to be satisfied of the formula after the states
//! seen so far: a *residual*. Residuals are kept as a set of clauses, each a set of
//! *leaves* (literals and temporal formulas `X`, `WX`, `U`, `R`, `F`, `G`, all
//! subformulas of the NNF of the monitored formula or their operands), with
//! subsumed clauses removed. Since the leaves come from a finite set and this form
//! is canonical, progression reaches finitely many residuals: the monitor's states.

use std::collections::HashMap;

use crate::arena::{Arena, FormulaId, Node};
use crate::error::VerifierError;

/// A conjunction of leaves, sorted by id, without repeats.
pub(crate) type Clause = Vec<FormulaId>;

/// A disjunction of clauses, canonical: sorted, no clause contains another.
/// `[]` is false, `[[]]` is true.
pub(crate) type Dnf = Vec<Clause>;

/// The true residual.
pub(crate) fn dnf_true() -> Dnf {
    vec![Vec::new()]
}

/// Progression of formulas over projected valuations, with its memo tables.
pub(crate) struct Progressor {
    /// Local bit of each global AP index (only those of the formula are meaningful).
    local: [u8; 64],
    /// Most clauses a residual may have.
    max_clauses: usize,
    memo: HashMap<(FormulaId, u64), Dnf>,
    reads: HashMap<FormulaId, u64>,
}

impl Progressor {
    pub fn new(aps: &[usize], max_clauses: usize) -> Progressor {
        let mut local = [0u8; 64];
        for (j, &ap) in aps.iter().enumerate() {
            local[ap] = j as u8;
        }
        Progressor {
            local,
            max_clauses,
            memo: HashMap::new(),
            reads: HashMap::new(),
        }
    }

    fn lit_holds(&self, ap: u8, pos: bool, proj: u64) -> bool {
        ((proj >> self.local[ap as usize]) & 1 == 1) == pos
    }

    /// `a or b`, canonical.
    pub fn or(&self, mut a: Dnf, b: Dnf) -> Result<Dnf, VerifierError> {
        a.extend(b);
        self.normalise(a)
    }

    /// `a and b`, canonical.
    pub fn and(&self, arena: &Arena, a: &Dnf, b: &Dnf) -> Result<Dnf, VerifierError> {
        let mut out = Vec::with_capacity(a.len() * b.len());
        for x in a {
            for y in b {
                let mut c = Vec::with_capacity(x.len() + y.len());
                c.extend_from_slice(x);
                c.extend_from_slice(y);
                c.sort_unstable();
                c.dedup();
                if !arena.has_complementary_lits(&c) {
                    out.push(c);
                }
            }
        }
        self.normalise(out)
    }

    /// Sorts, deduplicates and removes subsumed clauses (a clause containing another).
    fn normalise(&self, mut d: Dnf) -> Result<Dnf, VerifierError> {
        d.sort_unstable_by(|x, y| x.len().cmp(&y.len()).then_with(|| x.cmp(y)));
        d.dedup();
        let mut kept: Dnf = Vec::with_capacity(d.len());
        for c in d {
            if !kept.iter().any(|k| is_subset(k, &c)) {
                kept.push(c);
            }
        }
        if kept.len() > self.max_clauses {
            return Err(VerifierError::TooComplex {
                what: "clauses of a residual",
                limit: self.max_clauses,
            });
        }
        kept.sort_unstable();
        Ok(kept)
    }

    /// The DNF of `id` itself (no progression).
    pub fn dnf_of(&self, arena: &Arena, id: FormulaId) -> Result<Dnf, VerifierError> {
        match arena.node(id) {
            Node::True => Ok(dnf_true()),
            Node::False => Ok(Vec::new()),
            Node::And(cs) => {
                let mut acc = dnf_true();
                for &c in cs {
                    let d = self.dnf_of(arena, c)?;
                    acc = self.and(arena, &acc, &d)?;
                }
                Ok(acc)
            }
            Node::Or(cs) => {
                let mut acc = Vec::new();
                for &c in cs {
                    let d = self.dnf_of(arena, c)?;
                    acc = self.or(acc, d)?;
                }
                Ok(acc)
            }
            _ => Ok(vec![vec![id]]),
        }
    }

    /// What `id` requires of the rest of the trace, given that the current state
    /// has projected valuation `proj`.
    pub fn progress(
        &mut self,
        arena: &Arena,
        id: FormulaId,
        proj: u64,
    ) -> Result<Dnf, VerifierError> {
        if let Some(d) = self.memo.get(&(id, proj)) {
            return Ok(d.clone());
        }
        let leaf = vec![vec![id]];
        let d = match arena.node(id) {
            Node::True => dnf_true(),
            Node::False => Vec::new(),
            &Node::Lit { ap, pos } => {
                if self.lit_holds(ap, pos, proj) {
                    dnf_true()
                } else {
                    Vec::new()
                }
            }
            Node::And(cs) => {
                let mut acc = dnf_true();
                for &c in cs {
                    let d = self.progress(arena, c, proj)?;
                    acc = self.and(arena, &acc, &d)?;
                    if acc.is_empty() {
                        break;
                    }
                }
                acc
            }
            Node::Or(cs) => {
                let mut acc = Vec::new();
                for &c in cs {
                    let d = self.progress(arena, c, proj)?;
                    acc = self.or(acc, d)?;
                }
                acc
            }
            &Node::Next(a) | &Node::WeakNext(a) => self.dnf_of(arena, a)?,
            &Node::Until(a, b) => {
                let pb = self.progress(arena, b, proj)?;
                let pa = self.progress(arena, a, proj)?;
                let stay = self.and(arena, &pa, &leaf)?;
                self.or(pb, stay)?
            }
            &Node::Release(a, b) => {
                let pb = self.progress(arena, b, proj)?;
                let pa = self.progress(arena, a, proj)?;
                let stay = self.or(pa, leaf)?;
                self.and(arena, &pb, &stay)?
            }
            &Node::Eventually(a) => {
                let pa = self.progress(arena, a, proj)?;
                self.or(pa, leaf)?
            }
            &Node::Always(a) => {
                let pa = self.progress(arena, a, proj)?;
                self.and(arena, &pa, &leaf)?
            }
        };
        self.memo.insert((id, proj), d.clone());
        Ok(d)
    }

    /// Progression of a whole residual.
    pub fn progress_dnf(
        &mut self,
        arena: &Arena,
        r: &Dnf,
        proj: u64,
    ) -> Result<Dnf, VerifierError> {
        let mut acc = Vec::new();
        for clause in r {
            let mut c = dnf_true();
            for &leaf in clause {
                let d = self.progress(arena, leaf, proj)?;
                c = self.and(arena, &c, &d)?;
                if c.is_empty() {
                    break;
                }
            }
            acc = self.or(acc, c)?;
        }
        Ok(acc)
    }

    /// The formula's APs (local bits) that progression and the last-state
    /// verdict of `id` read in the current state: those not under a next.
    pub fn read_now(&mut self, arena: &Arena, id: FormulaId) -> u64 {
        if let Some(&m) = self.reads.get(&id) {
            return m;
        }
        let m = match arena.node(id) {
            Node::True | Node::False | Node::Next(_) | Node::WeakNext(_) => 0,
            &Node::Lit { ap, .. } => 1 << self.local[ap as usize],
            Node::And(cs) | Node::Or(cs) => {
                cs.iter().fold(0, |acc, &c| acc | self.read_now(arena, c))
            }
            &Node::Until(a, b) | &Node::Release(a, b) => {
                self.read_now(arena, a) | self.read_now(arena, b)
            }
            &Node::Eventually(a) | &Node::Always(a) => self.read_now(arena, a),
        };
        self.reads.insert(id, m);
        m
    }

    /// [`Progressor::read_now`] of a residual.
    pub fn read_now_dnf(&mut self, arena: &Arena, r: &Dnf) -> u64 {
        r.iter()
            .flatten()
            .fold(0, |acc, &l| acc | self.read_now(arena, l))
    }

    /// The LTLf truth of `id` on a one-state trace with valuation `proj`: the
    /// verdict of a finite trace that ends at this state.
    pub fn last_state(&self, arena: &Arena, id: FormulaId, proj: u64) -> bool {
        match arena.node(id) {
            Node::True => true,
            Node::False => false,
            &Node::Lit { ap, pos } => self.lit_holds(ap, pos, proj),
            Node::And(cs) => cs.iter().all(|&c| self.last_state(arena, c, proj)),
            Node::Or(cs) => cs.iter().any(|&c| self.last_state(arena, c, proj)),
            Node::Next(_) => false,
            Node::WeakNext(_) => true,
            &Node::Until(_, b) | &Node::Release(_, b) => self.last_state(arena, b, proj),
            &Node::Eventually(a) | &Node::Always(a) => self.last_state(arena, a, proj),
        }
    }

    /// [`Progressor::last_state`] of a residual.
    pub fn last_state_dnf(&self, arena: &Arena, r: &Dnf, proj: u64) -> bool {
        r.iter()
            .any(|c| c.iter().all(|&l| self.last_state(arena, l, proj)))
    }
}

/// Whether sorted `a` is a subset of sorted `b`.
fn is_subset(a: &[FormulaId], b: &[FormulaId]) -> bool {
    let mut j = 0;
    for x in a {
        while j < b.len() && b[j] < *x {
            j += 1;
        }
        if j == b.len() || b[j] != *x {
            return false;
        }
        j += 1;
    }
    true
}

/// The arena formula of a residual (for the satisfiability check).
pub(crate) fn dnf_formula(arena: &mut Arena, r: &Dnf) -> FormulaId {
    let clauses = r.iter().map(|c| arena.and(c.clone())).collect();
    arena.or(clauses)
}
