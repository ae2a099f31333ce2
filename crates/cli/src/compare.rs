//! `wisemove compare`: a grid of planners on the same episodes, each without and
//! with the runtime shield: for every `--hierarchy H`, its high-level policy
//! alone and with MCTS at every `--mcts` budget; the programmed hierarchy; a
//! random high level over the programmed options (the grid and its measures:
//! [`wisemove_experiments::compare`]). Prints one table per scenario (success,
//! LTL violation, collision, timeout, mean time to the goal of the successes, the
//! decisions the shield vetoed at, mean and 99th-percentile milliseconds per
//! decision), writes the report with `--json` and the chart with `--plot`.
//!
//! `--scenario FILE` (repeatable) runs the whole grid on each scenario instead of
//! the hierarchies' own (`configs/stress/*.json` are shipped scenario shifts).
//! Everything but the timings depends only on `--seed`, whatever `--jobs`; the
//! timings are wall clock on this machine (use `--jobs 1` for per-core figures).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use wisemove_experiments::compare::{
    grid, render_table, run_grid, Baselines, ComparePlan, Entrant, ScenarioSpec,
};

use crate::episode::{load_scenario, seed_range};
use crate::hierarchy_episode::{load_hierarchy, Loaded};
use crate::output::{check_writable, summary_stream, write_atomically, JsonTarget};
use crate::progress::{CountProgress, Ticker};

/// Arguments of `wisemove compare`.
#[derive(clap::Args)]
pub struct Args {
    /// A hierarchy file whose planners to compare (repeatable; at least one).
    #[arg(long, value_name = "FILE.json", required = true)]
    hierarchy: Vec<PathBuf>,
    /// Run the grid on this scenario file instead of each hierarchy's own
    /// (repeatable: the grid runs on each; e.g. configs/stress/*.json).
    #[arg(long, value_name = "FILE.json")]
    scenario: Vec<PathBuf>,
    /// Episodes per row (seeds S to S+N-1; at least 1).
    #[arg(long, default_value_t = 300)]
    episodes: u64,
    /// Seed of the first episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// MCTS budgets of the search rows, iterations per decision, comma-separated
    /// (each at least 1; 0, no search, is the high-level row every hierarchy has).
    #[arg(
        long,
        value_name = "K,K,...",
        value_delimiter = ',',
        default_value = "10,100,1000"
    )]
    mcts: Vec<u32>,
    /// Only the rows without the shield (default: every row without and with).
    #[arg(long)]
    no_shield_rows: bool,
    /// Run every row that simulates (MCTS, the shield) under each of these
    /// prediction models, comma-separated: oracle, believed, believed_seen_only, constant_velocity
    /// (default: each row's own, as its file says; believed where it says none).
    #[arg(long, value_name = "MODEL,...", value_delimiter = ',', value_parser = crate::hierarchy_episode::parse_model)]
    model: Vec<wisemove_worlds::PredictionModel>,
    /// Worker threads (at least 1): episodes run in parallel; only the timings
    /// change (threads sharing cores slow each other's decisions).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Write the report as JSON to FILE; `-` or no value: print it on stdout (the
    /// tables then go to stderr).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    json: Option<PathBuf>,
    /// Write the chart (safety failures against time to the goal and against
    /// milliseconds per decision) as a PNG to FILE.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.hierarchy.is_empty() {
        bail!("--hierarchy: give at least one hierarchy file");
    }
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    if args.jobs == 0 {
        bail!("--jobs 0: give at least 1 (worker threads)");
    }
    let (first, last) = seed_range(args.seed, args.episodes)?;
    let json = JsonTarget::from_arg(args.json.as_deref());
    if let Some(j) = &json {
        j.check()?;
    }
    if let Some(p) = &args.plot {
        check_writable(p, "--plot")?;
        if let Some(JsonTarget::File(j)) = &json {
            if std::path::absolute(j).ok() == std::path::absolute(p).ok() {
                bail!("--plot {}: the same path as --json", p.display());
            }
        }
    }
    let mut entrants = Vec::new();
    for (path, name) in args
        .hierarchy
        .iter()
        .zip(wisemove_experiments::compare::entrant_names(
            &args.hierarchy,
        ))
    {
        let Loaded { config, hierarchy } = load_hierarchy(path)?;
        let scenario = config.scenario.clone();
        entrants.push(Entrant {
            name,
            planning: config.planning(),
            hierarchy,
            scenario,
        });
    }
    let mut scenarios = Vec::new();
    for path in &args.scenario {
        scenarios.push(ScenarioSpec {
            name: path.display().to_string(),
            scenario: load_scenario(Some(path)).map_err(|e| e.context("--scenario"))?,
        });
    }
    let plan = ComparePlan {
        episodes: args.episodes,
        seed: args.seed,
        jobs: args.jobs,
        mcts: args.mcts.clone(),
        shield_rows: !args.no_shield_rows,
        models: args.model.clone(),
    };
    let baselines = Baselines::build()?;
    let groups = grid(&entrants, &scenarios, &baselines, &plan).map_err(|e| {
        // the plan's messages name its fields; give them their flags
        match e {
            wisemove_experiments::compare::CompareError::Plan(m) if m.starts_with("mcts") => {
                anyhow::anyhow!("--{m}")
            }
            wisemove_experiments::compare::CompareError::Plan(m) if m.starts_with("models") => {
                anyhow::anyhow!("--model{}", &m["models".len()..])
            }
            e => e.into(),
        }
    })?;
    let rows: u64 = groups.iter().map(|g| g.rows.len() as u64).sum();
    let ticker = Ticker::new(
        format!("compare {rows} rows"),
        "episodes",
        rows * args.episodes,
        None,
    );
    let start = Instant::now();
    let tick = CountProgress { ticker: &ticker };
    let report = run_grid(&groups, &plan, &tick)?;
    ticker.clear();
    let seconds = start.elapsed().as_secs_f64();
    let mut say = summary_stream(json.as_ref());
    write!(say, "{}", render_table(&report))?;
    writeln!(
        say,
        "seeds {first} to {last}; time to goal: mean over the successes; vetoed: decisions at \
         which the shield vetoed an option; ms per decision: wall clock on {} thread{} \
         (not reproducible); the whole comparison took {seconds:.0} s",
        args.jobs,
        if args.jobs == 1 { "" } else { "s" }
    )?;
    if let Some(p) = &args.plot {
        let png = wisemove_experiments::plot::compare_png(&report)?;
        write_atomically(p, |out| out.write_all(&png))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(j) = &json {
        j.write(&report)?;
    }
    Ok(())
}
