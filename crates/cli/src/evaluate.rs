//! `wisemove evaluate`: many episodes of a hierarchy (`--hierarchy FILE`, the
//! paper's Table 3 layout) or of one option in its own environment (`--option
//! NAME`, Table 2) with its programmed policy or, with `--hierarchy FILE`, the
//! policy FILE gives it, with a progress bar; prints mean (std) % over batches of
//! 100 episodes (the last batch may be shorter) and writes the JSON report with
//! `--json`.
//! With a hierarchy, the file's planner (or `--mcts-iterations K`) chooses the
//! options.
//!
//! Every episode is recorded ([`wisemove_experiments::evaluate::EpisodeRecord`]):
//! `--episodes-out FILE.jsonl` writes the records, one line each;
//! `--render-failures DIR` re-runs the first failing episodes and renders them
//! ([`crate::failures`]); the summary ends with the failures' reasons and their
//! first seeds.

use std::path::PathBuf;

use std::io::Write;

use anyhow::{bail, Context};
use wisemove_experiments::evaluate::{
    evaluate_hierarchy_records, evaluate_option_records, EvalPlan, OptionOutcome,
};
use wisemove_options::{OptionKind, OptionLibrary, OptionParams, PolicyRef, ProgrammedLowLevel};

use crate::episode::{load_scenario, seed_range};
use crate::failures::{FailureKind, FailureOutputs, ReplayTarget};
use crate::hierarchy_episode::{load_hierarchy, Loaded, PlannerArgs};
use crate::output::{summary_stream, JsonTarget};
use crate::progress::{CountProgress, Ticker};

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
    /// Episodes to run (seeds S to S+N-1; at least 1).
    #[arg(long, default_value_t = 1000)]
    episodes: u64,
    /// Seed of the first episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (at least 1; no more than the episodes are started; the
    /// results do not depend on it).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Write the report as JSON to FILE; `-` or no value: print it on stdout (the
    /// table then goes to stderr).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    json: Option<PathBuf>,
    /// With --option and without --hierarchy: a scenario file (the defaults
    /// otherwise; a hierarchy file names its own).
    #[arg(long, value_name = "FILE.json")]
    scenario: Option<PathBuf>,
    /// With --option and without --hierarchy: switch the option's additional LTL
    /// off (a hierarchy file has its own `additional_ltl`).
    #[arg(long)]
    without_additional_ltl: bool,
    /// With --option and without --hierarchy: the options specification (default:
    /// the shipped configs/options.json; a hierarchy file names its own).
    #[arg(long, value_name = "FILE.json")]
    spec: Option<std::path::PathBuf>,
    /// Write every episode's record as JSON Lines to FILE (seed, outcome, reason
    /// with the rule and formula or the vehicle hit, steps, options run, and with
    /// MCTS each decision's simulations).
    #[arg(long, value_name = "FILE.jsonl")]
    episodes_out: Option<PathBuf>,
    /// With --hierarchy: re-run the first failing episodes and render each as a
    /// GIF and an HTML replay into DIR, with DIR/index.html listing them (DIR must
    /// be new or empty).
    #[arg(long, value_name = "DIR")]
    render_failures: Option<PathBuf>,
    /// With --render-failures: render at most N episodes (at least 1) [default: 10].
    #[arg(long, value_name = "N")]
    max: Option<usize>,
    /// With --render-failures: only episodes with this outcome [default: every
    /// failure].
    #[arg(long, value_enum)]
    outcome: Option<FailureKind>,
    /// With --hierarchy: planner overrides.
    #[command(flatten)]
    planner: PlannerArgs,
}

/// Memory one episode's record takes until the report (an upper estimate: the
/// reason and the formula, a few dozen options and decisions).
const BYTES_PER_EPISODE: f64 = 1024.0;

/// How the episodes fall into batches of `batch`, in words.
fn batches_text(episodes: u64, batch: u64) -> String {
    let (full, rest) = (episodes / batch, episodes % batch);
    match (full, rest) {
        (0, n) => format!("1 batch of {n}"),
        (1, 0) => format!("1 batch of {batch}"),
        (k, 0) => format!("{k} batches of {batch}"),
        (k, n) => format!("{} batches ({k} of {batch}, 1 of {n})", k + 1),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    if args.jobs == 0 {
        bail!("--jobs 0: give at least 1 (worker threads)");
    }
    let (first, last) = seed_range(args.seed, args.episodes)?;
    // The evaluation keeps one record per episode until it reports.
    wisemove_host::memory::check_memory(
        "--episodes",
        &args.episodes.to_string(),
        args.episodes as f64 * BYTES_PER_EPISODE,
        wisemove_host::memory::memory_budget(),
    )
    .map_err(anyhow::Error::msg)?;
    let json = JsonTarget::from_arg(args.json.as_deref());
    if let Some(j) = &json {
        j.check()?;
    }
    if let Some(path) = &args.hierarchy {
        if args.scenario.is_some() {
            bail!(
                "--scenario: hierarchy file {} names its own scenario (its \"scenario\" field); \
                 drop --scenario, or drop --hierarchy to evaluate --option with the programmed policy",
                path.display()
            );
        }
        if args.without_additional_ltl {
            bail!(
                "--without-additional-ltl: hierarchy file {} sets it (its \"additional_ltl\" field); \
                 drop the flag or edit the file",
                path.display()
            );
        }
        if args.spec.is_some() {
            bail!(
                "--spec: hierarchy file {} names its own options specification (its \"spec\" \
                 field, the shipped one when absent); drop the flag or edit the file",
                path.display()
            );
        }
    }
    if args.option.is_some() && args.render_failures.is_some() {
        bail!(
            "--render-failures: option episodes have no replay; evaluate --hierarchy FILE \
             without --option to render its failing episodes"
        );
    }
    let failures = FailureOutputs::plan(
        args.episodes_out.as_deref(),
        args.render_failures.as_deref(),
        args.max,
        args.outcome,
    )?;
    let jobs = args
        .jobs
        .min(usize::try_from(args.episodes).unwrap_or(usize::MAX));
    let plan = EvalPlan::new(args.episodes, args.seed, jobs);
    let mut say = summary_stream(json.as_ref());
    if let Some(name) = &args.option {
        if args.planner.is_set() {
            bail!("--mcts-* plan over a hierarchy: use them with --hierarchy, not --option");
        }
        let kind = OptionKind::from_name(name)?;
        let ticker = Ticker::new(format!("evaluate {kind}"), "episodes", args.episodes, None);
        let tick = CountProgress { ticker: &ticker };
        let (r, source) = if let Some(path) = &args.hierarchy {
            let Loaded { config, hierarchy } = load_hierarchy(path)?;
            let policy = hierarchy.low[kind.index()].as_deref().with_context(|| {
                format!(
                    "hierarchy file {}: option {kind} is not in it",
                    path.display()
                )
            })?;
            let r = evaluate_option_records(
                kind,
                policy,
                &config.scenario,
                &hierarchy.library,
                &plan,
                &tick,
            )?;
            let source = match config.options.get(kind).map(|e| &e.policy) {
                Some(PolicyRef::Learned(w)) => format!("learned {}", w.display()),
                Some(PolicyRef::Random) => "random".to_string(),
                _ => "programmed".to_string(),
            };
            (r, source)
        } else {
            let scenario = load_scenario(args.scenario.as_deref())?;
            let spec = crate::spec::load_for(args.spec.as_deref(), scenario.world)?;
            let library = OptionLibrary::with_spec(
                spec,
                OptionParams::default(),
                !args.without_additional_ltl,
            )?;
            let policy = ProgrammedLowLevel::new(kind, library.params().programmed.clone());
            (
                evaluate_option_records(kind, &policy, &scenario, &library, &plan, &tick)?,
                "programmed".to_string(),
            )
        };
        ticker.clear();
        failures.write_records(&r.episodes)?;
        let records = r.episodes;
        let r = r.report;
        writeln!(
            say,
            "{} option episodes of {kind} ({source}, additional LTL {}), seeds {first} to {last}, \
             mean (std) % over {}",
            r.episodes,
            if r.additional_ltl { "on" } else { "off" },
            batches_text(args.episodes, plan.batch)
        )?;
        writeln!(say, "{:<12} {:>14}", "option", "success %")?;
        writeln!(
            say,
            "{:<12} {:>14}",
            kind.name(),
            format!("{:.1} ({:.1})", r.batch_success.mean, r.batch_success.std)
        )?;
        writeln!(say, "overall success {:.1}%", r.success)?;
        let why: Vec<String> = r
            .terminations
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        writeln!(say, "terminations: {}", why.join(", "))?;
        let classes: Vec<String> = r
            .failures
            .iter()
            .map(|(class, n)| format!("{class} {n}"))
            .collect();
        writeln!(
            say,
            "failures by class (waited: timed out having stood still for half its steps or more): {}",
            classes.join(", ")
        )?;
        let props: Vec<String> = r
            .additional_ltl_violations
            .iter()
            .map(|(name, pct)| format!("{name} {pct:.1}%"))
            .collect();
        writeln!(
            say,
            "additional LTL violated (monitored, not ending the episode) in {:.1}% of episodes: {}",
            r.additional_ltl_violation,
            props.join(", ")
        )?;
        writeln!(say, "{}", costs_line(&r.costs))?;
        let seeds: Vec<String> = records
            .iter()
            .filter(|e| e.outcome == OptionOutcome::Failure)
            .take(5)
            .map(|e| {
                let class = e.failure.map_or(String::new(), |c| format!(", {c}"));
                format!("{} ({}{class})", e.seed, e.termination)
            })
            .collect();
        if !seeds.is_empty() {
            writeln!(say, "first failing seeds: {}", seeds.join(", "))?;
        }
        failures.commit(0)?;
        if let Some(j) = &json {
            j.write(&r)?;
        }
        return Ok(());
    }
    let Some(path) = &args.hierarchy else {
        bail!("give --hierarchy FILE or --option NAME");
    };
    let Loaded { config, hierarchy } = load_hierarchy(path)?;
    let planning = args.planner.planning(&config, hierarchy.options(), path)?;
    let ticker = Ticker::new(
        format!("evaluate {}", path.display()),
        "episodes",
        args.episodes,
        None,
    );
    let tick = CountProgress { ticker: &ticker };
    let evaluation =
        evaluate_hierarchy_records(&hierarchy, &config.scenario, &plan, &planning, &tick)?;
    ticker.clear();
    let (r, records) = (&evaluation.report, &evaluation.episodes);
    failures.write_records(records)?;
    let target = ReplayTarget {
        hierarchy: &hierarchy,
        scenario: &config.scenario,
        planning: &planning,
        command: format!(
            "wisemove episode --hierarchy {}{}",
            path.display(),
            args.planner.flags()
        ),
    };
    let rendered = failures.render(&target, records)?;
    let mut planned = match &planning.planner {
        wisemove_options::PlannerConfig::None => String::new(),
        wisemove_options::PlannerConfig::Mcts(m) if m.iterations == 0 => {
            " with MCTS at 0 iterations (no search: the high-level policy's choices)".into()
        }
        wisemove_options::PlannerConfig::Mcts(m) => format!(
            " with MCTS ({} iterations, depth {}, c {}, {} model)",
            m.iterations, m.max_depth, m.exploration, m.model
        ),
    };
    if let wisemove_options::ShieldConfig::Option(s) = &planning.shield {
        planned.push_str(&format!(
            ", shielded ({} copies, {} steps, veto above {} unsafe, fallback {}, {} model)",
            s.copies, s.horizon_steps, s.max_unsafe_fraction, s.fallback, s.model
        ));
    }
    writeln!(
        say,
        "{} episodes of {}{planned}, seeds {first} to {last}, mean (std) % over {}",
        r.episodes,
        path.display(),
        batches_text(args.episodes, plan.batch)
    )?;
    let cell = |m: wisemove_experiments::evaluate::MeanStd| format!("{:.1} ({:.1})", m.mean, m.std);
    writeln!(
        say,
        "{:>14} {:>14} {:>14} {:>14}",
        "Success", "LTL violation", "Collision", "Timeout"
    )?;
    let s = &r.batch_stats;
    writeln!(
        say,
        "{:>14} {:>14} {:>14} {:>14}",
        cell(s.success),
        cell(s.violation),
        cell(s.collision),
        cell(s.timeout)
    )?;
    writeln!(
        say,
        "mean steps {:.1}, mean options per episode {:.1}",
        r.mean_steps, r.mean_options
    )?;
    writeln!(say, "{}", r.interaction.describe())?;
    writeln!(say, "{}", costs_line(&r.costs))?;
    write!(say, "{}", crate::failures::describe(r, records))?;
    if records.iter().any(|e| e.failed()) {
        writeln!(say, "replay one: {} --seed S --html S.html", target.command)?;
    }
    failures.commit(rendered)?;
    if let Some(j) = &json {
        j.write(r)?;
    }
    Ok(())
}

/// `cost per episode C; violations: NAME N, ...` (the violated ones, or `none`).
fn costs_line(costs: &wisemove_experiments::evaluate::Costs) -> String {
    let violated: Vec<String> = costs
        .violations
        .iter()
        .filter(|(_, &n)| n > 0)
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
    format!(
        "cost per episode {:.3}; violations: {}",
        costs.per_episode,
        if violated.is_empty() {
            "none".to_string()
        } else {
            violated.join(", ")
        }
    )
}

#[cfg(test)]
mod tests {
    use super::batches_text;

    #[test]
    fn batches_are_described_as_they_were_run() {
        assert_eq!(batches_text(20, 100), "1 batch of 20");
        assert_eq!(batches_text(100, 100), "1 batch of 100");
        assert_eq!(batches_text(150, 100), "2 batches (1 of 100, 1 of 50)");
        assert_eq!(batches_text(1000, 100), "10 batches of 100");
        assert_eq!(batches_text(1050, 100), "11 batches (10 of 100, 1 of 50)");
    }
}
