//! An executing option: [`RunningOption`].
//!
//! On [`RunningOption::start`] the precondition monitor is fed the start state (the
//! option is refused if that already makes it FALSE), and the target lane is set:
//! the other lane for ChangeLane, the current lane for every other option. Each
//! [`RunningOption::step`] steps the world and decides the termination, by precedence:
//! the world's outcome (collision > traffic-rule violation > the episode's own end,
//! success or timeout; the goal counts as the option's success only where the
//! spec's `success_at_goal` holds), then an additional-LTL property
//! becoming FALSE (a safety breach is never excused by success on the same step),
//! then the option's success (its `success` monitor turning TRUE), then its
//! precondition becoming FALSE (Stop's and Wait's preconditions turn FALSE exactly
//! when they succeed), then the option's timeout (a success where the spec's
//! `success_at_timeout` holds on that state). The conditions are the options
//! specification's ([`crate::spec`]). Under the scenario's `terminate_on:
//! collision` no additional property ends the option (nor does a rule end the
//! world's episode): their violations are only rewarded and costed.
//!
//! Each step's cost is the world step's ([`wisemove_worlds::Info::cost`]) plus the
//! cost weights of the additional properties that became FALSE on it; one
//! already FALSE on the start state is charged on the first step.

use wisemove_verifier::{Monitor, PropertySet, Verdict};
use wisemove_worlds::{Action, ActionError, Cause, OutcomeKind, Step, World};

use crate::conditions::OptionLibrary;
use crate::kind::OptionKind;
use crate::reward;
use crate::spec::{Profile, StateCondition};

/// Why an option ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Termination {
    /// Its success condition held.
    Success,
    /// Its precondition became FALSE.
    PreconditionViolated,
    /// The world ended the episode with a violation: traffic rule `rule` (its
    /// index in [`World::rules`]) became FALSE, or, with `None`, the ego left the
    /// road with the rules off.
    RuleViolated {
        /// The rule's index, `None` for leaving the road.
        rule: Option<usize>,
    },
    /// An additional-LTL property became FALSE; its name.
    AdditionalLtl(String),
    /// The ego collided.
    Collision,
    /// The option's own step limit was reached.
    Timeout,
    /// The world's episode ended otherwise: the ego reached the goal
    /// ([`OutcomeKind::Success`]) or the episode's step limit
    /// ([`OutcomeKind::Timeout`]).
    EpisodeEnded(OutcomeKind),
    /// The ego reached the world's goal before the option's manoeuvre was done
    /// (ChangeLane still short of its target lane: the spec's `success_at_goal`
    /// did not hold): the
    /// world's episode is over, but the option did not succeed.
    GoalBeforeManoeuvre,
}

impl Termination {
    /// A short reason: `success`, `precondition`, `rule`, `additional_ltl`,
    /// `collision`, `timeout`, `episode_success`, `episode_timeout` or
    /// `goal_before_manoeuvre`.
    pub fn reason(&self) -> &'static str {
        match self {
            Termination::Success => "success",
            Termination::PreconditionViolated => "precondition",
            Termination::RuleViolated { .. } => "rule",
            Termination::AdditionalLtl(_) => "additional_ltl",
            Termination::Collision => "collision",
            Termination::Timeout => "timeout",
            Termination::EpisodeEnded(OutcomeKind::Success) => "episode_success",
            Termination::EpisodeEnded(_) => "episode_timeout",
            Termination::GoalBeforeManoeuvre => "goal_before_manoeuvre",
        }
    }

    /// Whether the option's own conditions succeeded ([`Termination::Success`]);
    /// the world's goal reached ([`Termination::EpisodeEnded`] with
    /// [`OutcomeKind::Success`]) is not counted here.
    pub fn is_success(&self) -> bool {
        matches!(self, Termination::Success)
    }

    /// In words, for records and summaries: [`Termination::reason`], with the
    /// violation as `world` words it (the rule's name and formula) or the
    /// additional property's name.
    pub fn describe(&self, world: &World) -> String {
        match self {
            Termination::RuleViolated { rule } => {
                let cause = rule.map_or(Cause::LeftRoad, |rule| Cause::Rule { rule });
                format!("rule: {}", world.describe(cause))
            }
            Termination::AdditionalLtl(name) => format!("additional_ltl: {name}"),
            other => other.reason().to_string(),
        }
    }
}

/// The option cannot start: its precondition is already violated (or the
/// episode is over).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("option {0} is not available on this state (its precondition is violated)")]
pub struct NotAvailable(pub OptionKind);

/// What one option step produced.
#[derive(Clone, Debug, PartialEq)]
pub struct OptionStep {
    /// The world's step.
    pub world_step: Step,
    /// The low-level reward (the profile's per-step term: shaping under `shaped`,
    /// the generic penalty under `generic` + additional-LTL rewards + terminal
    /// reward).
    pub reward: f64,
    /// Why the option ended on this step, if it did.
    pub termination: Option<Termination>,
    /// Bit i: additional property i became FALSE on this step (or on the start
    /// state, charged to the first step).
    pub fired: u64,
    /// The step's cost: the world step's plus the weights of `fired`.
    pub cost: f64,
}

/// An option being executed.
#[derive(Clone)]
pub struct RunningOption {
    kind: OptionKind,
    precondition: Monitor,
    success: Monitor,
    success_at_timeout: StateCondition,
    success_at_goal: StateCondition,
    additional: PropertySet,
    steps: u32,
    timeout: u32,
    /// An additional-LTL property already violated by the start state.
    pending: Option<String>,
    rewards: crate::params::LowLevelRewards,
    /// Which per-step term is paid: the shaping (`shaped`), the generic penalty
    /// (`generic`) or none (`verdict`).
    profile: Profile,
    /// The acceleration applied on the step before (the generic penalty's jerk).
    previous_acc: f64,
    /// Bit i: additional property i has become FALSE since the start.
    violated: u64,
    /// The additional properties the start state made FALSE, not yet charged.
    start_fired: u64,
    /// The cost weight of each additional property.
    costs: std::sync::Arc<[f64]>,
    /// Whether an additional property's violation ends the option (the
    /// scenario's `terminate_on`).
    terminating: bool,
}

impl RunningOption {
    /// Starts `kind` on the world's current state: sets the target lane, feeds the
    /// start state to the precondition and additional-LTL monitors. Errors when the
    /// precondition is already violated or the episode is over.
    pub fn start(
        kind: OptionKind,
        library: &OptionLibrary,
        world: &mut World,
    ) -> Result<RunningOption, NotAvailable> {
        if world.is_over() || !library.is_available_on(kind, world.aps()) {
            return Err(NotAvailable(kind));
        }
        if let Some(lane) = world.ego_lane() {
            let target = if kind == OptionKind::ChangeLane {
                lane.other()
            } else {
                lane
            };
            if world.target_lane() != target {
                world.set_target_lane(target);
            }
        }
        let def = library.def(kind);
        let mut precondition = def.precondition.clone();
        precondition.reset();
        if precondition.step(world.aps()) == Verdict::False {
            return Err(NotAvailable(kind));
        }
        let mut success = def.success.clone();
        success.reset();
        let mut additional = def.additional.clone();
        additional.reset();
        let first = additional.step(world.aps());
        let terminating = world.scenario().terminate_on.violation_terminates();
        let pending =
            (terminating && first.terminate).then(|| first_fired(&additional, first.fired));
        Ok(RunningOption {
            kind,
            precondition,
            success,
            success_at_timeout: def.success_at_timeout.clone(),
            success_at_goal: def.success_at_goal.clone(),
            additional,
            steps: 0,
            timeout: library.params().timeouts.of(kind),
            pending,
            rewards: library.params().rewards.clone(),
            profile: library.profile(),
            previous_acc: world.last_action().acc,
            violated: first.fired,
            start_fired: first.fired,
            costs: def.costs.clone(),
            terminating,
        })
    }

    /// The option running.
    pub fn kind(&self) -> OptionKind {
        self.kind
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The additional properties violated since the start (bit i: property i of
    /// the option's set, in spec order; `OptionEnv::property_names` names them).
    pub fn violated(&self) -> u64 {
        self.violated
    }

    /// Applies `action` to the world and decides the termination (see the module
    /// docs). Errors on a NaN input or a world whose episode is over.
    pub fn step(&mut self, world: &mut World, action: Action) -> Result<OptionStep, ActionError> {
        let world_step = world.step(action)?;
        self.steps += 1;
        let aps = world_step.info.aps;
        let pre = self.precondition.step(aps);
        let succeeded = self.success.step(aps) == Verdict::True;
        let add = self.additional.step(aps);
        self.violated |= add.fired;
        let fired = add.fired | std::mem::take(&mut self.start_fired);
        let cost = world_step.info.cost + weighted(fired, &self.costs);
        let per_step = match self.profile {
            Profile::Shaped => reward::shaping(self.kind, world, &self.rewards),
            Profile::Generic => reward::generic(world, self.previous_acc, &self.rewards.generic),
            Profile::Verdict => 0.0,
        };
        self.previous_acc = world.last_action().acc;
        let mut reward = per_step + add.reward;
        let termination = if let Some(o) = &world_step.info.outcome {
            Some(match o.kind() {
                OutcomeKind::Collision => Termination::Collision,
                OutcomeKind::Violation => Termination::RuleViolated {
                    rule: match o.cause {
                        Cause::Rule { rule } => Some(rule),
                        _ => None,
                    },
                },
                OutcomeKind::Success if !self.success_at_goal.holds(aps) => {
                    Termination::GoalBeforeManoeuvre
                }
                other => Termination::EpisodeEnded(other),
            })
        } else if let Some(name) = self.pending.take() {
            Some(Termination::AdditionalLtl(name))
        } else if self.terminating && add.terminate {
            Some(Termination::AdditionalLtl(first_fired(
                &self.additional,
                add.fired,
            )))
        } else if succeeded {
            Some(Termination::Success)
        } else if pre == Verdict::False {
            Some(Termination::PreconditionViolated)
        } else if self.steps >= self.timeout {
            Some(if self.success_at_timeout.holds(aps) {
                Termination::Success
            } else {
                Termination::Timeout
            })
        } else {
            None
        };
        if let Some(t) = &termination {
            reward += reward::terminal(t, &self.rewards);
        }
        Ok(OptionStep {
            world_step,
            reward,
            termination,
            fired,
            cost,
        })
    }
}

/// The sum of `weights[i]` over the bits i of `bits`.
pub(crate) fn weighted(bits: u64, weights: &[f64]) -> f64 {
    let (mut sum, mut rest) = (0.0, bits);
    while rest != 0 {
        sum += weights[rest.trailing_zeros() as usize];
        rest &= rest - 1;
    }
    sum
}

/// The name of the first terminating property among `fired`.
fn first_fired(set: &PropertySet, fired: u64) -> String {
    (0..set.len())
        .find(|&i| fired >> i & 1 == 1 && set.spec(i).terminates)
        .map_or_else(String::new, |i| set.name(i).to_string())
}
