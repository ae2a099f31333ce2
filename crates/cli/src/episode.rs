//! `wisemove episode`: run the world with a programmed or random ego driver.
//!
//! One episode (default): prints its outcome and, with `--trace`, writes it as JSON
//! Lines (and with `--gif`/`--html`, renders it). Summary mode (`--episodes N`): runs
//! N episodes with seeds S, S+1, ... and prints the outcome counts.

use std::fs;
use std::path::{Path, PathBuf};

use std::io::Write;

use anyhow::{bail, Context};
use clap::ValueEnum;
use wisemove_worlds::episode::{outcome_counts, record_episode, EgoDriverKind};
use wisemove_worlds::render::{self, RenderOptions};
use wisemove_worlds::trace::Trace;
use wisemove_worlds::{Scenario, World};

use crate::output::{summary_stream, JsonTarget, Outputs};

/// Arguments of `wisemove episode`.
#[derive(clap::Args)]
pub struct Args {
    /// Who drives the ego (not with --hierarchy, whose options drive) [default:
    /// programmed; `aggressive` is its old name].
    #[arg(long, value_enum, conflicts_with = "hierarchy")]
    driver: Option<Driver>,
    /// Seed of the (first) episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Scenario file (JSON; missing fields take their defaults, unknown ones are
    /// errors). Not with --hierarchy: a hierarchy file names its own scenario.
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
    /// Summary mode: run this many episodes (seeds S to S+N-1) and print the
    /// outcome counts.
    #[arg(long, value_name = "N", conflicts_with = "hierarchy")]
    episodes: Option<u64>,
    /// Write the result (the outcome, or the counts in summary mode) as JSON to
    /// FILE; `-` or no value: print it on stdout (the summary then goes to stderr).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    json: Option<PathBuf>,
    /// Drive the ego with this hierarchy of options (JSON) instead of --driver.
    #[arg(long, value_name = "FILE.json")]
    hierarchy: Option<PathBuf>,
    /// With --hierarchy: planner overrides.
    #[command(flatten)]
    planner: crate::hierarchy_episode::PlannerArgs,
}

/// The outputs of one recorded episode, checked and staged before it runs.
pub struct EpisodeOutputs {
    outs: Outputs,
    trace: Option<(PathBuf, PathBuf)>,
    gif: Option<(PathBuf, PathBuf)>,
    html: Option<(PathBuf, PathBuf)>,
}

impl EpisodeOutputs {
    /// Checks and stages `--trace`, `--gif` and `--html` (before the episode runs).
    pub fn plan(
        trace: Option<&Path>,
        gif: Option<&Path>,
        html: Option<&Path>,
    ) -> anyhow::Result<EpisodeOutputs> {
        let mut outs = Outputs::new();
        let mut stage = |p: Option<&Path>, what: &str| -> anyhow::Result<_> {
            p.map(|p| Ok((p.to_path_buf(), outs.file(p, what)?)))
                .transpose()
        };
        let trace = stage(trace, "--trace")?;
        let gif = stage(gif, "--gif")?;
        let html = stage(html, "--html")?;
        Ok(EpisodeOutputs {
            outs,
            trace,
            gif,
            html,
        })
    }

    /// Writes every output of `t` to its staged file, then puts them all in place;
    /// on any error none is left.
    pub fn write(self, t: &Trace) -> anyhow::Result<()> {
        if let Some((path, stage)) = &self.trace {
            let mut out = std::io::BufWriter::new(
                fs::File::create(stage).with_context(|| format!("writing {}", path.display()))?,
            );
            t.write_jsonl(&mut out)
                .and_then(|()| out.into_inner().map_err(|e| e.into_error()))
                .and_then(|f| f.sync_all())
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if let Some((_, stage)) = &self.gif {
            render::write_gif(t, stage, &RenderOptions::default())?;
        }
        if let Some((_, stage)) = &self.html {
            render::write_html(t, stage)?;
        }
        let written: Vec<PathBuf> = [&self.trace, &self.gif, &self.html]
            .into_iter()
            .flatten()
            .map(|(p, _)| p.clone())
            .collect();
        self.outs.commit()?;
        for p in written {
            eprintln!("wrote {}", p.display());
        }
        Ok(())
    }
}

/// The seeds `seed` to `seed + n - 1`, or an error when the last is past `u64::MAX`.
pub fn seed_range(seed: u64, n: u64) -> anyhow::Result<(u64, u64)> {
    let last = n
        .checked_sub(1)
        .and_then(|k| seed.checked_add(k))
        .with_context(|| {
            format!(
                "--seed {seed} with {n} episodes: the last seed would be past {} (u64::MAX)",
                u64::MAX
            )
        })?;
    Ok((seed, last))
}

/// The ego drivers of the command line.
#[derive(Clone, Copy, ValueEnum)]
enum Driver {
    /// The programmed, rule-following driver.
    #[value(alias = "aggressive")]
    Programmed,
    /// Uniformly random inputs.
    Random,
}

impl From<Driver> for EgoDriverKind {
    fn from(d: Driver) -> Self {
        match d {
            Driver::Programmed => EgoDriverKind::Programmed,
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
    let json = JsonTarget::from_arg(args.json.as_deref());
    if let Some(j) = &json {
        j.check()?;
    }
    if let Some(h) = &args.hierarchy {
        if args.scenario.is_some() {
            bail!(
                "--scenario: a hierarchy file names its own scenario (its \"scenario\" field); \
                 drop --scenario or edit {}",
                h.display()
            );
        }
        let outputs = EpisodeOutputs::plan(
            args.trace.as_deref(),
            args.gif.as_deref(),
            args.html.as_deref(),
        )?;
        return crate::hierarchy_episode::run(h, &args.planner, args.seed, outputs, json.as_ref());
    }
    if args.planner.is_set() {
        bail!("--mcts-iterations/--mcts-depth/--mcts-exploration plan over a hierarchy: give --hierarchy FILE");
    }
    let scenario = load_scenario(args.scenario.as_deref())?;
    let mut world = World::new(scenario)?;
    let kind = EgoDriverKind::from(args.driver.unwrap_or(Driver::Programmed));
    let mut say = summary_stream(json.as_ref());
    if let Some(n) = args.episodes {
        if args.trace.is_some() || args.gif.is_some() || args.html.is_some() {
            bail!("--episodes (summary mode) writes no trace: drop --trace/--gif/--html");
        }
        if n == 0 {
            bail!("--episodes must be at least 1");
        }
        let (first, last) = seed_range(args.seed, n)?;
        let c = outcome_counts(&mut world, kind, args.seed, n)?;
        let pct = |k: u64| 100.0 * k as f64 / c.episodes.max(1) as f64;
        let mut text = format!(
            "{} episodes, driver {kind}, seeds {first} to {last}\n",
            c.episodes
        );
        for (name, k) in [
            ("success  ", c.outcomes.success),
            ("collision", c.outcomes.collision),
            ("violation", c.outcomes.violation),
            ("timeout  ", c.outcomes.timeout),
        ] {
            text.push_str(&format!("{name} {k:6} ({:5.1}%)\n", pct(k)));
        }
        text.push_str(&format!(
            "mean steps {:.1}\n",
            c.steps as f64 / c.episodes.max(1) as f64
        ));
        text.push_str(&format!("{}\n", c.interaction.describe()));
        if let Some(j) = &json {
            j.write(&c)?;
        }
        write!(say, "{text}")?;
        return Ok(());
    }

    let outputs = EpisodeOutputs::plan(
        args.trace.as_deref(),
        args.gif.as_deref(),
        args.html.as_deref(),
    )?;
    let trace = record_episode(&mut world, kind, args.seed)?;
    let outcome = trace.outcome.clone().context("the episode did not end")?;
    outputs.write(&trace)?;
    if let Some(j) = &json {
        j.write(&outcome)?;
    }
    writeln!(
        say,
        "seed {}: {} after {} steps ({})",
        args.seed, outcome.outcome, outcome.steps, outcome.reason
    )?;
    Ok(())
}
