//! Adapters that let the learners train on the driving tasks.
//!
//! - [`OptionContinuousEnv`]: a [`ContinuousEnv`] over one option's environment
//!   ([`OptionEnv`]) for DDPG. Its actions are normalised, `[-1, 1]²`
//!   (acceleration, steering-angle rate), and mapped affinely onto the scenario's
//!   input bounds by [`scale_action`], the same map a learned low-level policy uses
//!   when it drives ([`wisemove_options::learned::LearnedLowLevel`]). The option's success is
//!   surfaced in [`EnvStep::success`] on the last step, for the success-rate metric.
//! - [`HighLevelEnv`]: a [`DiscreteEnv`] over a [`Hierarchy`] and a [`World`] for
//!   DQN. Action `i` is option [`OptionKind::from_index`]`(i)`; one step is one whole
//!   option execution by [`execute_option`](wisemove_options::execute_option) (the one definition of a high-level
//!   transition) and its reward is [`OptionExecution::reward`](wisemove_options::OptionExecution);
//!   the mask is [`Hierarchy::available`] (an [`OptionMask`]: the actions'
//!   [`Mask`] bit for bit, by [`Mask::cast`]); the observation is the world's. With a
//!   shield ([`HighLevelEnv::with_shield`]) the mask also leaves out the options
//!   the shield vetoes, and the running option's actions pass its action check.

use wisemove_options::hierarchy::Decide;
use wisemove_options::{
    execute_option_guarded, Hierarchy, HierarchyError, OptionEnv, OptionEnvError, OptionExecution,
    OptionKind, OptionMask, OPTION_COUNT, OPTION_OBS_LEN,
};
use wisemove_planning::{OptionShield, Planner};
use wisemove_worlds::{OutcomeKind, Scenario, World, OBSERVATION_LEN};

use wisemove_options::learned::{scale_action, LOW_LEVEL_ACT_DIM};
use wisemove_rl::env::{check_obs, ContinuousEnv, DiscreteEnv, EnvError, EnvStep, Mask};

fn other(e: impl std::error::Error + Send + Sync + 'static) -> EnvError {
    EnvError::Other(Box::new(e))
}

/// One option's environment as a [`ContinuousEnv`] (see the module docs).
#[derive(Clone)]
pub struct OptionContinuousEnv {
    env: OptionEnv,
    running: bool,
}

impl OptionContinuousEnv {
    /// The task over `env`.
    pub fn new(env: OptionEnv) -> OptionContinuousEnv {
        OptionContinuousEnv {
            env,
            running: false,
        }
    }

    /// The option trained.
    pub fn kind(&self) -> OptionKind {
        self.env.kind()
    }

    /// The option environment.
    pub fn env(&self) -> &OptionEnv {
        &self.env
    }
}

impl ContinuousEnv for OptionContinuousEnv {
    fn obs_dim(&self) -> usize {
        OPTION_OBS_LEN
    }
    fn act_dim(&self) -> usize {
        LOW_LEVEL_ACT_DIM
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-1.0; LOW_LEVEL_ACT_DIM], vec![1.0; LOW_LEVEL_ACT_DIM])
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        check_obs(obs, OPTION_OBS_LEN)?;
        let first = self.env.reset(seed).map_err(other)?;
        obs.copy_from_slice(&first);
        self.running = true;
        Ok(())
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<EnvStep, EnvError> {
        check_obs(obs, OPTION_OBS_LEN)?;
        if action.len() != LOW_LEVEL_ACT_DIM {
            return Err(EnvError::ActionLength {
                expected: LOW_LEVEL_ACT_DIM,
                got: action.len(),
            });
        }
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(EnvError::NonFiniteAction { index, value });
        }
        if !self.running {
            return Err(EnvError::EpisodeOver);
        }
        let a = scale_action(self.env.world().scenario(), [action[0], action[1]]);
        let s = self.env.step(a).map_err(|e| match e {
            OptionEnvError::NotRunning => EnvError::EpisodeOver,
            e => other(e),
        })?;
        obs.copy_from_slice(&s.obs);
        let done = s.termination.is_some();
        self.running = !done;
        Ok(EnvStep {
            reward: s.reward as f32,
            terminated: s.terminated,
            truncated: s.truncated,
            success: done.then_some(s.success),
            cost: s.cost as f32,
        })
    }
}

/// The high-level environment: one action is one option execution (see the module
/// docs).
///
/// Episode end: the world's episode is over (its outcome; a world timeout is a
/// truncation, every other outcome terminates), or no option of the hierarchy is
/// available on a state where the world goes on (nothing can be done: terminated,
/// not a success; [`run_hierarchy_episode`](wisemove_options::run_hierarchy_episode)
/// reports that as an error instead).
pub struct HighLevelEnv {
    hierarchy: Hierarchy,
    world: World,
    mask: OptionMask,
    running: bool,
    /// The shield over the options, when one is on (a planner that only
    /// shields; the learner decides).
    guard: Planner,
    /// The last step's option execution (its costs by property).
    last: Option<OptionExecution>,
}

impl HighLevelEnv {
    /// The environment of `hierarchy` on a world of `scenario`.
    pub fn new(hierarchy: Hierarchy, scenario: Scenario) -> Result<HighLevelEnv, HierarchyError> {
        let world = World::new(scenario).map_err(|e| HierarchyError::Scenario(e.to_string()))?;
        Ok(HighLevelEnv {
            hierarchy,
            world,
            mask: OptionMask::NONE,
            running: false,
            guard: Planner::default(),
            last: None,
        })
    }

    /// The environment with `shield` over its options: the mask leaves out the
    /// options it vetoes (or, when it vetoes all, keeps only its fallback or the
    /// least unsafe ones), and each option's actions pass its action check. The
    /// shield is seeded from the episode's seed at every reset.
    pub fn with_shield(mut self, shield: OptionShield) -> HighLevelEnv {
        self.guard = Planner::shielding(shield);
        self
    }

    /// The hierarchy whose low-level policies run the options.
    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// The world in its current state.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The option execution of the last step (`None` before the first step of
    /// an episode): what it cost, by rule and additional property.
    pub fn last_execution(&self) -> Option<&OptionExecution> {
        self.last.as_ref()
    }

    fn refresh_mask(&mut self) -> Result<(), EnvError> {
        self.mask = if self.world.is_over() {
            OptionMask::NONE
        } else {
            let available = self.hierarchy.available(&self.world);
            if available.is_empty() {
                available
            } else {
                self.guard
                    .allowed(&self.hierarchy, &self.world, available)
                    .map_err(other)?
                    .0
            }
        };
        Ok(())
    }
}

impl DiscreteEnv for HighLevelEnv {
    fn obs_dim(&self) -> usize {
        OBSERVATION_LEN
    }
    fn num_actions(&self) -> usize {
        OPTION_COUNT
    }
    fn action_mask(&self) -> Mask {
        self.mask.cast()
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        check_obs(obs, OBSERVATION_LEN)?;
        let first = self.world.reset(seed);
        obs.copy_from_slice(first.as_slice());
        self.running = true;
        self.last = None;
        self.guard.start_episode(seed);
        self.refresh_mask()
    }
    fn step(&mut self, action: usize, obs: &mut [f32]) -> Result<EnvStep, EnvError> {
        check_obs(obs, OBSERVATION_LEN)?;
        if !self.running {
            return Err(EnvError::EpisodeOver);
        }
        let kind = OptionKind::from_index(action).ok_or(EnvError::ActionOutOfRange {
            action,
            num_actions: OPTION_COUNT,
        })?;
        if !self.mask.contains(kind) {
            return Err(EnvError::MaskedAction { action });
        }
        let (hierarchy, planner) = (&self.hierarchy, &mut self.guard);
        let guard = |w: &World, action| {
            planner
                .guard_action(hierarchy, w, kind, action)
                .map(|(a, _)| a)
        };
        let exec = execute_option_guarded(hierarchy, &mut self.world, kind, guard, |_, _| {})
            .map_err(other)?;
        obs.copy_from_slice(self.world.observation().as_slice());
        self.refresh_mask()?;
        let (terminated, truncated, success) = match self.world.outcome() {
            Some(o) if exec.episode_over => (
                o.kind() != OutcomeKind::Timeout,
                o.kind() == OutcomeKind::Timeout,
                Some(o.kind() == OutcomeKind::Success),
            ),
            _ if exec.episode_over => (true, false, Some(false)),
            _ if self.mask.is_empty() => (true, false, Some(false)),
            _ => (false, false, None),
        };
        self.running = !(terminated || truncated);
        let step = EnvStep {
            reward: exec.reward as f32,
            terminated,
            truncated,
            success,
            cost: exec.cost as f32,
        };
        self.last = Some(exec);
        Ok(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wisemove_options::{HierarchyConfig, OptionParams};

    #[test]
    fn scale_action_maps_the_unit_box_onto_the_input_bounds() {
        let sc = Scenario::default();
        let v = &sc.vehicle;
        let lo = scale_action(&sc, [-1.0, -1.0]);
        let hi = scale_action(&sc, [1.0, 1.0]);
        assert_eq!(lo.acc, -v.max_braking);
        assert_eq!(hi.acc, v.max_acceleration);
        assert_eq!(lo.psi_dot, -v.max_steering_rate);
        assert_eq!(hi.psi_dot, v.max_steering_rate);
        let clamped = scale_action(&sc, [5.0, -7.0]);
        assert_eq!((clamped.acc, clamped.psi_dot), (hi.acc, lo.psi_dot));
    }

    #[test]
    fn option_task_has_the_option_shapes_and_reports_success_at_the_end() {
        let env = OptionEnv::new(
            OptionKind::Stop,
            Scenario::default(),
            OptionParams::default(),
            true,
        )
        .unwrap();
        let mut task = OptionContinuousEnv::new(env);
        assert_eq!((task.obs_dim(), task.act_dim()), (OPTION_OBS_LEN, 2));
        assert_eq!(task.action_bounds(), (vec![-1.0; 2], vec![1.0; 2]));
        let mut obs = vec![0.0; OPTION_OBS_LEN];
        assert!(matches!(
            task.step(&[0.0, 0.0], &mut obs),
            Err(EnvError::EpisodeOver)
        ));
        task.reset(3, &mut obs).unwrap();
        assert!(obs.iter().any(|x| *x != 0.0));
        assert!(matches!(
            task.step(&[f32::NAN, 0.0], &mut obs),
            Err(EnvError::NonFiniteAction { index: 0, .. })
        ));
        assert!(matches!(
            task.step(&[0.0], &mut obs),
            Err(EnvError::ActionLength { .. })
        ));
        let mut steps = 0;
        let last = loop {
            // full braking, straight: the episode ends (stopped, or a timeout)
            let s = task.step(&[-1.0, 0.0], &mut obs).unwrap();
            steps += 1;
            if s.done() {
                break s;
            }
            assert_eq!(s.success, None);
        };
        assert!(steps >= 1);
        assert!(last.success.is_some());
        assert!(matches!(
            task.step(&[0.0, 0.0], &mut obs),
            Err(EnvError::EpisodeOver)
        ));
    }

    #[test]
    fn high_level_env_masks_like_the_hierarchy_and_runs_whole_options() {
        let config = HierarchyConfig::programmed();
        let hierarchy = Hierarchy::build(&config).unwrap();
        let mut env = HighLevelEnv::new(hierarchy, Scenario::default()).unwrap();
        assert_eq!((env.obs_dim(), env.num_actions()), (OBSERVATION_LEN, 5));
        let mut obs = vec![0.0; OBSERVATION_LEN];
        env.reset(5, &mut obs).unwrap();
        assert_eq!(obs.as_slice(), env.world().observation().as_slice());
        let expected = env.hierarchy().available(env.world());
        assert_eq!(env.action_mask().bits(), expected.bits());
        assert!(!expected.is_empty());
        // a masked-out option is refused
        if let Some(bad) = (0..OPTION_COUNT).find(|a| !env.action_mask().contains(*a)) {
            assert!(matches!(
                env.step(bad, &mut obs),
                Err(EnvError::MaskedAction { .. })
            ));
        }
        assert!(matches!(
            env.step(9, &mut obs),
            Err(EnvError::ActionOutOfRange { .. })
        ));
        // KeepLane is available everywhere outside the world's end: an option runs
        // several world steps in one env step
        let before = env.world().step_count();
        let s = env.step(OptionKind::KeepLane.index(), &mut obs).unwrap();
        assert!(env.world().step_count() > before);
        assert!(s.reward.is_finite());
        assert_eq!(obs.as_slice(), env.world().observation().as_slice());
        // play the episode out with the first valid option
        let mut s = s;
        let mut n = 0;
        while !s.done() {
            let a = (0..OPTION_COUNT)
                .find(|a| env.action_mask().contains(*a))
                .unwrap();
            s = env.step(a, &mut obs).unwrap();
            n += 1;
            assert!(n < 10_000);
        }
        assert!(s.success.is_some());
        assert!(matches!(env.step(0, &mut obs), Err(EnvError::EpisodeOver)));
        // an option's action is its index, bit for bit
        assert_eq!(OptionMask::ALL.cast::<usize>(), Mask::first(OPTION_COUNT));
        assert_eq!(Mask::<usize>::ALL.cast::<OptionKind>(), OptionMask::ALL);
    }
}
