//! Monte Carlo tree search over options (docs/architecture.md, "Backends"): [`Mcts`].
//!
//! The tree is over *options*, rooted at the current state. A node is a sequence of
//! options from the root (the search is open loop); its edges are the options. An
//! edge runs that option's low-level policy on a copy of the world until the option
//! terminates, with [`execute_option`] — the one definition of an option execution
//! and of its high-level reward ([`wisemove_options::execute`]: progress, time, and
//! the verdicts of the traffic rules and of the options' additional LTL, and
//! collisions) — so the planner values options exactly as episodes and DQN do.
//!
//! One iteration (simulation):
//! 1. copy the root world and re-seed the copy from the planner's own generator
//!    ([`wisemove_worlds::World::reseed`]), so the search never sees the real
//!    world's future random draws (arrivals, the drivers' noise and traits) nor the
//!    other drivers' hidden intentions;
//! 2. descend from the root: at each node, among the options available *on the
//!    simulated state* ([`Hierarchy::available`]; an option whose precondition is
//!    violated is never expanded), pick by PUCT
//!    `Q(a) + c · P(a) · √N / (1 + n(a))` (`c` = [`MctsParams::exploration`], `N` the
//!    node's visits, `n(a)` the edge's, `Q(a)` the edge's mean discounted return, 0
//!    while unvisited; ties go to the larger prior, then to the option order), and
//!    execute it;
//! 3. stop when the episode is over, at [`MctsParams::max_depth`] options, or after
//!    the first execution of a new edge, which creates a node; the leaf's value is
//!    the high-level policy's [`HighLevelPolicy::value`] on the state reached, or,
//!    when it has none (programmed policies), a *rollout*: the high-level policy's
//!    `choose` runs options on the copy until the episode ends or the depth budget
//!    (`max_depth` options for the whole path) is spent, and its discounted reward
//!    is the value; an episode already over, or a spent budget without a value
//!    estimate, is worth 0;
//! 4. back up: the return of an edge at depth `d` is its reward plus `γ` times the
//!    return below it (`γ` = [`MctsParams::gamma`], one discount per option, whatever
//!    its duration: the per-step time cost is already in the reward).
//!
//! The prior `P` at a node is the high-level policy's [`HighLevelPolicy::prior`] on
//! the state where the node was created, mixed with a uniform prior over the
//! hierarchy's options: `(1 − ε) · prior + ε / options` (`ε` =
//! [`MctsParams::prior_epsilon`]). A programmed policy's prior is one-hot on its
//! `choose`; the mixture lets the search visit the other options too.
//!
//! The decision is the most visited root option (ties: the larger mean return, then
//! the larger prior, then the option order). With zero iterations there is no
//! search: the decision is the high-level policy's `choose`. A state with a single
//! available option is decided without search.
//!
//! The planner is deterministic for a seed: [`Mcts::start_episode`] (or
//! [`Mcts::seed`]) seeds its generator from the episode's seed, so an evaluation's results do not depend on the number of threads. Its
//! node arena is allocated once (for `iterations + 1` nodes) and reused by every
//! decision; the inner loop allocates only what a world copy and an option start
//! allocate (their monitors' state).
//!
//! [`HighLevelPolicy::value`]: wisemove_options::policy::HighLevelPolicy::value
//! [`HighLevelPolicy::prior`]: wisemove_options::policy::HighLevelPolicy::prior

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wisemove_options::hierarchy::Decide;
use wisemove_options::{
    execute_option, Hierarchy, HierarchyError, MctsParams, OptionKind, OptionMask, OPTION_COUNT,
};
use wisemove_worlds::trace::Decision;
use wisemove_worlds::{PredictionModel, World};

use crate::prediction::Predictor;

/// Checks every field of `params`; the error names the field.
pub fn check_params(params: &MctsParams) -> Result<(), MctsError> {
    let bad = |field: &'static str, message: String| Err(MctsError { field, message });
    // The node arena holds `iterations + 1` nodes, allocated up front: refuse a
    // budget whose arena the machine cannot hold (see `wisemove_host::memory`).
    let arena = (f64::from(params.iterations) + 1.0) * std::mem::size_of::<Node>() as f64;
    let budget = wisemove_host::memory::memory_budget();
    if arena > budget as f64 {
        return bad(
            "iterations",
            format!(
                "{} iterations need about {} for the search tree, more than this machine \
                 can give one run ({}, half the memory available)",
                params.iterations,
                wisemove_host::memory::human_bytes(arena),
                wisemove_host::memory::human_bytes(budget as f64)
            ),
        );
    }
    if params.max_depth == 0 {
        return bad("max_depth", "must be at least 1".into());
    }
    if !(params.exploration.is_finite() && params.exploration >= 0.0) {
        return bad(
            "exploration",
            format!("must be finite and ≥ 0, got {}", params.exploration),
        );
    }
    if !(params.gamma > 0.0 && params.gamma <= 1.0) {
        return bad("gamma", format!("must be in (0, 1], got {}", params.gamma));
    }
    if !(0.0..=1.0).contains(&params.prior_epsilon) {
        return bad(
            "prior_epsilon",
            format!("must be in [0, 1], got {}", params.prior_epsilon),
        );
    }
    Ok(())
}

/// An unusable planner parameter.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("planner.{field}: {message}")]
pub struct MctsError {
    /// The field.
    pub field: &'static str,
    /// What is wrong with it.
    pub message: String,
}

/// What one search found at the root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchResult {
    /// The option to run next.
    pub chosen: OptionKind,
    /// The options available at the root.
    pub available: OptionMask,
    /// Root visits per option (index order).
    pub visits: [u32; OPTION_COUNT],
    /// Mean discounted return per root option (0 where unvisited).
    pub q: [f64; OPTION_COUNT],
    /// The mixed prior at the root.
    pub prior: [f32; OPTION_COUNT],
    /// The prediction model the simulations ran on.
    pub model: PredictionModel,
}

impl SearchResult {
    /// The trace's record of it: the chosen option, the visit count of every
    /// available root option and the prediction model searched with.
    pub fn decision(&self) -> Decision {
        Decision {
            chosen: self.chosen.name().to_string(),
            visits: self
                .available
                .iter()
                .map(|k| (k.name().to_string(), self.visits[k.index()]))
                .collect(),
            model: Some(self.model),
            shield: None,
        }
    }
}

/// Counters of the last search, to check the budget and the arena.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// Simulations run.
    pub iterations: u32,
    /// Option executions (tree edges and rollouts).
    pub executions: u32,
    /// Nodes in the tree (root included).
    pub nodes: u32,
    /// The arena's capacity, nodes (constant across decisions).
    pub arena_capacity: usize,
}

/// No child yet.
const NO_CHILD: u32 = u32::MAX;

/// A node of the tree: its prior and the statistics of its edges.
#[derive(Clone, Copy, Debug)]
struct Node {
    /// Visits of the node (sum of its edges' visits).
    visits: u32,
    /// Mixed prior per option.
    prior: [f32; OPTION_COUNT],
    /// Visits per edge.
    n: [u32; OPTION_COUNT],
    /// Sum of the discounted returns per edge.
    w: [f64; OPTION_COUNT],
    /// Child node per edge, [`NO_CHILD`] until the edge is first run.
    child: [u32; OPTION_COUNT],
}

impl Node {
    fn new(prior: [f32; OPTION_COUNT]) -> Node {
        Node {
            visits: 0,
            prior,
            n: [0; OPTION_COUNT],
            w: [0.0; OPTION_COUNT],
            child: [NO_CHILD; OPTION_COUNT],
        }
    }

    fn q(&self, i: usize) -> f64 {
        if self.n[i] == 0 {
            0.0
        } else {
            self.w[i] / f64::from(self.n[i])
        }
    }
}

/// Monte Carlo tree search over options; a [`Decide`]r for
/// [`wisemove_options::run_hierarchy_episode_with`]. See the module docs.
#[derive(Clone, Debug)]
pub struct Mcts {
    params: MctsParams,
    rng: ChaCha8Rng,
    /// The node arena; cleared, never shrunk, by each search.
    nodes: Vec<Node>,
    /// The edges of the current simulation: (node, option index, reward).
    path: Vec<(u32, usize, f64)>,
    stats: SearchStats,
    /// The world copies the simulations run on.
    predictor: Predictor,
}

/// The planner's believed scenario (none: the world's default), or what is wrong
/// with its `believed_scenario` setting.
fn believed(params: &MctsParams) -> Result<Option<&wisemove_worlds::Scenario>, MctsError> {
    wisemove_options::config::belief_of(params.model, params.believed_scenario.as_ref()).map_err(
        |message| MctsError {
            field: "believed_scenario",
            message,
        },
    )
}

impl Mcts {
    /// Every check [`Mcts::new`] makes of `params` (ranges, the search tree's
    /// memory, the believed scenario), without building the search.
    pub fn check_settings(params: &MctsParams) -> Result<(), MctsError> {
        check_params(params)?;
        believed(params)?;
        Ok(())
    }

    /// A planner with `params` (checked by [`check_params`]), seeded for episode
    /// seed 0.
    pub fn new(params: MctsParams) -> Result<Mcts, MctsError> {
        check_params(&params)?;
        let predictor = Predictor::new(params.model, believed(&params)?.cloned());
        let nodes = Vec::with_capacity(params.iterations as usize + 1);
        let path = Vec::with_capacity(params.max_depth as usize);
        let mut mcts = Mcts {
            predictor,
            params,
            rng: ChaCha8Rng::seed_from_u64(0),
            nodes,
            path,
            stats: SearchStats::default(),
        };
        mcts.seed(0);
        Ok(mcts)
    }

    /// Its parameters.
    pub fn params(&self) -> &MctsParams {
        &self.params
    }

    /// Seeds the planner's generator from the episode's `seed`.
    pub fn seed(&mut self, seed: u64) {
        let key = splitmix64(splitmix64(seed));
        self.rng = ChaCha8Rng::seed_from_u64(key);
    }

    /// The world copies its simulations run on.
    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    /// Counters of the last search.
    pub fn stats(&self) -> SearchStats {
        self.stats
    }

    /// Searches from `root` (which is not changed) over the `available` options
    /// (non-empty, as [`Hierarchy::available`] gives them) and returns the option to
    /// run next with the root statistics. Errors when a policy fails (a NaN action,
    /// a non-finite value estimate) or `available` is empty.
    pub fn search(
        &mut self,
        hierarchy: &Hierarchy,
        root: &World,
        available: OptionMask,
    ) -> Result<SearchResult, HierarchyError> {
        if available.is_empty() {
            return Err(HierarchyError::NoOption {
                step: root.step_count(),
            });
        }
        let options = hierarchy.options();
        let obs = root.observation().as_slice();
        let root_prior = mixed_prior(
            hierarchy.high.prior(root, available, obs),
            options,
            self.params.prior_epsilon,
        );
        self.nodes.clear();
        self.nodes.push(Node::new(root_prior));
        self.stats = SearchStats {
            nodes: 1,
            ..SearchStats::default()
        };
        let iterations = if available.len() == 1 {
            0
        } else {
            self.params.iterations
        };
        let chosen_by_policy = (iterations == 0)
            .then(|| hierarchy.high.choose(root, available, obs))
            .filter(|k| available.contains(*k));
        for _ in 0..iterations {
            self.simulate(hierarchy, root, available)?;
        }
        self.stats.nodes = self.nodes.len() as u32;
        self.stats.arena_capacity = self.nodes.capacity();
        let r = &self.nodes[0];
        let mut visits = [0; OPTION_COUNT];
        let mut q = [0.0; OPTION_COUNT];
        for k in available.iter() {
            visits[k.index()] = r.n[k.index()];
            q[k.index()] = r.q(k.index());
        }
        // the most visited option, then the best mean return, then the largest prior
        let most_visited =
            || available.best_by(|k| (r.n[k.index()], r.q(k.index()), r.prior[k.index()]));
        let chosen = chosen_by_policy
            .or_else(most_visited)
            .ok_or(HierarchyError::NoOption {
                step: root.step_count(),
            })?;
        Ok(SearchResult {
            chosen,
            available,
            visits,
            q,
            prior: root_prior,
            model: self.predictor.model(),
        })
    }

    /// One simulation from a fresh, re-seeded copy of `root`.
    fn simulate(
        &mut self,
        hierarchy: &Hierarchy,
        root: &World,
        root_available: OptionMask,
    ) -> Result<(), HierarchyError> {
        let mut world = self.predictor.copy(root, self.rng.next_u64());
        let p = &self.params;
        self.path.clear();
        self.stats.iterations += 1;
        let mut node = 0u32;
        let mut available = root_available;
        let leaf = loop {
            let i = select(&self.nodes[node as usize], available, p.exploration);
            let exec = execute_option(hierarchy, &mut world, OptionKind::ALL[i], |_, _| {})?;
            self.stats.executions += 1;
            self.path.push((node, i, exec.reward));
            let depth = self.path.len() as u32;
            if exec.episode_over {
                break 0.0;
            }
            available = hierarchy.available(&world);
            if available.is_empty() {
                break 0.0;
            }
            let obs = world.observation().as_slice();
            if depth >= p.max_depth {
                break leaf_value(hierarchy, &world, available)?.unwrap_or(0.0);
            }
            let child = self.nodes[node as usize].child[i];
            if child == NO_CHILD {
                let prior = mixed_prior(
                    hierarchy.high.prior(&world, available, obs),
                    hierarchy.options(),
                    p.prior_epsilon,
                );
                let id = self.nodes.len() as u32;
                self.nodes.push(Node::new(prior));
                self.nodes[node as usize].child[i] = id;
                break match leaf_value(hierarchy, &world, available)? {
                    Some(v) => v,
                    None => {
                        let (v, runs) =
                            rollout(hierarchy, &mut world, p.max_depth - depth, p.gamma)?;
                        self.stats.executions += runs;
                        v
                    }
                };
            }
            node = child;
        };
        let mut g = leaf;
        for &(node, i, reward) in self.path.iter().rev() {
            g = reward + self.params.gamma * g;
            let n = &mut self.nodes[node as usize];
            n.visits += 1;
            n.n[i] += 1;
            n.w[i] += g;
        }
        Ok(())
    }
}

impl Decide for Mcts {
    /// Seeds the planner from the episode's seed ([`Mcts::seed`]).
    fn start_episode(&mut self, seed: u64) {
        self.seed(seed);
    }

    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError> {
        let r = self.search(hierarchy, world, available)?;
        Ok((r.chosen, Some(r.decision())))
    }
}

/// The PUCT choice among the `available` options of `node` (see the module docs).
fn select(node: &Node, available: OptionMask, c: f64) -> usize {
    let sqrt_n = f64::from(node.visits).sqrt();
    let mut best = usize::MAX;
    let mut best_key = (f64::NEG_INFINITY, f32::NEG_INFINITY);
    for k in available.iter() {
        let i = k.index();
        let u = node.q(i) + c * f64::from(node.prior[i]) * sqrt_n / (1.0 + f64::from(node.n[i]));
        let key = (u, node.prior[i]);
        if best == usize::MAX || key > best_key {
            best = i;
            best_key = key;
        }
    }
    best
}

/// The high-level policy's value estimate on `world`, if it has one; a non-finite
/// estimate is an error.
fn leaf_value(
    hierarchy: &Hierarchy,
    world: &World,
    available: OptionMask,
) -> Result<Option<f64>, HierarchyError> {
    match hierarchy
        .high
        .value(world, available, world.observation().as_slice())
    {
        Some(v) if !v.is_finite() => Err(HierarchyError::NonFiniteValue {
            value: v,
            step: world.step_count(),
        }),
        v => Ok(v),
    }
}

/// Runs the high-level policy's choices on `world` for at most `budget` options
/// (or until the episode ends); returns their discounted reward and the number of
/// options run.
fn rollout(
    hierarchy: &Hierarchy,
    world: &mut World,
    budget: u32,
    gamma: f64,
) -> Result<(f64, u32), HierarchyError> {
    let (mut total, mut discount, mut runs) = (0.0, 1.0, 0);
    while runs < budget && !world.is_over() {
        let available = hierarchy.available(world);
        if available.is_empty() {
            break;
        }
        let kind = hierarchy
            .high
            .choose(world, available, world.observation().as_slice());
        if !available.contains(kind) {
            return Err(wisemove_options::NotAvailable(kind).into());
        }
        let exec = execute_option(hierarchy, world, kind, |_, _| {})?;
        total += discount * exec.reward;
        discount *= gamma;
        runs += 1;
    }
    Ok((total, runs))
}

/// `(1 − ε) · prior + ε / |options|` on the hierarchy's `options` (0 elsewhere); a
/// negative or non-finite prior entry counts as 0, and an all-zero prior as uniform.
fn mixed_prior(
    prior: [f32; OPTION_COUNT],
    options: OptionMask,
    epsilon: f64,
) -> [f32; OPTION_COUNT] {
    let mut p = [0.0f64; OPTION_COUNT];
    let mut sum = 0.0;
    for k in options.iter() {
        let v = f64::from(prior[k.index()]);
        if v.is_finite() && v > 0.0 {
            p[k.index()] = v;
            sum += v;
        }
    }
    let n = options.len().max(1) as f64;
    let mut out = [0.0f32; OPTION_COUNT];
    for k in options.iter() {
        let i = k.index();
        let base = if sum > 0.0 { p[i] / sum } else { 1.0 / n };
        out[i] = ((1.0 - epsilon) * base + epsilon / n) as f32;
    }
    out
}

/// The splitmix64 finaliser: decorrelates nearby seeds.
pub(crate) fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_iteration_budget_the_machine_cannot_hold_is_refused_before_allocating() {
        let params = MctsParams {
            iterations: u32::MAX,
            ..MctsParams::default()
        };
        let e = Mcts::new(params).unwrap_err();
        assert_eq!(e.field, "iterations");
        assert!(
            e.to_string()
                .starts_with("planner.iterations: 4294967295 iterations need"),
            "{e}"
        );
        assert!(Mcts::new(MctsParams::default()).is_ok());
    }

    #[test]
    fn the_prior_is_mixed_with_uniform_over_the_hierarchy_options() {
        let options = OptionMask::ALL;
        let mut one_hot = [0.0; OPTION_COUNT];
        one_hot[1] = 1.0;
        let p = mixed_prior(one_hot, options, 0.25);
        assert!((p[1] - 0.8).abs() < 1e-6);
        assert!((p[0] - 0.05).abs() < 1e-6);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let p = mixed_prior([f32::NAN; OPTION_COUNT], options, 0.25);
        assert!(p.iter().all(|&x| (x - 0.2).abs() < 1e-6));
    }

    #[test]
    fn puct_prefers_the_prior_first_and_the_better_value_later() {
        let mut prior = [0.0; OPTION_COUNT];
        prior[0] = 0.2;
        prior[2] = 0.8;
        let mut node = Node::new(prior);
        let avail: OptionMask = [OptionKind::ALL[0], OptionKind::ALL[2]]
            .into_iter()
            .collect();
        assert_eq!(select(&node, avail, 1.4), 2);
        node.visits = 50;
        node.n = [10, 0, 40, 0, 0];
        node.w = [10.0, 0.0, -400.0, 0.0, 0.0];
        assert_eq!(select(&node, avail, 1.4), 0);
    }

    #[test]
    fn parameters_are_checked_by_name() {
        let bad = MctsParams {
            gamma: 0.0,
            ..MctsParams::default()
        };
        assert_eq!(Mcts::new(bad).unwrap_err().field, "gamma");
        let bad = MctsParams {
            max_depth: 0,
            ..MctsParams::default()
        };
        assert!(Mcts::new(bad)
            .unwrap_err()
            .to_string()
            .contains("max_depth"));
    }
}
