//! `wisemove episode`: run the world with a programmed or random ego driver.
//!
//! One episode (default): prints its outcome and, with `--trace`, writes it as JSON
//! Lines (and with `--gif`/`--html`, renders it). Summary mode (`--episodes N`): runs
//! N episodes with seeds S, S+1, ... and prints the outcome counts.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::ValueEnum;
use wisemove_worlds::episode::{outcome_counts, record_episode, EgoDriverKind};
use wisemove_worlds::render::{self, RenderOptions};
use wisemove_worlds::{Scenario, World};

/// Arguments of `wisemove episode`.
#[derive(clap::Args)]
pub struct Args {
    /// Who drives the ego.
    #[arg(long, value_enum, default_value = "aggressive")]
    driver: Driver,
    /// Seed of the (first) episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Scenario file (JSON; missing fields take their defaults, unknown ones are errors).
    #[arg(long, value_name = "FILE.json")]
    scenario: Option<PathBuf>,
    /// Write the episode as JSON Lines here.
    #[arg(long, value_name = "FILE.jsonl")]
    trace: Option<PathBuf>,
    /// Render the episode as an animated GIF here.
    #[arg(long, value_name = "FILE.gif")]
    gif: Option<PathBuf>,
    /// Render the episode as a self-contained HTML replay page here.
    #[arg(long, value_name = "FILE.html")]
    html: Option<PathBuf>,
    /// Summary mode: run this many episodes (seeds S, S+1, ...) and print the outcome counts.
    #[arg(long, value_name = "N")]
    episodes: Option<u64>,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
    /// Drive the ego with this hierarchy of options (JSON) instead of --driver.
    #[arg(long, value_name = "FILE.json", conflicts_with_all = ["episodes", "scenario"])]
    hierarchy: Option<PathBuf>,
    /// With --hierarchy: planner overrides.
    #[command(flatten)]
    planner: crate::hierarchy_episode::PlannerArgs,
}

/// The ego drivers of the command line.
#[derive(Clone, Copy, ValueEnum)]
enum Driver {
    /// The programmed, rule-following driver.
    Aggressive,
    /// Uniformly random inputs.
    Random,
}

impl From<Driver> for EgoDriverKind {
    fn from(d: Driver) -> Self {
        match d {
            Driver::Aggressive => EgoDriverKind::Aggressive,
            Driver::Random => EgoDriverKind::Random,
        }
    }
}

/// Reads and checks a scenario file, or the defaults.
pub fn load_scenario(path: Option<&Path>) -> anyhow::Result<Scenario> {
    match path {
        None => Ok(Scenario::default()),
        Some(p) => {
            let text = fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Scenario::from_json(&text).with_context(|| format!("scenario file {}", p.display()))
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(h) = &args.hierarchy {
        let (t, g, w) = (
            args.trace.as_deref(),
            args.gif.as_deref(),
            args.html.as_deref(),
        );
        return crate::hierarchy_episode::run(h, &args.planner, args.seed, t, g, w, args.json);
    }
    let scenario = load_scenario(args.scenario.as_deref())?;
    let mut world = World::new(scenario)?;
    let kind = EgoDriverKind::from(args.driver);
    if let Some(n) = args.episodes {
        if args.trace.is_some() || args.gif.is_some() || args.html.is_some() {
            bail!("--episodes (summary mode) writes no trace: drop --trace/--gif/--html");
        }
        let c = outcome_counts(&mut world, kind, args.seed, n)?;
        if args.json {
            println!("{}", serde_json::to_string(&c)?);
        } else {
            let pct = |k: u64| 100.0 * k as f64 / c.episodes.max(1) as f64;
            println!(
                "{} episodes, driver {kind}, seeds {}..{}",
                c.episodes,
                args.seed,
                args.seed.wrapping_add(n)
            );
            println!("success   {:6} ({:5.1}%)", c.success, pct(c.success));
            println!("collision {:6} ({:5.1}%)", c.collision, pct(c.collision));
            println!("violation {:6} ({:5.1}%)", c.violation, pct(c.violation));
            println!("timeout   {:6} ({:5.1}%)", c.timeout, pct(c.timeout));
            println!(
                "mean steps {:.1}",
                c.steps as f64 / c.episodes.max(1) as f64
            );
            println!("{}", c.interaction.describe());
        }
        return Ok(());
    }

    let trace = record_episode(&mut world, kind, args.seed)?;
    if let Some(path) = &args.trace {
        crate::output::write_atomically(path, |out| trace.write_jsonl(out))?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &args.gif {
        render::write_gif(&trace, path, &RenderOptions::default())?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &args.html {
        render::write_html(&trace, path)?;
        eprintln!("wrote {}", path.display());
    }
    let outcome = trace.outcome.as_ref().context("the episode did not end")?;
    if args.json {
        println!("{}", serde_json::to_string(outcome)?);
    } else {
        println!(
            "seed {}: {} after {} steps ({})",
            args.seed, outcome.outcome, outcome.steps, outcome.reason
        );
    }
    Ok(())
}
