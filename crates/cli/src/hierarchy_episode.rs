//! `wisemove episode --hierarchy FILE`: one episode driven by a hierarchy of
//! options; the trace's step lines name the running option.

use std::path::Path;

use anyhow::Context;
use wisemove_options::{run_hierarchy_episode, Hierarchy, HierarchyConfig, PolicyRef};
use wisemove_worlds::render::{self, RenderOptions};
use wisemove_worlds::World;

/// Loads a hierarchy file and builds its policies (learned ones from their policy
/// files).
pub fn load_hierarchy(path: &Path) -> anyhow::Result<(HierarchyConfig, Hierarchy)> {
    let config = HierarchyConfig::load(path)?;
    if let wisemove_options::PlannerConfig::Mcts { .. } = config.planner {
        anyhow::bail!(
            "hierarchy file {}: planner `mcts` needs the backends crate's MCTS — not yet available",
            path.display()
        );
    }
    let learned = config
        .option_policies()
        .any(|(_, p)| matches!(p, PolicyRef::Learned(_)))
        || matches!(config.high_level.policy, PolicyRef::Learned(_));
    let hierarchy = wisemove_backends::learned::build_hierarchy(&config).with_context(|| {
        format!(
            "hierarchy file {}{}",
            path.display(),
            if learned { " (learned policy)" } else { "" }
        )
    })?;
    Ok((config, hierarchy))
}

/// Runs one episode of the hierarchy in `path` with `seed`; writes the trace, GIF
/// and HTML replay where asked; prints the outcome.
pub fn run(
    path: &Path,
    seed: u64,
    trace: Option<&Path>,
    gif: Option<&Path>,
    html: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let (config, hierarchy) = load_hierarchy(path)?;
    let scenario = config
        .scenario()
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("scenario of {}", path.display()))?;
    let mut world = World::new(scenario)?;
    let result = run_hierarchy_episode(&hierarchy, &mut world, seed, true)?;
    let t = result
        .trace
        .as_ref()
        .context("the episode was not recorded")?;
    if let Some(p) = trace {
        crate::episode::write_atomically(p, |out| t.write_jsonl(out))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(p) = gif {
        render::write_gif(t, p, &RenderOptions::default())?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(p) = html {
        render::write_html(t, p)?;
        eprintln!("wrote {}", p.display());
    }
    let outcome = t.outcome.as_ref().context("the episode did not end")?;
    if json {
        println!("{}", serde_json::to_string(outcome)?);
    } else {
        println!(
            "seed {seed}: {} after {} steps, {} options run ({})",
            outcome.outcome, outcome.steps, result.options_run, outcome.reason
        );
    }
    Ok(())
}
