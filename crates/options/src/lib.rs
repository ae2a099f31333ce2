//! # wisemove-options
//!
//! Options (manoeuvres, see docs/architecture.md): KeepLane, Stop, Wait, Follow and ChangeLane,
//! their LTL conditions, option-level training environments, programmed and learned
//! (inference) policies, and the JSON hierarchy.
//!
//! Where to find what:
//! - [`kind`]: [`OptionKind`] and [`OptionMask`];
//! - [`params`]: every constant ([`OptionParams`]);
//! - [`spec`]: the options specification, every option's conditions and
//!   constraints as LTL in a file ([`OptionsSpec`]; shipped: `configs/options.json`);
//! - [`conditions`]: the specification compiled once into an [`OptionLibrary`];
//! - [`run`]: an executing option ([`RunningOption`]) and why it ends ([`Termination`]);
//! - [`observation`]: each option's view of the world's observation;
//! - [`reward`]: the low-level reward;
//! - [`policy`]: the [`LowLevelPolicy`] and [`HighLevelPolicy`] traits;
//! - [`programmed`]: the hand-written policies; [`learned`]: trained networks read
//!   from policy files (inference only);
//! - [`start`]: the options' own starting states;
//! - [`env`](mod@env): option-level environments ([`OptionEnv`]);
//! - [`config`]: the hierarchy file ([`HierarchyConfig`]);
//! - [`execute`]: one option execution and its high-level reward, shared by
//!   episodes, high-level learning and planning;
//! - [`hierarchy`]: the hierarchy at run time (a hierarchy file loads itself,
//!   learned policies included) and episodes over options.
//!
//! ```
//! use wisemove_options::{run_hierarchy_episode, Hierarchy, HierarchyConfig};
//! use wisemove_worlds::World;
//! let config = HierarchyConfig::programmed();
//! let hierarchy = Hierarchy::build(&config).unwrap();
//! let mut world = World::new(config.scenario.clone()).unwrap();
//! let result = run_hierarchy_episode(&hierarchy, &mut world, 7, false).unwrap();
//! assert!(result.options_run >= 1);
//! ```

pub mod conditions;
pub mod config;
pub mod env;
pub mod execute;
pub mod hierarchy;
pub mod kind;
pub mod learned;
pub mod observation;
pub mod params;
pub mod policy;
pub mod programmed;
pub mod reward;
pub mod run;
pub mod spec;
pub mod start;

pub use conditions::{OptionLibrary, ADDITIONAL_GROUP};
pub use config::{
    ActionShieldParams, ConfigError, HierarchyConfig, MctsParams, OptionShieldParams,
    PlannerConfig, Planning, PolicyRef, ShieldConfig,
};
pub use env::{
    run_option_episode, run_option_episode_with, OptionEnv, OptionEnvError, OptionEnvStep,
};
pub use execute::{
    execute_option, execute_option_for, execute_option_guarded, high_level_reward, OptionExecution,
};
pub use hierarchy::{
    run_hierarchy_episode, EpisodeResult, Hierarchy, HierarchyError, LoadError, LoadedHierarchy,
};
pub use hierarchy::{run_hierarchy_episode_with, Decide, HighLevelDecider};
pub use kind::{OptionKind, OptionMask, UnknownOption, OPTION_COUNT};
pub use observation::{observe, OptionObs, OPTION_OBSERVATION_NAMES, OPTION_OBS_LEN};
pub use params::{HighLevelRewards, OptionParams};
pub use policy::{HighLevelPolicy, LowLevelPolicy, RandomHighLevel, RandomLowLevel};
pub use programmed::{ProgrammedHighLevel, ProgrammedLowLevel};
pub use run::{NotAvailable, OptionStep, RunningOption, Termination};
pub use spec::{OptionsSpec, Profile, SpecError};
