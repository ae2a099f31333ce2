//! Satisfiability of NNF formulas over infinite words.
//!
//! A tableau builds a transition-based generalised Büchi automaton on the fly:
//! a state is a set of formulas that must all hold (a conjunction); expanding it
//! gives its transitions, each with the formulas required from the next state and
//! the eventualities (`U`, `F`) it *postpones* (keeps pending without fulfilling
//! them). The formula is satisfiable iff a strongly connected component reachable
//! from the initial state has an internal edge and, for every eventuality, some
//! internal edge that does not postpone it: the intersection of the postponed sets
//! of its internal edges is empty. Literal consistency is checked during
//! expansion, so any such cycle spells a model.

use std::collections::HashMap;

use crate::arena::{Arena, FormulaId, Node};
use crate::error::VerifierError;

/// Most APs for which [`Sat::constant_model`] enumerates valuations.
const CONSTANT_MODEL_MAX_APS: u32 = 12;
/// The same for each tableau node.
const NODE_CONSTANT_MODEL_MAX_APS: u32 = 8;

/// The APs `id` mentions, as a bit set, memoised in `memo`.
fn aps_of(arena: &Arena, id: FormulaId, memo: &mut HashMap<FormulaId, u64>) -> u64 {
    if let Some(&m) = memo.get(&id) {
        return m;
    }
    let m = match arena.node(id) {
        Node::True | Node::False => 0,
        &Node::Lit { ap, .. } => 1 << ap,
        Node::And(cs) | Node::Or(cs) => cs.iter().fold(0, |acc, &c| acc | aps_of(arena, c, memo)),
        &Node::Next(a) | &Node::WeakNext(a) | &Node::Eventually(a) | &Node::Always(a) => {
            aps_of(arena, a, memo)
        }
        &Node::Until(a, b) | &Node::Release(a, b) => {
            aps_of(arena, a, memo) | aps_of(arena, b, memo)
        }
    };
    memo.insert(id, m);
    m
}

/// Truth of `id` on the constant word `v v v …`: every suffix is the same word,
/// so each temporal operator collapses onto its operand (`X a`, `F a`, `G a` are
/// `a`; `a U b` and `a R b` are `b`).
fn holds_on_constant_word(arena: &Arena, id: FormulaId, v: u64) -> bool {
    match arena.node(id) {
        Node::True => true,
        Node::False => false,
        &Node::Lit { ap, pos } => ((v >> ap) & 1 == 1) == pos,
        Node::And(cs) => cs.iter().all(|&c| holds_on_constant_word(arena, c, v)),
        Node::Or(cs) => cs.iter().any(|&c| holds_on_constant_word(arena, c, v)),
        &Node::Next(a) | &Node::WeakNext(a) | &Node::Eventually(a) | &Node::Always(a) => {
            holds_on_constant_word(arena, a, v)
        }
        &Node::Until(_, b) | &Node::Release(_, b) => holds_on_constant_word(arena, b, v),
    }
}

/// One transition of the tableau.
struct Edge {
    to: usize,
    /// Eventualities kept pending on this edge (sorted).
    postponed: Vec<FormulaId>,
}

/// A partial expansion branch.
#[derive(Clone, Default)]
struct Branch {
    todo: Vec<FormulaId>,
    done: Vec<FormulaId>,
    pos: u64,
    neg: u64,
    next: Vec<FormulaId>,
    postponed: Vec<FormulaId>,
}

/// Satisfiability checker with a memo per formula.
///
/// The tableau graph is shared by all queries: a node's transitions depend only
/// on the node, so nodes of earlier queries never reach nodes added later and
/// their SCCs and verdicts stay valid. A query explores only its new nodes.
pub(crate) struct Sat {
    max_nodes: usize,
    memo: HashMap<FormulaId, bool>,
    aps: HashMap<FormulaId, u64>,
    ids: HashMap<Vec<FormulaId>, usize>,
    nodes: Vec<Vec<FormulaId>>,
    edges: Vec<Vec<Edge>>,
    /// Per node: whether some accepting run starts there.
    nonempty: Vec<bool>,
}

impl Sat {
    pub fn new(max_nodes: usize) -> Sat {
        Sat {
            max_nodes,
            memo: HashMap::new(),
            aps: HashMap::new(),
            ids: HashMap::new(),
            nodes: Vec::new(),
            edges: Vec::new(),
            nonempty: Vec::new(),
        }
    }

    /// Whether some infinite word satisfies `root`.
    ///
    /// A disjunction is satisfiable iff one operand is; a conjunction whose
    /// operands split into groups over disjoint APs iff every group is (models over
    /// disjoint APs combine). Only what is left goes to the tableau, which keeps
    /// conjunctions of independent properties from multiplying tableau states.
    pub fn satisfiable(
        &mut self,
        arena: &mut Arena,
        root: FormulaId,
    ) -> Result<bool, VerifierError> {
        if root == Arena::TRUE {
            return Ok(true);
        }
        if root == Arena::FALSE {
            return Ok(false);
        }
        if let Some(&s) = self.memo.get(&root) {
            return Ok(s);
        }
        let s = match arena.node(root).clone() {
            Node::Or(cs) => {
                let mut any = false;
                for c in cs {
                    if self.satisfiable(arena, c)? {
                        any = true;
                        break;
                    }
                }
                any
            }
            Node::And(cs) => {
                let groups = self.independent_groups(arena, &cs);
                if groups.len() > 1 {
                    let mut all = true;
                    for g in groups {
                        let f = arena.and(g);
                        if !self.satisfiable(arena, f)? {
                            all = false;
                            break;
                        }
                    }
                    all
                } else {
                    self.constant_model(arena, root) || self.check(arena, root)?
                }
            }
            _ => self.constant_model(arena, root) || self.check(arena, root)?,
        };
        self.memo.insert(root, s);
        Ok(s)
    }

    /// Whether some constant word `v v v …` satisfies `root`, trying every
    /// valuation of its APs (when there are at most [`CONSTANT_MODEL_MAX_APS`]).
    /// A cheap sufficient test that spares the tableau most satisfiable queries.
    fn constant_model(&mut self, arena: &Arena, root: FormulaId) -> bool {
        let mask = self.aps(arena, root);
        if mask.count_ones() > CONSTANT_MODEL_MAX_APS {
            return false;
        }
        let mut v = 0u64;
        loop {
            if holds_on_constant_word(arena, root, v) {
                return true;
            }
            v = v.wrapping_sub(mask) & mask;
            if v == 0 {
                return false;
            }
        }
    }

    /// [`Sat::constant_model`] of the conjunction of tableau node `i` (for at
    /// most [`NODE_CONSTANT_MODEL_MAX_APS`] APs, as it runs once per node).
    fn set_has_constant_model(&mut self, arena: &Arena, i: usize) -> bool {
        let set = &self.nodes[i];
        let mut mask = 0;
        for &f in set {
            if let Some(&m) = self.aps.get(&f) {
                mask |= m;
            } else {
                let m = aps_of(arena, f, &mut self.aps);
                mask |= m;
            }
        }
        if mask.count_ones() > NODE_CONSTANT_MODEL_MAX_APS {
            return false;
        }
        let mut v = 0u64;
        loop {
            if set.iter().all(|&f| holds_on_constant_word(arena, f, v)) {
                return true;
            }
            v = v.wrapping_sub(mask) & mask;
            if v == 0 {
                return false;
            }
        }
    }

    /// The APs `id` mentions, as a bit set.
    fn aps(&mut self, arena: &Arena, id: FormulaId) -> u64 {
        aps_of(arena, id, &mut self.aps)
    }

    /// Operands grouped so that groups share no AP.
    fn independent_groups(&mut self, arena: &Arena, ops: &[FormulaId]) -> Vec<Vec<FormulaId>> {
        let mut groups: Vec<(u64, Vec<FormulaId>)> = Vec::new();
        for &op in ops {
            let mut mask = self.aps(arena, op);
            let mut members = vec![op];
            if mask != 0 {
                let mut i = 0;
                while i < groups.len() {
                    if groups[i].0 & mask != 0 {
                        let (m, g) = groups.swap_remove(i);
                        mask |= m;
                        members.extend(g);
                    } else {
                        i += 1;
                    }
                }
            }
            groups.push((mask, members));
        }
        groups.into_iter().map(|(_, g)| g).collect()
    }

    fn check(&mut self, arena: &Arena, root: FormulaId) -> Result<bool, VerifierError> {
        let key = vec![root];
        if let Some(&n) = self.ids.get(&key) {
            return Ok(self.nonempty[n]);
        }
        let start = self.nodes.len();
        self.ids.insert(key.clone(), start);
        self.nodes.push(key);
        self.nonempty.push(false);
        let mut edge_count = 0usize;
        let mut i = start;
        while i < self.nodes.len() {
            // A node's language is the models of the conjunction of its formulas:
            // one with a constant model is nonempty without exploring further.
            if i > start && self.set_has_constant_model(arena, i) {
                self.nonempty[i] = true;
                self.edges.push(Vec::new());
                i += 1;
                continue;
            }
            let mut out = Vec::new();
            for (next, postponed) in expand(arena, &self.nodes[i]) {
                let to = match self.ids.get(&next) {
                    Some(&t) => t,
                    None => {
                        let t = self.nodes.len();
                        self.ids.insert(next.clone(), t);
                        self.nodes.push(next);
                        self.nonempty.push(false);
                        t
                    }
                };
                out.push(Edge { to, postponed });
            }
            edge_count += out.len();
            self.edges.push(out);
            if self.nodes.len() - start > self.max_nodes || edge_count > self.max_nodes * 8 {
                // Forget this query's nodes so the shared graph stays complete.
                for n in self.nodes.drain(start..) {
                    self.ids.remove(&n);
                }
                self.edges.truncate(start);
                self.nonempty.truncate(start);
                return Err(VerifierError::TooComplex {
                    what: "states of the satisfiability tableau",
                    limit: self.max_nodes,
                });
            }
            i += 1;
        }
        mark_nonempty(&self.edges, start, &mut self.nonempty);
        Ok(self.nonempty[start])
    }
}

/// All transitions of the state `set`: (formulas required next, postponed eventualities).
fn expand(arena: &Arena, set: &[FormulaId]) -> Vec<(Vec<FormulaId>, Vec<FormulaId>)> {
    let mut out = Vec::new();
    let mut stack = vec![Branch {
        todo: set.to_vec(),
        ..Branch::default()
    }];
    'branches: while let Some(mut b) = stack.pop() {
        while let Some(id) = b.todo.pop() {
            if b.done.contains(&id) {
                continue;
            }
            b.done.push(id);
            match arena.node(id) {
                Node::True => {}
                Node::False => continue 'branches,
                &Node::Lit { ap, pos } => {
                    let bit = 1u64 << ap;
                    if pos {
                        b.pos |= bit;
                    } else {
                        b.neg |= bit;
                    }
                    if b.pos & b.neg != 0 {
                        continue 'branches;
                    }
                }
                Node::And(cs) => b.todo.extend_from_slice(cs),
                Node::Or(cs) => {
                    for &c in &cs[1..] {
                        let mut alt = b.clone();
                        alt.todo.push(c);
                        stack.push(alt);
                    }
                    b.todo.push(cs[0]);
                }
                &Node::Next(a) | &Node::WeakNext(a) => b.next.push(a),
                &Node::Until(a, c) => {
                    let mut wait = b.clone();
                    wait.todo.push(a);
                    wait.next.push(id);
                    wait.postponed.push(id);
                    stack.push(wait);
                    b.todo.push(c);
                }
                &Node::Release(a, c) => {
                    let mut wait = b.clone();
                    wait.todo.push(c);
                    wait.next.push(id);
                    stack.push(wait);
                    b.todo.push(a);
                    b.todo.push(c);
                }
                &Node::Eventually(a) => {
                    let mut wait = b.clone();
                    wait.next.push(id);
                    wait.postponed.push(id);
                    stack.push(wait);
                    b.todo.push(a);
                }
                &Node::Always(a) => {
                    b.todo.push(a);
                    b.next.push(id);
                }
            }
        }
        b.next.sort_unstable();
        b.next.dedup();
        b.postponed.sort_unstable();
        b.postponed.dedup();
        out.push((b.next, b.postponed));
    }
    out
}

/// Sets `nonempty` for the nodes `start..` (those of earlier queries are known).
/// A node is nonempty iff its SCC has an internal edge and no eventuality
/// postponed on all internal edges, or it has an edge to a nonempty node. Tarjan
/// numbers SCCs in reverse topological order, so successors are decided first.
fn mark_nonempty(edges: &[Vec<Edge>], start: usize, nonempty: &mut [bool]) {
    let comp = tarjan(edges, start);
    let n_comp = comp.iter().copied().max().map_or(0, |m| m + 1);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); n_comp];
    for (i, &c) in comp.iter().enumerate() {
        members[c].push(start + i);
    }
    for (c, nodes) in members.iter().enumerate() {
        // The intersection of postponed sets of internal edges (None: no internal edge).
        let mut inter: Option<Vec<FormulaId>> = None;
        let mut reaches = false;
        for &u in nodes {
            for e in &edges[u] {
                if e.to >= start && comp[e.to - start] == c {
                    inter = Some(match inter.take() {
                        None => e.postponed.clone(),
                        Some(cur) => cur
                            .into_iter()
                            .filter(|x| e.postponed.binary_search(x).is_ok())
                            .collect(),
                    });
                } else {
                    reaches |= nonempty[e.to];
                }
            }
        }
        let accepting = reaches || matches!(inter, Some(v) if v.is_empty());
        for &u in nodes {
            // Nodes decided by a constant model keep their `true`.
            nonempty[u] |= accepting;
        }
    }
}

/// Strongly connected components (iterative Tarjan) of the nodes `start..`,
/// ignoring edges to earlier nodes; returns the component of node `start + i` at
/// index `i`, numbered in the order components complete.
fn tarjan(edges: &[Vec<Edge>], start: usize) -> Vec<usize> {
    let n = edges.len() - start;
    const UNSEEN: usize = usize::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![UNSEEN; n];
    let mut stack = Vec::new();
    let mut next_index = 0;
    let mut next_comp = 0;
    for root in 0..n {
        if index[root] != UNSEEN {
            continue;
        }
        // Call stack of (local node, next edge to look at).
        let mut calls = vec![(root, 0usize)];
        index[root] = next_index;
        low[root] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&(v, ei)) = calls.last() {
            if ei < edges[start + v].len() {
                let to = edges[start + v][ei].to;
                if let Some(top) = calls.last_mut() {
                    top.1 += 1;
                }
                if to < start {
                    continue;
                }
                let w = to - start;
                if index[w] == UNSEEN {
                    index[w] = next_index;
                    low[w] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    calls.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                calls.pop();
                if let Some(&(parent, _)) = calls.last() {
                    low[parent] = low[parent].min(low[v]);
                }
                if low[v] == index[v] {
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp[w] = next_comp;
                        if w == v {
                            break;
                        }
                    }
                    next_comp += 1;
                }
            }
        }
    }
    comp
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse, ApRegistry, Formula};

    fn nnf(arena: &mut Arena, src: &str) -> FormulaId {
        let reg = ApRegistry::new(["a", "b", "c"]).unwrap();
        arena.add_formula(&parse(src, &reg).unwrap(), true)
    }

    /// The tableau alone (no shortcut) on formulas of known satisfiability.
    #[test]
    fn tableau_alone_decides_known_formulas() {
        let cases = [
            ("(G F a) and (G F not a)", true),
            ("(G (a => X not a)) and (G (not a => X a))", true),
            (
                "(G (a => X not a)) and (G (not a => X a)) and G F (a and X a)",
                false,
            ),
            ("(F G a) and (G F not a)", false),
            ("(a U b) and G not b", false),
            ("(G (a => X a)) and a and F not a", false),
            ("not a and X a and X X not a and G F (a and b)", true),
            ("(G (a => F b)) and (G F a) and (G (b => X not b))", true),
            ("(G (not ((not a) U (not b)))) and F not b", false),
            ("(not (a U b)) and F b", true),
        ];
        for (src, sat) in cases {
            let mut arena = Arena::new();
            let f = nnf(&mut arena, src);
            let mut s = Sat::new(100_000);
            assert_eq!(s.check(&arena, f).unwrap(), sat, "{src}");
        }
    }

    /// Random formula over a, b, c from a seeded generator.
    fn random_formula(seed: &mut u64, depth: u32) -> Formula {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        let r = *seed;
        let b = |f: Formula| Box::new(f);
        if depth == 0 || r % 7 == 0 {
            let i = (r >> 8) as usize % 3;
            return Formula::Ap {
                index: i,
                name: ["a", "b", "c"][i].to_string(),
            };
        }
        let x = random_formula(seed, depth - 1);
        match (r >> 16) % 8 {
            0 => Formula::Not(b(x)),
            1 => Formula::Next(b(x)),
            2 => Formula::Eventually(b(x)),
            3 => Formula::Globally(b(x)),
            k => {
                let y = random_formula(seed, depth - 1);
                match k {
                    4 => Formula::And(b(x), b(y)),
                    5 => Formula::Or(b(x), b(y)),
                    6 => Formula::Implies(b(x), b(y)),
                    _ => Formula::Until(b(x), b(y)),
                }
            }
        }
    }

    /// Whenever a constant word is a model (an independent, obviously sound test),
    /// the tableau alone must find the formula satisfiable; and the shared tableau
    /// graph must answer as a fresh one does.
    #[test]
    fn tableau_agrees_with_constant_models_and_fresh_graphs() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut arena = Arena::new();
        let mut shared = Sat::new(100_000);
        let mut constant_sat = 0;
        for _ in 0..3000 {
            let f = random_formula(&mut seed, 5);
            for id in [arena.add_formula(&f, true), arena.add_formula(&f, false)] {
                let fresh = match Sat::new(100_000).check(&arena, id) {
                    Ok(x) => x,
                    Err(e) => panic!("{f}: {e}"),
                };
                assert_eq!(shared.check(&arena, id).unwrap(), fresh, "{f}");
                if Sat::new(100_000).constant_model(&arena, id) {
                    constant_sat += 1;
                    assert!(fresh, "constant model but tableau says unsat: {f}");
                }
            }
        }
        assert!(constant_sat > 1000);
    }
}
