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
pub(crate) struct Sat {
    max_nodes: usize,
    memo: HashMap<FormulaId, bool>,
    aps: HashMap<FormulaId, u64>,
}

impl Sat {
    pub fn new(max_nodes: usize) -> Sat {
        Sat {
            max_nodes,
            memo: HashMap::new(),
            aps: HashMap::new(),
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
                    self.check(arena, root)?
                }
            }
            _ => self.check(arena, root)?,
        };
        self.memo.insert(root, s);
        Ok(s)
    }

    /// The APs `id` mentions, as a bit set.
    fn aps(&mut self, arena: &Arena, id: FormulaId) -> u64 {
        if let Some(&m) = self.aps.get(&id) {
            return m;
        }
        let m = match arena.node(id) {
            Node::True | Node::False => 0,
            &Node::Lit { ap, .. } => 1 << ap,
            Node::And(cs) | Node::Or(cs) => {
                let cs = cs.clone();
                cs.iter().fold(0, |acc, &c| acc | self.aps(arena, c))
            }
            &Node::Next(a) | &Node::WeakNext(a) | &Node::Eventually(a) | &Node::Always(a) => {
                self.aps(arena, a)
            }
            &Node::Until(a, b) | &Node::Release(a, b) => self.aps(arena, a) | self.aps(arena, b),
        };
        self.aps.insert(id, m);
        m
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

    fn check(&self, arena: &Arena, root: FormulaId) -> Result<bool, VerifierError> {
        let mut ids: HashMap<Vec<FormulaId>, usize> = HashMap::new();
        let mut states: Vec<Vec<FormulaId>> = vec![vec![root]];
        ids.insert(vec![root], 0);
        let mut edges: Vec<Vec<Edge>> = Vec::new();
        let mut edge_count = 0usize;
        let mut i = 0;
        while i < states.len() {
            let mut out = Vec::new();
            for (next, postponed) in expand(arena, &states[i]) {
                let to = match ids.get(&next) {
                    Some(&t) => t,
                    None => {
                        let t = states.len();
                        ids.insert(next.clone(), t);
                        states.push(next);
                        t
                    }
                };
                out.push(Edge { to, postponed });
            }
            edge_count += out.len();
            if states.len() > self.max_nodes || edge_count > self.max_nodes * 8 {
                return Err(VerifierError::TooComplex {
                    what: "states of the satisfiability tableau",
                    limit: self.max_nodes,
                });
            }
            edges.push(out);
            i += 1;
        }
        Ok(has_accepting_scc(&edges))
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

/// Whether some SCC of the graph (all nodes are reachable from node 0) has an
/// internal edge and no eventuality postponed on all of its internal edges.
fn has_accepting_scc(edges: &[Vec<Edge>]) -> bool {
    let comp = tarjan(edges);
    let n_comp = comp.iter().copied().max().map_or(0, |m| m + 1);
    // Per component: the intersection of postponed sets so far (None: no edge yet).
    let mut inter: Vec<Option<Vec<FormulaId>>> = vec![None; n_comp];
    for (from, out) in edges.iter().enumerate() {
        for e in out {
            if comp[from] != comp[e.to] {
                continue;
            }
            let slot = &mut inter[comp[from]];
            *slot = Some(match slot.take() {
                None => e.postponed.clone(),
                Some(cur) => cur
                    .into_iter()
                    .filter(|x| e.postponed.binary_search(x).is_ok())
                    .collect(),
            });
        }
    }
    inter.iter().any(|s| matches!(s, Some(v) if v.is_empty()))
}

/// Strongly connected components (iterative Tarjan); returns the component of each node.
fn tarjan(edges: &[Vec<Edge>]) -> Vec<usize> {
    let n = edges.len();
    const UNSEEN: usize = usize::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![UNSEEN; n];
    let mut stack = Vec::new();
    let mut next_index = 0;
    let mut next_comp = 0;
    for start in 0..n {
        if index[start] != UNSEEN {
            continue;
        }
        // Call stack of (node, next edge to look at).
        let mut calls = vec![(start, 0usize)];
        index[start] = next_index;
        low[start] = next_index;
        next_index += 1;
        stack.push(start);
        on_stack[start] = true;
        while let Some(&(v, ei)) = calls.last() {
            if ei < edges[v].len() {
                let w = edges[v][ei].to;
                if let Some(top) = calls.last_mut() {
                    top.1 += 1;
                }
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
