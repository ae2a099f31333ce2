//! The settings of a run as its `run.json` holds them: [`LowRun`] (with the
//! policy [`Selection`]) and [`HighRun`], both [`RunFile`]s.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use wisemove_options::{OptionEnv, OptionKind, OptionParams, OptionsSpec, Profile};
use wisemove_rl::{DdpgConfig, DqnConfig};
use wisemove_worlds::Scenario;

use super::{option_ddpg_config, RunError};
use crate::driving::OptionContinuousEnv;

/// The settings of a `train low` run, kept in `run.json` for resumption.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LowRun {
    /// The option trained (its name).
    pub option: String,
    /// Training steps (environment steps).
    pub steps: usize,
    /// Whether the option's additional LTL is on.
    pub additional_ltl: bool,
    /// Training seed.
    pub seed: u64,
    /// The scenario (the default world's defaults when absent), written as its
    /// overrides ([`Scenario::overrides`]).
    #[serde(default, with = "wisemove_worlds::scenario::as_overrides::option")]
    pub scenario: Option<Scenario>,
    /// The options' constants (rewards, timeouts, starts, ...; a hierarchy
    /// file's `params`) the run trains and validates with, and its
    /// `hierarchy.json` carries; [`OptionParams::default`] when absent (a run file
    /// without this field gets the defaults, and a run with them writes none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<OptionParams>,
    /// The options specification the run trains and validates with, and its
    /// `hierarchy.json` carries (inline); the one shipped for the scenario's
    /// world when absent ([`LowRun::options_spec`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<OptionsSpec>,
    /// The training profile: `shaped` (the shaping reward, the best policy on
    /// validation episodes kept), `verdict` (rewards from verdicts alone, the
    /// last policy kept: `selection.validations` must be 0) or `generic` (the
    /// verdicts' rewards plus the generic per-step penalty, the last policy kept).
    /// Default `shaped`: a run file without this field is a shaped run.
    #[serde(default)]
    pub profile: Profile,
    /// DDPG hyperparameters.
    pub config: DdpgConfig,
    /// Which of the run's policies is kept. Default [`Selection::default`] (a run
    /// file without this field gets the default).
    #[serde(default)]
    pub selection: Selection,
}

/// Training steps of a `train low` run that gives none (the paper's Table 2 budget).
pub const DEFAULT_LOW_STEPS: usize = 100_000;

impl LowRun {
    /// A fresh run of `kind` under `profile` with every default, the one place they
    /// live (the command line and Python set what their user gave over it):
    /// [`DEFAULT_LOW_STEPS`] steps, seed 0, the additional LTL on, the default
    /// scenario, parameters and specification (the world's), the option's DDPG
    /// settings ([`option_ddpg_config`]) and [`Selection::for_profile`].
    pub fn fresh(kind: OptionKind, profile: Profile) -> LowRun {
        LowRun {
            option: kind.name().into(),
            steps: DEFAULT_LOW_STEPS,
            additional_ltl: true,
            seed: 0,
            scenario: None,
            params: None,
            spec: None,
            profile,
            config: option_ddpg_config(kind),
            selection: Selection::for_profile(profile),
        }
    }

    /// Every check of a fresh run, before any work, for the command line and Python
    /// alike: the profile ([`LowRun::check_profile`]), validations that have
    /// episodes to run, and the DDPG settings' ranges and memory for the option's
    /// network sizes (`wisemove_rl::bounds::check_ddpg` against the machine's
    /// budget).
    pub fn check(&self) -> Result<(), RunError> {
        self.check_profile()?;
        if self.selection.validations > 0 && self.selection.episodes == 0 {
            return Err(RunError::Selection(
                "validation episodes 0: give at least 1 (or 0 validations to keep the last policy)"
                    .into(),
            ));
        }
        let kind = OptionKind::from_name(&self.option)?;
        self.options_spec(&self.scenario())?;
        // the option's sizes; they do not depend on the scenario
        let env = OptionEnv::new(kind, Scenario::default(), OptionParams::default(), true)
            .map_err(|source| RunError::Env { kind, source })?;
        let task = OptionContinuousEnv::new(env);
        use wisemove_rl::ContinuousEnv;
        wisemove_rl::bounds::check_ddpg(
            &self.config,
            task.obs_dim(),
            task.act_dim(),
            wisemove_host::memory::memory_budget(),
        )
        .map_err(RunError::Settings)
    }

    /// The run's scenario: its own, or the defaults.
    pub fn scenario(&self) -> Scenario {
        self.scenario.clone().unwrap_or_default()
    }

    /// The specification the run trains with on `scenario`: its own, checked
    /// against the world's APs (one written for another world may name an AP this
    /// one lacks), or the one shipped for the world.
    pub fn options_spec(&self, scenario: &Scenario) -> Result<OptionsSpec, RunError> {
        match &self.spec {
            None => Ok(OptionsSpec::standard_for(scenario.world).clone()),
            Some(spec) => {
                spec.check_world(scenario.world, std::path::Path::new("the run's spec"))
                    .map_err(RunError::Spec)?;
                Ok(spec.clone())
            }
        }
    }

    /// Refuses a `verdict` or `generic` run that selects among its policies:
    /// those profiles keep the last one (the paper's protocol).
    pub fn check_profile(&self) -> Result<(), RunError> {
        if !self.profile.selects_on_validation() && self.selection.validations > 0 {
            return Err(RunError::Profile(format!(
                "the {} profile keeps the run's last policy: validations must be 0, got {}",
                self.profile, self.selection.validations
            )));
        }
        Ok(())
    }
}

/// Which policy a `train low` run keeps. DDPG's policy can collapse late in a long
/// run (a 10^6-step KeepLane fell from 93–100 % training success to 20–50 % in its
/// last 10^5 steps), so the run is validated at `validations` evenly spaced
/// points (the last one its end): the greedy policy runs `episodes` option
/// episodes on validation seeds (drawn from [`VALIDATION_SEED`](super::VALIDATION_SEED), a stream no
/// evaluation protocol uses), and the policy with the highest success rate is the
/// one exported (a tie goes to the later). With `in_hierarchy` a validation is
/// instead `episodes` whole episodes of the programmed hierarchy with only this
/// option learned (seeds from [`VALIDATION_SEED`](super::VALIDATION_SEED) on): where a policy meets the
/// states other options hand over, which its own episodes do not show (a KeepLane
/// at 89 % on its own episodes overran the speed limit in 15 of 40 whole
/// episodes). The training itself is the same run, stopped and resumed at each
/// point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Selection {
    /// Validation points; 0: no validation, the last policy is kept. Default 10.
    pub validations: usize,
    /// Episodes per validation. Default 200.
    pub episodes: usize,
    /// Validate on whole episodes of the programmed hierarchy with only this option
    /// learned, not on the option's own episodes. Default false.
    pub in_hierarchy: bool,
}

impl Selection {
    /// The default selection of a `profile`'s run: a profile that keeps the last
    /// policy ([`Profile::selects_on_validation`] false: `verdict`, `generic`)
    /// validates nothing, `shaped` validates as [`Selection::default`].
    pub fn for_profile(profile: Profile) -> Selection {
        if profile.selects_on_validation() {
            Selection::default()
        } else {
            Selection {
                validations: 0,
                ..Selection::default()
            }
        }
    }
}

impl Default for Selection {
    fn default() -> Self {
        Selection {
            validations: 10,
            episodes: 200,
            in_hierarchy: false,
        }
    }
}

/// The settings of a `train high` run, kept in `run.json` for resumption.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HighRun {
    /// The hierarchy file (absolute) whose options the DQN chooses among.
    pub hierarchy: PathBuf,
    /// Training steps (high-level steps: one option execution each).
    pub steps: usize,
    /// Training seed.
    pub seed: u64,
    /// DQN hyperparameters.
    pub config: DqnConfig,
    /// What ends an episode, over the hierarchy's scenario (`None`: the
    /// scenario's own; written only when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminate_on: Option<wisemove_worlds::TerminateOn>,
}

impl HighRun {
    /// Every check of a fresh run, before any work: the DQN settings' ranges and
    /// memory for the high level's sizes (the world's observation, one action per
    /// option) against the machine's budget.
    pub fn check(&self) -> Result<(), RunError> {
        wisemove_rl::bounds::check_dqn(
            &self.config,
            wisemove_worlds::OBSERVATION_LEN,
            wisemove_options::OPTION_COUNT,
            wisemove_host::memory::memory_budget(),
        )
        .map_err(RunError::Settings)
    }
}

/// What every run's `run.json` has: its step budget.
pub trait RunFile: Serialize + serde::de::DeserializeOwned {
    /// Sets the step budget (a resumed run may get a new total).
    fn set_steps(&mut self, steps: usize);
}

impl RunFile for LowRun {
    fn set_steps(&mut self, steps: usize) {
        self.steps = steps;
    }
}

impl RunFile for HighRun {
    fn set_steps(&mut self, steps: usize) {
        self.steps = steps;
    }
}
