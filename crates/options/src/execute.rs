//! One high-level step: run an option's low-level policy until the option ends
//! ([`execute_option`]), and the high-level reward of that step
//! ([`high_level_reward`]).
//!
//! This is the one definition of a high-level transition: episodes over options
//! ([`crate::hierarchy::run_hierarchy_episode`]), high-level learning (DQN in
//! `wisemove-experiments`, where one action is one option execution) and planning
//! (MCTS edges run on copies of the world) all call it, so they agree on what an
//! option does and what it is worth.
//!
//! The reward, with the weights of [`crate::params::HighLevelRewards`]:
//! `progress · Δx / half_length + time · steps`, plus on the step that ends the
//! episode `goal` (success), `collision`, `violation` (a traffic rule became FALSE
//! or the ego left the road) or `timeout`; plus `additional_ltl` when the option
//! ended because one of its additional-LTL properties became FALSE. Every term but
//! progress comes from a verdict (the world's rules, the option's properties) or a
//! collision.

use wisemove_worlds::{Action, OutcomeKind, World};

use crate::hierarchy::{Hierarchy, HierarchyError};
use crate::kind::OptionKind;
use crate::observation::{observe_into, OptionObs, OPTION_OBS_LEN};
use crate::params::HighLevelRewards;
use crate::run::{NotAvailable, RunningOption, Termination};

/// What one option execution did.
#[derive(Clone, Debug, PartialEq)]
pub struct OptionExecution {
    /// The option run.
    pub kind: OptionKind,
    /// Why it ended.
    pub termination: Termination,
    /// World steps it took (at least 1).
    pub steps: u32,
    /// The ego's x before and after, m.
    pub x_before: f64,
    /// The ego's x after, m.
    pub x_after: f64,
    /// The high-level reward of this execution ([`high_level_reward`]).
    pub reward: f64,
    /// The sum of the low-level rewards of its steps.
    pub low_level_return: f64,
    /// Whether the world's episode is over after it.
    pub episode_over: bool,
    /// The sum of its steps' costs ([`crate::run::OptionStep::cost`]).
    pub cost: f64,
    /// The traffic rules that became FALSE during it (bit i: the world's rule i;
    /// a rule fires at most once an episode, so the bits count them).
    pub rules_fired: u64,
    /// The option's additional properties that became FALSE during it (bit i:
    /// its property i; each fires at most once a run).
    pub additional_fired: u64,
}

/// Runs `kind` with the hierarchy's low-level policy from the world's current
/// state until the option terminates. `on_step(world_before, action)` is called
/// before each world step with the state and the (unclipped) action about to be
/// applied (a trace recorder uses it; pass `|_, _| {}` otherwise).
///
/// Errors when the option is not in the hierarchy or not available on this state
/// ([`NotAvailable`]), or a policy produced a NaN action.
pub fn execute_option(
    hierarchy: &Hierarchy,
    world: &mut World,
    kind: OptionKind,
    on_step: impl FnMut(&World, Action),
) -> Result<OptionExecution, HierarchyError> {
    execute_option_guarded(hierarchy, world, kind, |_, a| Ok(a), on_step)
}

/// [`execute_option`] with a `guard` that sees each action of the option's policy
/// before it is applied and returns the action to apply instead (an action shield;
/// `on_step` then sees the guarded action).
pub fn execute_option_guarded(
    hierarchy: &Hierarchy,
    world: &mut World,
    kind: OptionKind,
    guard: impl FnMut(&World, Action) -> Result<Action, HierarchyError>,
    on_step: impl FnMut(&World, Action),
) -> Result<OptionExecution, HierarchyError> {
    let x_before = world.ego().x;
    let run = run_low_level(hierarchy, world, kind, u32::MAX, guard, on_step)?;
    let mut exec = OptionExecution {
        kind,
        termination: run
            .termination
            .expect("an option without a step limit terminates"),
        steps: run.steps,
        x_before,
        x_after: world.ego().x,
        reward: 0.0,
        low_level_return: run.low_level_return,
        episode_over: world.is_over(),
        cost: run.cost,
        rules_fired: run.rules_fired,
        additional_fired: run.additional_fired,
    };
    exec.reward = high_level_reward(&exec, world, &hierarchy.library.params().high_level_rewards);
    Ok(exec)
}

/// Runs `kind` as [`execute_option`] does, but for at most `max_steps` world steps
/// (a shield's look-ahead): returns how the option ended, `None` when the step
/// budget ran out first, and the steps taken.
pub fn execute_option_for(
    hierarchy: &Hierarchy,
    world: &mut World,
    kind: OptionKind,
    max_steps: u32,
) -> Result<(Option<Termination>, u32), HierarchyError> {
    let run = run_low_level(hierarchy, world, kind, max_steps, |_, a| Ok(a), |_, _| {})?;
    Ok((run.termination, run.steps))
}

/// What [`run_low_level`] did.
struct LowLevelRun {
    termination: Option<Termination>,
    steps: u32,
    low_level_return: f64,
    cost: f64,
    rules_fired: u64,
    additional_fired: u64,
}

/// The one loop of an option's low-level policy: observe, act, guard, step, until
/// the option terminates or `max_steps` steps are taken.
fn run_low_level(
    hierarchy: &Hierarchy,
    world: &mut World,
    kind: OptionKind,
    max_steps: u32,
    mut guard: impl FnMut(&World, Action) -> Result<Action, HierarchyError>,
    mut on_step: impl FnMut(&World, Action),
) -> Result<LowLevelRun, HierarchyError> {
    let low = hierarchy.low[kind.index()]
        .as_deref()
        .ok_or(NotAvailable(kind))?;
    let mut run = RunningOption::start(kind, &hierarchy.library, world)?;
    let mut obs: OptionObs = [0.0; OPTION_OBS_LEN];
    let mut low_level_return = 0.0;
    let (mut cost, mut rules_fired, mut additional_fired) = (0.0, 0, 0);
    let mut termination = None;
    while termination.is_none() && run.steps() < max_steps {
        observe_into(kind, world, &mut obs);
        let action = guard(world, low.act(world, &obs))?;
        on_step(world, action);
        let step = run.step(world, action)?;
        low_level_return += step.reward;
        cost += step.cost;
        rules_fired |= step.world_step.info.fired;
        additional_fired |= step.fired;
        termination = step.termination;
    }
    Ok(LowLevelRun {
        termination,
        steps: run.steps(),
        low_level_return,
        cost,
        rules_fired,
        additional_fired,
    })
}

/// The high-level reward of an execution that left the world in `world`'s state
/// (see the module docs for the formula).
pub fn high_level_reward(exec: &OptionExecution, world: &World, w: &HighLevelRewards) -> f64 {
    let half_length = world.scenario().road.half_length;
    let mut r =
        w.progress * (exec.x_after - exec.x_before) / half_length + w.time * f64::from(exec.steps);
    if let Some(outcome) = world.outcome() {
        r += match outcome.kind() {
            OutcomeKind::Success => w.goal,
            OutcomeKind::Collision => w.collision,
            OutcomeKind::Violation => w.violation,
            OutcomeKind::Timeout => w.timeout,
        };
    }
    if matches!(exec.termination, Termination::AdditionalLtl(_)) {
        r += w.additional_ltl;
    }
    r
}
