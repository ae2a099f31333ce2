//! Hash-consed formulas in negation normal form (NNF), simplified on construction.
//!
//! Every distinct formula is stored once and named by a [`FormulaId`], so equality
//! is an integer comparison and memo tables key on ids. Negation is pushed to the
//! atoms: the dual of `U` is release `R`, of `F` is `G`, and of the strong next `X`
//! is the weak next `WX` (equal to `X` on infinite words, true at the last state of
//! a finite trace, which keeps the LTLf verdict of negated `X` right). Constructors
//! flatten, sort and deduplicate `and`/`or` operands and absorb constants; every
//! rewrite is valid both on infinite words (LTL3) and on finite traces (LTLf).

use std::collections::HashMap;

use crate::syntax::Formula;

/// The name of a formula in an [`Arena`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct FormulaId(pub u32);

/// One formula node; children are ids in the same arena.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Node {
    True,
    False,
    /// AP `ap` (global bit index) if `pos`, its negation otherwise.
    Lit {
        ap: u8,
        pos: bool,
    },
    /// Sorted, deduplicated, at least two operands, none an `And`.
    And(Vec<FormulaId>),
    /// Sorted, deduplicated, at least two operands, none an `Or`.
    Or(Vec<FormulaId>),
    /// Strong next.
    Next(FormulaId),
    /// Weak next (true at the last state of a finite trace).
    WeakNext(FormulaId),
    Until(FormulaId, FormulaId),
    /// `a R b`: b holds until and including the first state where a holds (or forever).
    Release(FormulaId, FormulaId),
    Eventually(FormulaId),
    Always(FormulaId),
}

/// The store of hash-consed formulas.
#[derive(Clone, Debug)]
pub(crate) struct Arena {
    nodes: Vec<Node>,
    ids: HashMap<Node, FormulaId>,
    negations: HashMap<FormulaId, FormulaId>,
}

impl Arena {
    pub const TRUE: FormulaId = FormulaId(0);
    pub const FALSE: FormulaId = FormulaId(1);

    pub fn new() -> Arena {
        let mut arena = Arena {
            nodes: Vec::new(),
            ids: HashMap::new(),
            negations: HashMap::new(),
        };
        arena.intern(Node::True);
        arena.intern(Node::False);
        arena
    }

    pub fn node(&self, id: FormulaId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    fn intern(&mut self, node: Node) -> FormulaId {
        if let Some(&id) = self.ids.get(&node) {
            return id;
        }
        let id = FormulaId(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.ids.insert(node, id);
        id
    }

    pub fn lit(&mut self, ap: u8, pos: bool) -> FormulaId {
        self.intern(Node::Lit { ap, pos })
    }

    /// Whether `a` and `b` are an AP and its negation.
    fn complementary(&self, a: FormulaId, b: FormulaId) -> bool {
        matches!((self.node(a), self.node(b)),
            (Node::Lit { ap: x, pos: p }, Node::Lit { ap: y, pos: q }) if x == y && p != q)
    }

    /// Whether a sorted operand list holds an AP and its negation.
    pub fn has_complementary_lits(&self, ops: &[FormulaId]) -> bool {
        let lits: Vec<FormulaId> = ops
            .iter()
            .copied()
            .filter(|&id| matches!(self.node(id), Node::Lit { .. }))
            .collect();
        lits.iter()
            .enumerate()
            .any(|(i, &a)| lits[i + 1..].iter().any(|&b| self.complementary(a, b)))
    }

    fn nary(&mut self, ops: Vec<FormulaId>, conj: bool) -> FormulaId {
        let (unit, zero) = if conj {
            (Arena::TRUE, Arena::FALSE)
        } else {
            (Arena::FALSE, Arena::TRUE)
        };
        let mut flat = Vec::with_capacity(ops.len());
        for id in ops {
            if id == zero {
                return zero;
            }
            if id == unit {
                continue;
            }
            match self.node(id) {
                Node::And(cs) if conj => flat.extend_from_slice(cs),
                Node::Or(cs) if !conj => flat.extend_from_slice(cs),
                _ => flat.push(id),
            }
        }
        flat.sort_unstable();
        flat.dedup();
        if self.has_complementary_lits(&flat) {
            return zero;
        }
        match flat.len() {
            0 => unit,
            1 => flat[0],
            _ if conj => self.intern(Node::And(flat)),
            _ => self.intern(Node::Or(flat)),
        }
    }

    pub fn and(&mut self, ops: Vec<FormulaId>) -> FormulaId {
        self.nary(ops, true)
    }

    pub fn or(&mut self, ops: Vec<FormulaId>) -> FormulaId {
        self.nary(ops, false)
    }

    pub fn next(&mut self, a: FormulaId) -> FormulaId {
        // `X true` is not simplified: it is false at the last state of a finite trace.
        if a == Arena::FALSE {
            return Arena::FALSE;
        }
        self.intern(Node::Next(a))
    }

    pub fn weak_next(&mut self, a: FormulaId) -> FormulaId {
        if a == Arena::TRUE {
            return Arena::TRUE;
        }
        self.intern(Node::WeakNext(a))
    }

    pub fn until(&mut self, a: FormulaId, b: FormulaId) -> FormulaId {
        if b == Arena::TRUE || b == Arena::FALSE || a == Arena::FALSE || a == b {
            return b;
        }
        if a == Arena::TRUE {
            return self.eventually(b);
        }
        self.intern(Node::Until(a, b))
    }

    pub fn release(&mut self, a: FormulaId, b: FormulaId) -> FormulaId {
        if b == Arena::TRUE || b == Arena::FALSE || a == Arena::TRUE || a == b {
            return b;
        }
        if a == Arena::FALSE {
            return self.always(b);
        }
        self.intern(Node::Release(a, b))
    }

    pub fn eventually(&mut self, a: FormulaId) -> FormulaId {
        if a == Arena::TRUE || a == Arena::FALSE || matches!(self.node(a), Node::Eventually(_)) {
            return a;
        }
        // F distributes over `or` (on finite traces too), which exposes independent parts.
        if let Node::Or(cs) = self.node(a).clone() {
            let fs = cs.into_iter().map(|c| self.eventually(c)).collect();
            return self.or(fs);
        }
        self.intern(Node::Eventually(a))
    }

    pub fn always(&mut self, a: FormulaId) -> FormulaId {
        if a == Arena::TRUE || a == Arena::FALSE || matches!(self.node(a), Node::Always(_)) {
            return a;
        }
        // G distributes over `and` (on finite traces too), which exposes independent parts.
        if let Node::And(cs) = self.node(a).clone() {
            let gs = cs.into_iter().map(|c| self.always(c)).collect();
            return self.and(gs);
        }
        self.intern(Node::Always(a))
    }

    /// The NNF of `not id`, memoised.
    pub fn neg(&mut self, id: FormulaId) -> FormulaId {
        if let Some(&n) = self.negations.get(&id) {
            return n;
        }
        let n = match self.node(id).clone() {
            Node::True => Arena::FALSE,
            Node::False => Arena::TRUE,
            Node::Lit { ap, pos } => self.lit(ap, !pos),
            Node::And(cs) => {
                let ns = cs.into_iter().map(|c| self.neg(c)).collect();
                self.or(ns)
            }
            Node::Or(cs) => {
                let ns = cs.into_iter().map(|c| self.neg(c)).collect();
                self.and(ns)
            }
            Node::Next(a) => {
                let na = self.neg(a);
                self.weak_next(na)
            }
            Node::WeakNext(a) => {
                let na = self.neg(a);
                self.next(na)
            }
            Node::Until(a, b) => {
                let (na, nb) = (self.neg(a), self.neg(b));
                self.release(na, nb)
            }
            Node::Release(a, b) => {
                let (na, nb) = (self.neg(a), self.neg(b));
                self.until(na, nb)
            }
            Node::Eventually(a) => {
                let na = self.neg(a);
                self.always(na)
            }
            Node::Always(a) => {
                let na = self.neg(a);
                self.eventually(na)
            }
        };
        self.negations.insert(id, n);
        self.negations.insert(n, id);
        n
    }

    /// The NNF of `f` (of `not f` when `positive` is false). The parser bounds the
    /// depth of `f`, so the recursion is bounded.
    pub fn add_formula(&mut self, f: &Formula, positive: bool) -> FormulaId {
        match f {
            Formula::True if positive => Arena::TRUE,
            Formula::True => Arena::FALSE,
            Formula::False if positive => Arena::FALSE,
            Formula::False => Arena::TRUE,
            Formula::Ap { index, .. } => self.lit(*index as u8, positive),
            Formula::Not(a) => self.add_formula(a, !positive),
            Formula::And(a, b) | Formula::Or(a, b) => {
                let x = self.add_formula(a, positive);
                let y = self.add_formula(b, positive);
                if matches!(f, Formula::And(..)) == positive {
                    self.and(vec![x, y])
                } else {
                    self.or(vec![x, y])
                }
            }
            Formula::Implies(a, b) => {
                // a => b  ==  not a or b;  not (a => b)  ==  a and not b.
                let x = self.add_formula(a, !positive);
                let y = self.add_formula(b, positive);
                if positive {
                    self.or(vec![x, y])
                } else {
                    self.and(vec![x, y])
                }
            }
            Formula::Next(a) => {
                let x = self.add_formula(a, positive);
                if positive {
                    self.next(x)
                } else {
                    self.weak_next(x)
                }
            }
            Formula::Eventually(a) => {
                let x = self.add_formula(a, positive);
                if positive {
                    self.eventually(x)
                } else {
                    self.always(x)
                }
            }
            Formula::Globally(a) => {
                let x = self.add_formula(a, positive);
                if positive {
                    self.always(x)
                } else {
                    self.eventually(x)
                }
            }
            Formula::Until(a, b) => {
                let x = self.add_formula(a, positive);
                let y = self.add_formula(b, positive);
                if positive {
                    self.until(x, y)
                } else {
                    self.release(x, y)
                }
            }
        }
    }
}
