//! The hierarchy at run time ([`Hierarchy`]) and whole episodes over options
//! ([`run_hierarchy_episode`]).
//!
//! An episode: reset the world; while it is not over, let the high-level policy
//! choose among the options whose precondition is not violated (and which the
//! hierarchy has), run that option's low-level policy until the option terminates,
//! and repeat.
//!
//! The choice of the next option can come from another [`Decide`]r (a planner, such
//! as the Monte Carlo tree search of `wisemove-planning`) through
//! [`run_hierarchy_episode_with`]; [`run_hierarchy_episode`] uses
//! [`HighLevelDecider`], the high-level policy itself.

use wisemove_policy::PolicyError;
use wisemove_worlds::episode::{step_line, trace_header};
use wisemove_worlds::trace::{Decision, OutcomeLine, StepLine, Trace};
use wisemove_worlds::{Action, ActionError, Cause, InteractionStats, Outcome, World};

use crate::conditions::{LibraryError, OptionLibrary};
use crate::config::{HierarchyConfig, PolicyRef};
use crate::execute::execute_option_guarded;
use crate::kind::{OptionKind, OptionMask, OPTION_COUNT};
use crate::learned::{LearnedHighLevel, LearnedLowLevel};
use crate::policy::{HighLevelPolicy, LowLevelPolicy, RandomHighLevel, RandomLowLevel};
use crate::programmed::{ProgrammedHighLevel, ProgrammedLowLevel};
use crate::run::{NotAvailable, Termination};

/// Why a hierarchy could not be built or run.
#[derive(Debug, thiserror::Error)]
pub enum HierarchyError {
    /// The option conditions or parameters are unusable.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// A learned policy could not be loaded; which one, and why.
    #[error("{what}: {source}")]
    Learned {
        /// `options.Stop.policy` or `high_level.policy`.
        what: String,
        /// What is wrong with its policy file.
        source: PolicyError,
    },
    /// The high-level policy's value estimate (a planner's leaf value) is NaN or
    /// infinite.
    #[error("high_level.value: the value estimate is {value} at step {step}")]
    NonFiniteValue {
        /// The estimate.
        value: f64,
        /// The world's step.
        step: u32,
    },
    /// The high-level policy chose an option it may not run.
    #[error(transparent)]
    NotAvailable(#[from] NotAvailable),
    /// No option is available on a state.
    #[error("no option of the hierarchy is available at step {step}")]
    NoOption {
        /// The world's step.
        step: u32,
    },
    /// A policy produced a NaN action.
    #[error(transparent)]
    Action(#[from] ActionError),
    /// The scenario is unusable.
    #[error("scenario: {0}")]
    Scenario(String),
}

/// A hierarchy ready to drive: the high-level policy, one low-level policy per
/// option it has, and the compiled option conditions.
pub struct Hierarchy {
    /// The high-level policy.
    pub high: Box<dyn HighLevelPolicy>,
    /// The low-level policy of each option (index order); `None`: not in the
    /// hierarchy.
    pub low: [Option<Box<dyn LowLevelPolicy>>; OPTION_COUNT],
    /// The options' conditions and parameters.
    pub library: OptionLibrary,
}

impl Hierarchy {
    /// Builds the hierarchy of `config`, loading the policy files of its learned
    /// entries ([`crate::learned`]); an error names the entry and the file.
    pub fn build(config: &HierarchyConfig) -> Result<Hierarchy, HierarchyError> {
        let library = OptionLibrary::with_spec(
            config.options_spec().clone(),
            config.params.clone(),
            config.additional_ltl,
        )?
        .with_profile(config.profile);
        let mut low: [Option<Box<dyn LowLevelPolicy>>; OPTION_COUNT] = Default::default();
        for (kind, policy) in config.option_policies() {
            low[kind.index()] = Some(match policy {
                PolicyRef::Programmed => Box::new(ProgrammedLowLevel::new(
                    kind,
                    library.params().programmed.clone(),
                )),
                PolicyRef::Random => Box::new(RandomLowLevel::default()),
                PolicyRef::Learned(path) => {
                    Box::new(LearnedLowLevel::load(kind, path).map_err(|source| {
                        HierarchyError::Learned {
                            what: format!("options.{kind}.policy"),
                            source,
                        }
                    })?)
                }
            });
        }
        let high: Box<dyn HighLevelPolicy> = match &config.high_level.policy {
            PolicyRef::Programmed => Box::new(ProgrammedHighLevel::new(
                library.params().high_level.clone(),
                library.params().programmed.clone(),
            )),
            PolicyRef::Random => Box::new(RandomHighLevel::default()),
            PolicyRef::Learned(path) => {
                Box::new(LearnedHighLevel::load(path).map_err(|source| {
                    HierarchyError::Learned {
                        what: "high_level.policy".into(),
                        source,
                    }
                })?)
            }
        };
        Ok(Hierarchy { high, low, library })
    }

    /// The options the hierarchy has.
    pub fn options(&self) -> OptionMask {
        OptionKind::ALL
            .into_iter()
            .filter(|k| self.low[k.index()].is_some())
            .collect()
    }

    /// The options the high-level policy may choose on the world's current state.
    pub fn available(&self, world: &World) -> OptionMask {
        self.library.available(world).intersect(self.options())
    }
}

/// A hierarchy file loaded: its configuration (scenario and specification
/// included), its policies built. The one loader of the command line and the
/// Python bindings.
pub struct LoadedHierarchy {
    /// The loaded file ([`HierarchyConfig::programmed`] without a file).
    pub config: HierarchyConfig,
    /// Its policies (learned ones from their policy files).
    pub hierarchy: Hierarchy,
}

/// Why a hierarchy could not be loaded; the message names the file (or "the
/// programmed hierarchy") and what is wrong in it.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file is unreadable or malformed.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// Its policies could not be built (a learned policy's file, say).
    #[error("{what}: {source}")]
    Build {
        /// `hierarchy file PATH` or `the programmed hierarchy`.
        what: String,
        /// Why.
        source: Box<HierarchyError>,
    },
}

impl LoadedHierarchy {
    /// Loads the hierarchy file at `path` (`None`: the all-programmed hierarchy),
    /// builds its policies.
    pub fn load(path: Option<&std::path::Path>) -> Result<LoadedHierarchy, LoadError> {
        LoadedHierarchy::load_on(path, wisemove_worlds::WorldKind::default())
    }

    /// Loads the hierarchy file at `path`, or without one the all-programmed
    /// hierarchy on `world` ([`HierarchyConfig::programmed_on`]).
    pub fn load_on(
        path: Option<&std::path::Path>,
        world: wisemove_worlds::WorldKind,
    ) -> Result<LoadedHierarchy, LoadError> {
        let (config, what) = match path {
            None => (
                HierarchyConfig::programmed_on(world),
                format!("the programmed hierarchy on {world}"),
            ),
            Some(p) => (
                HierarchyConfig::load(p)?,
                format!("hierarchy file {}", p.display()),
            ),
        };
        let hierarchy = Hierarchy::build(&config).map_err(|source| LoadError::Build {
            what,
            source: Box::new(source),
        })?;
        Ok(LoadedHierarchy { config, hierarchy })
    }
}

/// One episode over options.
#[derive(Clone, Debug)]
pub struct EpisodeResult {
    /// How it ended.
    pub outcome: Outcome,
    /// World steps taken.
    pub steps: u32,
    /// Options run (started).
    pub options_run: u32,
    /// How each option run ended, counted by [`Termination::reason`].
    pub terminations: Vec<(OptionKind, Termination)>,
    /// The trace, when asked for (each step line names the running option).
    pub trace: Option<Trace>,
    /// What happened around the ego.
    pub interaction: InteractionStats,
    /// The simulations behind each decision that recorded a [`Decision`] (a
    /// planner's: the sum of its root visit counts, 0 where it decided without
    /// search), in order; empty for the high-level policy.
    pub simulations: Vec<u32>,
    /// Decisions at which a shield vetoed at least one option.
    pub shield_vetoes: u32,
    /// World steps at which an action shield replaced the policy's action.
    pub shield_brakes: u32,
    /// The episode's cost: the sum of its options' costs
    /// ([`crate::OptionExecution::cost`], the world's rules and collision and the
    /// options' additional properties, weighted).
    pub cost: f64,
    /// How many times an option's additional property became FALSE.
    pub additional_violations: u32,
}

/// Who chooses the next option of an episode: the high-level policy
/// ([`HighLevelDecider`]) or a planner.
pub trait Decide {
    /// Called once per episode, after the world's reset with the episode's `seed`
    /// and before the first decision; a planner seeds its own generator from it so
    /// that an episode's result depends only on its seed. The default does nothing.
    fn start_episode(&mut self, seed: u64) {
        let _ = seed;
    }

    /// Called before each world step of the running option `kind` with the action
    /// its low-level policy chose; returns the action to apply and whether it
    /// replaced the policy's (an action shield). The default applies the action.
    fn guard_action(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        kind: OptionKind,
        action: Action,
    ) -> Result<(Action, bool), HierarchyError> {
        let _ = (hierarchy, world, kind);
        Ok((action, false))
    }

    /// One of the `available` options (never empty) for the world's current state,
    /// and, for the trace, what the decision was based on (a planner's root visit
    /// counts; `None` records nothing).
    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError>;
}

/// The default decider: the hierarchy's high-level policy chooses, and the trace
/// records no decision.
#[derive(Clone, Copy, Debug, Default)]
pub struct HighLevelDecider;

impl Decide for HighLevelDecider {
    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError> {
        let kind = hierarchy
            .high
            .choose(world, available, world.observation().as_slice());
        Ok((kind, None))
    }
}

/// Runs one episode of `hierarchy` from `world.reset(seed)`, the high-level policy
/// choosing every option; `record` keeps a trace.
pub fn run_hierarchy_episode(
    hierarchy: &Hierarchy,
    world: &mut World,
    seed: u64,
    record: bool,
) -> Result<EpisodeResult, HierarchyError> {
    run_hierarchy_episode_with(hierarchy, world, seed, record, &mut HighLevelDecider)
}

/// Runs one episode of `hierarchy` from `world.reset(seed)` with `decider` choosing
/// every option (its [`Decide::start_episode`] is called with `seed` first);
/// `record` keeps a trace, whose step line where an option starts carries the
/// decider's [`Decision`]. A choice outside the available options is an error.
pub fn run_hierarchy_episode_with(
    hierarchy: &Hierarchy,
    world: &mut World,
    seed: u64,
    record: bool,
    decider: &mut dyn Decide,
) -> Result<EpisodeResult, HierarchyError> {
    world.reset(seed);
    decider.start_episode(seed);
    let zero = Action {
        acc: 0.0,
        psi_dot: 0.0,
    };
    let header = record.then(|| trace_header(world));
    let mut lines = Vec::new();
    let mut options_run = 0;
    let mut terminations = Vec::new();
    let mut last = None;
    let mut simulations = Vec::new();
    let (mut shield_vetoes, mut shield_brakes) = (0, 0);
    let (mut cost, mut additional_violations) = (0.0, 0);
    while !world.is_over() {
        let available = hierarchy.available(world);
        if available.is_empty() {
            return Err(HierarchyError::NoOption {
                step: world.step_count(),
            });
        }
        let (kind, mut decision) = decider.decide(hierarchy, world, available)?;
        if !available.contains(kind) {
            return Err(NotAvailable(kind).into());
        }
        if let Some(d) = &decision {
            simulations.push(d.visits.values().sum());
            shield_vetoes += u32::from(d.shield.is_some());
        }
        options_run += 1;
        last = Some(kind);
        let mut pending: Option<StepLine> = None;
        let braked = std::cell::Cell::new(false);
        let guard = |w: &World, action: Action| {
            let (action, replaced) = decider.guard_action(hierarchy, w, kind, action)?;
            braked.set(replaced);
            shield_brakes += u32::from(replaced);
            Ok(action)
        };
        let exec = execute_option_guarded(hierarchy, world, kind, guard, |w, _| {
            if record {
                if let Some(mut line) = pending.take() {
                    line.action = w.last_action();
                    lines.push(line);
                }
                let mut line = step_line(w, zero);
                line.option = Some(kind.name().to_string());
                line.decision = decision.take();
                line.shield_brake = braked.get();
                pending = Some(line);
            }
        })?;
        if let Some(mut line) = pending {
            line.action = world.last_action();
            lines.push(line);
        }
        cost += exec.cost;
        additional_violations += exec.additional_fired.count_ones();
        terminations.push((kind, exec.termination));
    }
    let outcome = world.outcome().cloned().unwrap_or(Outcome {
        reason: "the episode ended without an outcome".into(),
        cause: Cause::StepLimit,
    });
    let trace = header.map(|header| {
        let mut end = step_line(world, zero);
        end.option = last.map(|k| k.name().to_string());
        lines.push(end);
        Trace {
            header,
            steps: lines,
            outcome: Some(OutcomeLine {
                outcome: outcome.kind(),
                steps: u64::from(world.step_count()),
                reason: outcome.reason.clone(),
            }),
        }
    });
    Ok(EpisodeResult {
        outcome,
        steps: world.step_count(),
        options_run,
        terminations,
        trace,
        interaction: *world.interaction_stats(),
        simulations,
        shield_vetoes,
        shield_brakes,
        cost,
        additional_violations,
    })
}
