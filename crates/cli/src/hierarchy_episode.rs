//! `wisemove episode --hierarchy FILE`: one episode driven by a hierarchy of
//! options; the trace's step lines name the running option. The file's planner
//! (or `--mcts-iterations K`, see [`PlannerArgs`]) chooses the options; with MCTS
//! the step line where an option starts records the decision (chosen option and
//! root visit counts).

use std::path::Path;

use anyhow::Context;
use std::io::Write;
use wisemove_options::{run_hierarchy_episode_with, HierarchyConfig, OptionMask, Planning};
use wisemove_planning::planner::{Override, OverrideError, Overrides, ShieldOverride};
use wisemove_planning::Planner;

use wisemove_worlds::{PredictionModel, World};

use crate::episode::EpisodeOutputs;
use crate::output::{summary_stream, JsonTarget};

/// A hierarchy file, loaded: its configuration, its policies built, its scenario.
pub use wisemove_options::LoadedHierarchy as Loaded;

/// Loads a hierarchy file, builds its policies and its scenario; errors name the
/// file. A file that leaves options out is accepted (an ablation) with a warning on
/// stderr naming them, since they are then never chosen.
pub fn load_hierarchy(path: &Path) -> anyhow::Result<Loaded> {
    let loaded = Loaded::load(Some(path))?;
    let missing = loaded.config.missing_options();
    if !missing.is_empty() {
        let names: Vec<&str> = missing.iter().map(|k| k.name()).collect();
        eprintln!(
            "warning: hierarchy file {} leaves out {}: never chosen in this run",
            path.display(),
            names.join(", ")
        );
    }
    Ok(loaded)
}

/// Command-line overrides of a hierarchy file's planner and shield (`wisemove
/// evaluate` and `wisemove episode`, both with `--hierarchy`, and `wisemove demo`;
/// how they combine with the file is [`Overrides`]'s). A command that can run
/// without a hierarchy refuses them there itself.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PlannerArgs {
    /// Plan with Monte Carlo tree search, K simulations per decision (overrides the
    /// file's planner; 0: no search, the high-level policy's choice).
    #[arg(long, value_name = "K")]
    mcts_iterations: Option<u32>,
    /// MCTS: options per simulated path at most (default: the file's, else 5).
    #[arg(long, value_name = "D")]
    mcts_depth: Option<u32>,
    /// MCTS: PUCT exploration constant (default: the file's, else 1.4).
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    mcts_exploration: Option<f64>,
    /// Run the option shield: the file's `shield` block, or the default one if it
    /// has none (8 copies, 30 steps, any unsafe copy vetoes, fallback Stop).
    #[arg(long, conflicts_with = "no_shield")]
    shield: bool,
    /// Turn off the file's shield.
    #[arg(long)]
    no_shield: bool,
    /// The prediction model MCTS and the shield simulate: oracle (a re-seeded copy
    /// of the true world), believed (rebuilt from what the ego observes, the hidden
    /// rest drawn from the believed scenario, what it cannot see filled from the
    /// believed traffic), believed_seen_only (the same, trusting what it sees) or
    /// constant_velocity (default: the file's, else believed).
    #[arg(long, value_name = "MODEL", value_parser = parse_model)]
    model: Option<PredictionModel>,
}

/// `--model NAME`.
pub fn parse_model(name: &str) -> Result<PredictionModel, String> {
    PredictionModel::from_name(name)
}

impl PlannerArgs {
    /// The overrides given.
    fn overrides(&self) -> Overrides {
        Overrides {
            iterations: self.mcts_iterations,
            depth: self.mcts_depth,
            exploration: self.mcts_exploration,
            shield: match (self.shield, self.no_shield) {
                (true, _) => Some(ShieldOverride::On),
                (_, true) => Some(ShieldOverride::Off),
                _ => None,
            },
            model: self.model,
        }
    }

    /// Whether any planner or shield flag was given.
    pub fn is_set(&self) -> bool {
        self.overrides().is_set()
    }

    /// These overrides as command-line flags (each with a leading space; empty
    /// when none was given), to repeat them in a replay command.
    pub fn flags(&self) -> String {
        let mut text = String::new();
        if let Some(k) = self.mcts_iterations {
            text.push_str(&format!(" --mcts-iterations {k}"));
        }
        if let Some(d) = self.mcts_depth {
            text.push_str(&format!(" --mcts-depth {d}"));
        }
        if let Some(c) = self.mcts_exploration {
            text.push_str(&format!(" --mcts-exploration {c}"));
        }
        if self.shield {
            text.push_str(" --shield");
        }
        if self.no_shield {
            text.push_str(" --no-shield");
        }
        if let Some(m) = self.model {
            text.push_str(&format!(" --model {m}"));
        }
        text
    }

    /// The planning to use: the file's planner and shield with these overrides,
    /// checked against the hierarchy's `options`; an error names the flag when the
    /// value came from it, else the file.
    pub fn planning(
        &self,
        config: &HierarchyConfig,
        options: OptionMask,
        path: &Path,
    ) -> anyhow::Result<Planning> {
        self.overrides()
            .apply(&config.planning(), options)
            .map_err(|e| match e {
                OverrideError::Value { which, message } => {
                    let flag = match which {
                        Override::Iterations => "--mcts-iterations",
                        Override::Depth => "--mcts-depth",
                        Override::Exploration => "--mcts-exploration",
                    };
                    anyhow::anyhow!("{flag}: {message}")
                }
                OverrideError::NoMcts => anyhow::anyhow!(
                    "--mcts-depth/--mcts-exploration: hierarchy file {} has no MCTS planner; give --mcts-iterations K",
                    path.display()
                ),
                OverrideError::File(e) => {
                    anyhow::Error::new(e).context(format!("hierarchy file {}", path.display()))
                }
            })
    }
}

/// One recorded episode of a hierarchy: its trace (ended, with an outcome line) and
/// the number of option executions.
pub struct Recorded {
    /// The trace; its outcome line is set.
    pub trace: wisemove_worlds::trace::Trace,
    /// Option executions in the episode.
    pub options_run: u32,
}

/// Runs one episode of the hierarchy in `path` with `seed`, the file's planner
/// (with `planner`'s overrides) choosing the options, and records it.
pub fn record(path: &Path, planner: &PlannerArgs, seed: u64) -> anyhow::Result<Recorded> {
    let Loaded { config, hierarchy } = load_hierarchy(path)?;
    let planning = planner.planning(&config, hierarchy.options(), path)?;
    let mut decider = Planner::new(&planning, hierarchy.options())?;
    let mut world = World::new(config.scenario.clone())?;
    let result = run_hierarchy_episode_with(&hierarchy, &mut world, seed, true, &mut decider)?;
    let trace = result.trace.context("the episode was not recorded")?;
    anyhow::ensure!(trace.outcome.is_some(), "the episode did not end");
    Ok(Recorded {
        trace,
        options_run: result.options_run,
    })
}

/// Runs one episode of the hierarchy in `path` with `seed` ([`record`]); writes the
/// trace, GIF and HTML replay staged in `outputs`; prints the outcome (and writes it
/// to `json`).
pub fn run(
    path: &Path,
    planner: &PlannerArgs,
    seed: u64,
    outputs: EpisodeOutputs,
    json: Option<&JsonTarget>,
) -> anyhow::Result<()> {
    let Recorded { trace, options_run } = record(path, planner, seed)?;
    let outcome = trace.outcome.as_ref().context("the episode did not end")?;
    outputs.write(&trace)?;
    if let Some(j) = json {
        j.write(outcome)?;
    }
    writeln!(
        summary_stream(json),
        "seed {seed}: {} after {} steps, {options_run} options run ({})",
        outcome.outcome,
        outcome.steps,
        outcome.reason
    )?;
    Ok(())
}
