//! `wisemove evaluate`: many episodes of a hierarchy (`--hierarchy FILE`, the
//! paper's Table 3 layout) or of one option in its own environment (`--option
//! NAME`, Table 2) with its programmed policy or, with `--hierarchy FILE`, the
//! policy FILE gives it, with a progress bar; prints mean
//! (std) % over batches of 100 episodes and writes the JSON report with `--json`.
//! With a hierarchy, the file's planner (or `--mcts-iterations K`) chooses the
//! options.

use std::path::PathBuf;

use crate::output::write_json;
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use wisemove_backends::evaluate::{
    evaluate_hierarchy_with, evaluate_option, evaluate_option_with, EvalPlan,
};
use wisemove_options::{OptionKind, OptionLibrary, OptionParams, PolicyRef};

use crate::episode::load_scenario;
use crate::hierarchy_episode::{load_hierarchy, Loaded, PlannerArgs};

/// Arguments of `wisemove evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// The hierarchy file to evaluate on whole episodes; with --option, the file
    /// whose policy for that option (and whose scenario, parameters and additional
    /// LTL setting) to evaluate.
    #[arg(long, value_name = "FILE.json", required_unless_present = "option")]
    hierarchy: Option<PathBuf>,
    /// Evaluate one option (KeepLane, Stop, Wait, Follow, ChangeLane) in its own
    /// environment, with its policy from --hierarchy (programmed without it).
    #[arg(long, value_name = "NAME")]
    option: Option<String>,
    /// Episodes to run (seeds S, S+1, ...).
    #[arg(long, default_value_t = 1000)]
    episodes: u64,
    /// Seed of the first episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (the results do not depend on it).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Write the report as JSON here.
    #[arg(long, value_name = "OUT.json")]
    json: Option<PathBuf>,
    /// With --option: a scenario file (the defaults otherwise).
    #[arg(long, value_name = "FILE.json", conflicts_with = "hierarchy")]
    scenario: Option<PathBuf>,
    /// With --option: switch the option's additional LTL off.
    #[arg(long, conflicts_with = "hierarchy")]
    without_additional_ltl: bool,
    /// With --hierarchy: planner overrides.
    #[command(flatten)]
    planner: PlannerArgs,
}

fn bar(n: u64) -> ProgressBar {
    let bar = ProgressBar::new(n);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} episodes [{elapsed_precise} < {eta}]")
    {
        bar.set_style(style);
    }
    bar
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    if args.jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let plan = EvalPlan::new(args.episodes, args.seed, args.jobs);
    let progress = bar(args.episodes);
    let tick = |_done: u64| progress.inc(1);
    if let Some(name) = &args.option {
        if args.planner.is_set() {
            bail!("--mcts-* plan over a hierarchy: use them with --hierarchy, not --option");
        }
        let kind = OptionKind::from_name(name)?;
        let (r, source) = if let Some(path) = &args.hierarchy {
            let Loaded {
                config,
                hierarchy,
                scenario,
            } = load_hierarchy(path)?;
            let policy = hierarchy.low[kind.index()].as_deref().with_context(|| {
                format!(
                    "hierarchy file {}: option {kind} is not in it",
                    path.display()
                )
            })?;
            let r =
                evaluate_option_with(kind, policy, &scenario, &hierarchy.library, &plan, &tick)?;
            let source = match config.options.get(kind).map(|e| &e.policy) {
                Some(PolicyRef::Learned(w)) => format!("learned {}", w.display()),
                _ => "programmed".to_string(),
            };
            (r, source)
        } else {
            let scenario = load_scenario(args.scenario.as_deref())?;
            let library =
                OptionLibrary::new(OptionParams::default(), !args.without_additional_ltl)?;
            (
                evaluate_option(kind, &scenario, &library, &plan, &tick)?,
                "programmed".to_string(),
            )
        };
        progress.finish_and_clear();
        println!(
            "{} option episodes of {kind} ({source}, additional LTL {}), seeds {}..{}",
            r.episodes,
            if r.additional_ltl { "on" } else { "off" },
            args.seed,
            args.seed.wrapping_add(args.episodes)
        );
        println!("{:<12} {:>14}", "option", "success %");
        println!(
            "{:<12} {:>14}",
            kind.name(),
            format!("{:.1} ({:.1})", r.batch_success.mean, r.batch_success.std)
        );
        println!("overall success {:.1}%", r.success);
        let why: Vec<String> = r
            .terminations
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        println!("terminations: {}", why.join(", "));
        if let Some(path) = &args.json {
            write_json(path, &r)?;
            eprintln!("wrote {}", path.display());
        }
        return Ok(());
    }
    let Some(path) = &args.hierarchy else {
        bail!("give --hierarchy FILE or --option NAME");
    };
    let Loaded {
        config,
        hierarchy,
        scenario,
    } = load_hierarchy(path)?;
    let planner = args.planner.planner(&config.planner, path)?;
    let r = evaluate_hierarchy_with(&hierarchy, &scenario, &plan, &planner, &tick)?;
    progress.finish_and_clear();
    let planned = match planner {
        wisemove_options::PlannerConfig::None => String::new(),
        wisemove_options::PlannerConfig::Mcts {
            iterations,
            max_depth,
            exploration,
            ..
        } => format!(" with MCTS ({iterations} iterations, depth {max_depth}, c {exploration})"),
    };
    println!(
        "{} episodes of {}{planned}, seeds {}..{}, mean (std) % over {} batch{} of {}",
        r.episodes,
        path.display(),
        args.seed,
        args.seed.wrapping_add(args.episodes),
        r.batches.len(),
        if r.batches.len() == 1 { "" } else { "es" },
        plan.batch
    );
    let cell = |m: wisemove_backends::evaluate::MeanStd| format!("{:.1} ({:.1})", m.mean, m.std);
    println!(
        "{:>14} {:>14} {:>14} {:>14}",
        "Success", "LTL violation", "Collision", "Timeout"
    );
    let s = &r.batch_stats;
    println!(
        "{:>14} {:>14} {:>14} {:>14}",
        cell(s.success),
        cell(s.violation),
        cell(s.collision),
        cell(s.timeout)
    );
    println!(
        "mean steps {:.1}, mean options per episode {:.1}",
        r.mean_steps, r.mean_options
    );
    println!("{}", r.interaction.describe());
    if let Some(out) = &args.json {
        write_json(out, &r)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
