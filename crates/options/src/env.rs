//! Option-level environments: one execution of one option is one episode, started
//! from that option's own starting states (see `start`), with the same Gym-like API
//! as the world. This is what low-level learning trains on.
//!
//! An episode *succeeds* when the option terminates with
//! [`Termination::Success`] (the options specification's `success` and
//! `success_at_timeout`), or when the world's episode ends with the ego at its goal
//! where the spec's `success_at_goal` holds (KeepLane and Follow may drive off the
//! road's end; ChangeLane only with its lane change done).

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use wisemove_worlds::{Action, ActionError, Ap, OutcomeKind, Scenario, World, WorldError};

use crate::conditions::{LibraryError, OptionLibrary};
use crate::kind::OptionKind;
use crate::observation::{observe, OptionObs};
use crate::params::OptionParams;
use crate::run::{RunningOption, Termination};
use crate::start::{place_start, NoStart, Rejection};

/// One step of an option environment.
#[derive(Clone, Debug, PartialEq)]
pub struct OptionEnvStep {
    /// The option's observation of the new state.
    pub obs: OptionObs,
    /// The low-level reward.
    pub reward: f64,
    /// The option ended other than by a time limit (success, the world's goal, a
    /// collision, a violation, a violated precondition or additional-LTL
    /// property).
    pub terminated: bool,
    /// The option ended at a time limit: its own timeout or the world's episode
    /// step limit (learners bootstrap here).
    pub truncated: bool,
    /// The episode ended with the option's success.
    pub success: bool,
    /// Why the option ended, on the last step.
    pub termination: Option<Termination>,
    /// Bit i: the option's additional property i (in spec order,
    /// [`OptionEnv::property_names`]) has been violated since the episode's start.
    pub violated: u64,
    /// The step's cost ([`crate::run::OptionStep::cost`]): the traffic rules and
    /// additional properties that became FALSE on it and a collision, weighted.
    pub cost: f64,
    /// The traffic rules that became FALSE on this step (bit i: rule i of the
    /// world, [`wisemove_worlds::Info::fired`]).
    pub rules_fired: u64,
    /// The additional properties that became FALSE on this step (bit i as in
    /// `violated`).
    pub additional_fired: u64,
    /// The ego collided on this step.
    pub collided: bool,
    /// The ego stands still after this step (the true `stopped_now`).
    pub stopped: bool,
    /// The ego is on its route after this step (the true `on_route`).
    pub on_road: bool,
}

/// Why an option environment failed.
#[derive(Debug, thiserror::Error)]
pub enum OptionEnvError {
    /// The world could not be built.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The option conditions could not be built.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// No starting state was found.
    #[error(transparent)]
    NoStart(#[from] NoStart),
    /// A NaN action.
    #[error(transparent)]
    Action(#[from] ActionError),
    /// `step` before `reset` or after the episode ended.
    #[error("the option episode is over (or was never started): call reset")]
    NotRunning,
}

/// The environment of one option.
#[derive(Clone)]
pub struct OptionEnv {
    kind: OptionKind,
    library: OptionLibrary,
    world: World,
    run: Option<RunningOption>,
}

impl OptionEnv {
    /// The environment of `kind` on `scenario`; `additional_ltl` switches the
    /// option's additional-LTL group.
    pub fn new(
        kind: OptionKind,
        scenario: Scenario,
        params: OptionParams,
        additional_ltl: bool,
    ) -> Result<OptionEnv, OptionEnvError> {
        Ok(OptionEnv {
            kind,
            library: OptionLibrary::new(params, additional_ltl)?,
            world: World::new(scenario)?,
            run: None,
        })
    }

    /// The environment of `kind` sharing an already built library.
    pub fn with_library(
        kind: OptionKind,
        scenario: Scenario,
        library: OptionLibrary,
    ) -> Result<OptionEnv, OptionEnvError> {
        Ok(OptionEnv {
            kind,
            library,
            world: World::new(scenario)?,
            run: None,
        })
    }

    /// The option.
    pub fn kind(&self) -> OptionKind {
        self.kind
    }

    /// The world (for programmed policies, rendering, diagnostics).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The option conditions.
    pub fn library(&self) -> &OptionLibrary {
        &self.library
    }

    /// Starts an episode from a start drawn with `seed`; returns the observation.
    pub fn reset(&mut self, seed: u64) -> Result<OptionObs, OptionEnvError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        place_start(self.kind, &self.library, &mut self.world, &mut rng)?;
        let run =
            RunningOption::start(self.kind, &self.library, &mut self.world).map_err(|_| {
                NoStart {
                    option: self.kind,
                    attempts: 1,
                    last: Rejection::NotAvailable,
                }
            })?;
        self.run = Some(run);
        Ok(observe(self.kind, &self.world))
    }

    /// Applies `action` (clipped); errors on a NaN input or when no episode runs.
    pub fn step(&mut self, action: Action) -> Result<OptionEnvStep, OptionEnvError> {
        let run = self.run.as_mut().ok_or(OptionEnvError::NotRunning)?;
        let s = run.step(&mut self.world, action)?;
        let violated = run.violated();
        let collided = s
            .world_step
            .info
            .outcome
            .as_ref()
            .is_some_and(|o| o.kind() == OutcomeKind::Collision);
        let termination = s.termination;
        if termination.is_some() {
            self.run = None;
        }
        let success = matches!(
            termination,
            Some(Termination::Success) | Some(Termination::EpisodeEnded(OutcomeKind::Success))
        );
        // a time limit (the option's own or the world's episode limit) truncates; every
        // other end terminates, so learners bootstrap exactly at time limits
        let time_limit = matches!(
            termination,
            Some(Termination::Timeout) | Some(Termination::EpisodeEnded(OutcomeKind::Timeout))
        );
        Ok(OptionEnvStep {
            obs: observe(self.kind, &self.world),
            reward: s.reward,
            terminated: termination.is_some() && !time_limit,
            truncated: time_limit,
            success,
            termination,
            violated,
            cost: s.cost,
            rules_fired: s.world_step.info.fired,
            additional_fired: s.fired,
            collided,
            stopped: s.world_step.info.true_aps.get(Ap::StoppedNow.bit()),
            on_road: s.world_step.info.true_aps.get(Ap::OnRoute.bit()),
        })
    }

    /// The names of the option's additional properties, in bit order of
    /// [`OptionEnvStep::violated`].
    pub fn property_names(&self) -> Vec<String> {
        let set = &self.library.def(self.kind).additional;
        (0..set.len()).map(|i| set.name(i).to_string()).collect()
    }

    /// The cost weights of the option's additional properties, in the order of
    /// [`OptionEnv::property_names`].
    pub fn property_costs(&self) -> &[f64] {
        &self.library.def(self.kind).costs
    }
}

/// Runs one option episode with `policy`; returns the termination.
pub fn run_option_episode(
    env: &mut OptionEnv,
    policy: &dyn crate::policy::LowLevelPolicy,
    seed: u64,
) -> Result<OptionEnvStep, OptionEnvError> {
    run_option_episode_with(env, policy, seed, |_| {})
}

/// [`run_option_episode`], showing every step (the last included) to `on_step`.
pub fn run_option_episode_with(
    env: &mut OptionEnv,
    policy: &dyn crate::policy::LowLevelPolicy,
    seed: u64,
    mut on_step: impl FnMut(&OptionEnvStep),
) -> Result<OptionEnvStep, OptionEnvError> {
    let mut obs = env.reset(seed)?;
    loop {
        let action = policy.act(&env.world, &obs);
        let step = env.step(action)?;
        on_step(&step);
        if step.termination.is_some() {
            return Ok(step);
        }
        obs = step.obs;
    }
}
