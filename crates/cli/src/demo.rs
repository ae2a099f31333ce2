//! `wisemove demo`: one episode of the shipped learned hierarchy
//! (`configs/learned.json`: five DDPG options, the DQN high level, MCTS), its outcome
//! and the options chosen printed, its replay written as a GIF, an HTML page and a
//! JSON Lines trace.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use wisemove_worlds::trace::OptionSegment;

use crate::episode::EpisodeOutputs;
use crate::hierarchy_episode::{record, PlannerArgs, Recorded};

/// Arguments of `wisemove demo`.
#[derive(clap::Args)]
pub struct Args {
    /// The hierarchy to run (its file names the policies and the planner).
    #[arg(long, value_name = "FILE.json", default_value = "configs/learned.json")]
    hierarchy: PathBuf,
    /// Seed of the episode (the default, with the shipped policies: Stop behind a
    /// leader, Wait for crossing traffic, then through).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Folder for `demo.gif`, `demo.html` and `demo.jsonl` (created if missing;
    /// files of an earlier demo there are replaced).
    #[arg(long, value_name = "DIR", default_value = "demo")]
    out: PathBuf,
    /// Planner overrides.
    #[command(flatten)]
    planner: PlannerArgs,
}

/// The demo's default episode.
const DEFAULT_SEED: u64 = 6;

/// Runs the demo. A folder `--out` that this run created is removed again when the
/// run fails, so a failed demo leaves nothing behind.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.out.exists() && !args.out.is_dir() {
        anyhow::bail!("--out {}: not a folder", args.out.display());
    }
    let created = !args.out.exists();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out {}: cannot create the folder", args.out.display()))?;
    let result = run_into(&args);
    if result.is_err() && created {
        // Only an empty folder goes: staged outputs are already cleaned up.
        let _ = std::fs::remove_dir(&args.out);
    }
    result
}

fn run_into(args: &Args) -> anyhow::Result<()> {
    let gif = args.out.join("demo.gif");
    let html = args.out.join("demo.html");
    let trace_path = args.out.join("demo.jsonl");
    let outputs = EpisodeOutputs::plan(Some(&trace_path), Some(&gif), Some(&html))?;
    let Recorded { trace, options_run } = record(&args.hierarchy, &args.planner, args.seed)?;
    let outcome = trace.outcome.as_ref().context("the episode did not end")?;
    let dt = trace.header.dt;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{} (seed {}): {} after {} steps ({:.1} s), {options_run} options run: {}",
        args.hierarchy.display(),
        args.seed,
        outcome.outcome,
        outcome.steps,
        outcome.steps as f64 * dt,
        outcome.reason
    )?;
    for segment in trace.option_segments() {
        writeln!(out, "  {}", describe(&segment, dt))?;
    }
    drop(out);
    outputs.write(&trace)
}

/// `Stop      2.3 s – 4.1 s  (1 decision)`.
fn describe(s: &OptionSegment, dt: f64) -> String {
    let decisions = match s.decisions {
        0 => String::new(),
        1 => "  (1 decision)".to_owned(),
        n => format!("  ({n} decisions)"),
    };
    format!(
        "{:<10} {:>5.1} s - {:>5.1} s{decisions}",
        s.option,
        s.first_step as f64 * dt,
        (s.last_step + 1) as f64 * dt,
    )
}
