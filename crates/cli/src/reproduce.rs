//! `wisemove reproduce table2|table3|ablation|constraints`: the paper's experiments by one command each
//! (the protocols live in `wisemove_experiments::reproduce`); this module parses the
//! arguments, shows progress (indicatif bars on a terminal, a plain line every few
//! seconds otherwise) and prints the tables beside the paper's numbers.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use wisemove_worlds::WorldKind;

use anyhow::bail;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use wisemove_experiments::reproduce::{
    ablation::{run_ablation, AblationPlan, ABLATION_CHART, ABLATION_FILE},
    constraints::{run_constraints, ConstraintsPlan, CONSTRAINTS_CHART, CONSTRAINTS_FILE},
    run_table2, run_table3, Resources, Table2Plan, Table3Plan,
};
use wisemove_experiments::runs::Selection;
use wisemove_options::{OptionKind, OptionParams, OptionsSpec, Profile};
use wisemove_rl::{Event, Progress, Unit};

/// Arguments of `wisemove reproduce`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    table: Table,
}

#[derive(clap::Subcommand)]
enum Table {
    /// Table 2: low-level policies trained with and without their additional LTL.
    Table2(Table2Args),
    /// Table 3: learned options and high level, evaluated without and with MCTS.
    Table3(Table3Args),
    /// One option trained with all its additional properties, each one removed in
    /// turn, and none (verdict profile): success and each property's violations
    /// (DIR/ablation.json, the table, and the bar chart DIR/ablation.png).
    Ablation(AblationArgs),
    /// One option trained with its additional LTL terminating, without it, and with
    /// its additional properties as costs under a Lagrangian limit (verdict
    /// profile): success, the properties' violations per episode, rules and
    /// collisions (DIR/constraints.json, the table, the chart DIR/constraints.png).
    Constraints(ConstraintsArgs),
}

/// Arguments of `wisemove reproduce constraints`.
#[derive(clap::Args)]
struct ConstraintsArgs {
    #[command(flatten)]
    protocol: OptionProtocolArgs,
    /// The Lagrangian arm's limit on the expected episode cost: additional
    /// properties violated per option episode (default 0.1).
    #[arg(long, value_name = "C")]
    cost_limit: Option<f32>,
    /// The Lagrangian arm's step size of λ per episode (default 0.05).
    #[arg(long, value_name = "LR")]
    lambda_lr: Option<f32>,
}

/// Arguments of `wisemove reproduce ablation`.
#[derive(clap::Args)]
struct AblationArgs {
    #[command(flatten)]
    protocol: OptionProtocolArgs,
    #[command(flatten)]
    setup: TrainingSetupArgs,
}

/// What the trials of `table2` and `ablation` train under: the profile, the
/// options specification and the options' constants.
#[derive(clap::Args)]
struct TrainingSetupArgs {
    /// Training profile: `verdict` (the paper's protocol: rewards from verdicts
    /// alone, the last policy kept), `shaped` (the hand-written shaping reward, the
    /// best policy on validation episodes kept) or `generic` (the verdicts'
    /// rewards plus one generic per-step penalty, `rewards.generic` of the
    /// params; the last policy kept).
    #[arg(long, default_value = "verdict", value_parser = crate::train_driving::profile_parser())]
    profile: Profile,
    /// The options specification every trial trains and is scored with (e.g.
    /// configs/paper/options.json; default the shipped configs/options.json).
    #[arg(long, value_name = "FILE.json")]
    spec: Option<PathBuf>,
    /// The options' constants as JSON, a hierarchy file's `params` (e.g.
    /// configs/paper/params.json; default the built-in defaults).
    #[arg(long, value_name = "FILE.json")]
    params: Option<PathBuf>,
}

/// [`TrainingSetupArgs`] read and checked: the spec against the paper's world.
struct TrainingSetup {
    profile: Profile,
    spec: Option<OptionsSpec>,
    params: Option<OptionParams>,
}

impl TrainingSetupArgs {
    /// Reads the files; a bad one is an error naming it and the field.
    fn resolve(&self) -> anyhow::Result<TrainingSetup> {
        // Table 2 and the ablations train on the default world
        let spec = match &self.spec {
            None => None,
            Some(path) => Some(crate::spec::load_for(Some(path), WorldKind::default())?),
        };
        Ok(TrainingSetup {
            profile: self.profile,
            spec,
            params: self
                .params
                .as_deref()
                .map(crate::train_driving::read_params)
                .transpose()?,
        })
    }
}

/// The arguments every one-option protocol (`ablation`, `constraints`) takes.
#[derive(clap::Args)]
struct OptionProtocolArgs {
    /// The option (KeepLane, Stop, Wait, Follow, ChangeLane).
    #[arg(long, value_name = "NAME")]
    option: String,
    /// Tiny budgets (1 trial, 300 steps, 5 episodes) unless given explicitly.
    #[arg(long)]
    quick: bool,
    /// Independently trained policies per variant or arm (default: ablation 3,
    /// constraints 10, Table 2's).
    #[arg(long)]
    trials: Option<usize>,
    /// Training steps per policy (default 100000).
    #[arg(long)]
    steps: Option<usize>,
    /// Option episodes per evaluation (default 100).
    #[arg(long)]
    episodes: Option<u64>,
    /// Parallel stages (one thread each); the results do not depend on it.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Seed of the protocol (the trial seeds are Table 2's of it).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Checkpoint interval of each training run [environment steps].
    #[arg(long, default_value_t = 10_000)]
    checkpoint_every: usize,
    /// Output directory (new, empty, or one of an earlier run to resume).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// A one-option protocol's settings, resolved from [`OptionProtocolArgs`].
struct OptionProtocol {
    kind: OptionKind,
    trials: usize,
    steps: usize,
    episodes: u64,
    exec: Resources,
}

impl OptionProtocolArgs {
    /// Checks the arguments and fills the budgets not given: `--quick`'s, else the
    /// protocol's `trials`, `steps` and `episodes`.
    fn resolve(
        &self,
        trials: usize,
        steps: usize,
        episodes: u64,
    ) -> anyhow::Result<OptionProtocol> {
        at_least_one("trials", self.trials.map(|v| v as u64))?;
        at_least_one("steps", self.steps.map(|v| v as u64))?;
        at_least_one("episodes", self.episodes)?;
        at_least_one("jobs", Some(self.jobs as u64))?;
        at_least_one("checkpoint-every", Some(self.checkpoint_every as u64))?;
        Ok(OptionProtocol {
            kind: OptionKind::from_name(&self.option)?,
            trials: self.trials.unwrap_or(if self.quick { 1 } else { trials }),
            steps: self.steps.unwrap_or(if self.quick { 300 } else { steps }),
            episodes: self
                .episodes
                .unwrap_or(if self.quick { 5 } else { episodes }),
            exec: Resources {
                jobs: self.jobs,
                checkpoint_every_low: self.checkpoint_every,
                ..Resources::default()
            },
        })
    }
}

/// Runs a one-option protocol with progress, prints its table and names the
/// files it wrote in `out`.
fn run_option_protocol<R>(
    out: &std::path::Path,
    files: [&str; 2],
    run: impl FnOnce(&Reporter) -> anyhow::Result<R>,
    text: impl FnOnce(&R, u64, u64) -> String,
) -> anyhow::Result<()> {
    let reporter = Reporter::new();
    let r = run(&reporter)?;
    let (trained, cached) = reporter.finish();
    println!("{}", text(&r, trained, cached));
    eprintln!(
        "wrote {} and {}",
        out.join(files[0]).display(),
        out.join(files[1]).display()
    );
    Ok(())
}

/// Arguments of `wisemove reproduce table2`.
#[derive(clap::Args)]
struct Table2Args {
    /// Tiny budgets (2 trials, 2000 steps, 20 episodes) unless given explicitly.
    #[arg(long)]
    quick: bool,
    /// Independently trained policies per option and setting (default 10).
    #[arg(long)]
    trials: Option<usize>,
    /// Training steps per policy (default 100000).
    #[arg(long)]
    steps: Option<usize>,
    /// Option episodes per evaluation (default 100).
    #[arg(long)]
    episodes: Option<u64>,
    /// Only these options, comma separated (default all five).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    options: Option<Vec<String>>,
    #[command(flatten)]
    setup: TrainingSetupArgs,
    /// Parallel stages (one thread each); the results do not depend on it.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Seed of the protocol (trial seeds are derived from it).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Checkpoint interval of each training run [environment steps].
    #[arg(long, default_value_t = 10_000)]
    checkpoint_every: usize,
    /// Output directory (new, empty, or one of an earlier run to resume).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Arguments of `wisemove reproduce table3`.
#[derive(clap::Args)]
struct Table3Args {
    /// Tiny budgets (2000 low-level steps, 300 high-level steps, 20 episodes, 20
    /// MCTS iterations) unless
    /// given explicitly.
    #[arg(long)]
    quick: bool,
    /// Training steps of each low-level policy (default 1000000).
    #[arg(long)]
    steps_low: Option<usize>,
    /// Training steps (option executions) of the high level (default 200000).
    #[arg(long)]
    steps_high: Option<usize>,
    /// Whole episodes per evaluation (default 1000).
    #[arg(long)]
    episodes: Option<u64>,
    /// MCTS simulations per decision (default 100; 20 with --quick).
    #[arg(long)]
    mcts_iterations: Option<u32>,
    /// Parallel stages and evaluation threads; the results do not depend on it.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Seed of the protocol (evaluation episodes SEED, SEED+1, ...).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Checkpoint interval of each low-level run [environment steps].
    #[arg(long, default_value_t = 50_000)]
    checkpoint_every: usize,
    /// The world: simple_intersection (the paper's all-way stop, the default) or
    /// two_way_stop, each with its default scenario and shipped options
    /// specification (with --scenario: the file's world).
    #[arg(long)]
    world: Option<WorldKind>,
    /// Train and evaluate on this scenario file instead of the world's default
    /// (e.g. configs/stress/occluded.json: every option and the high level are
    /// trained under its perception).
    #[arg(long, value_name = "FILE.json")]
    scenario: Option<PathBuf>,
    /// Output directory (new, empty, or one of an earlier run to resume).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Seconds between plain progress lines when stderr is not a terminal.
const PLAIN_EVERY: Duration = Duration::from_secs(5);

/// Shows the protocol's progress: a bar per running stage on a terminal, else a
/// plain line every [`PLAIN_EVERY`].
struct Reporter {
    multi: Option<MultiProgress>,
    state: Mutex<State>,
    start: Instant,
}

#[derive(Default)]
struct State {
    bars: HashMap<String, ProgressBar>,
    started: HashMap<String, (Instant, u64)>,
    stages: u64,
    finished: u64,
    cached: u64,
    last_line: Option<Instant>,
}

impl Reporter {
    fn new() -> Reporter {
        let multi = std::io::stderr()
            .is_terminal()
            .then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()));
        Reporter {
            multi,
            state: Mutex::new(State::default()),
            start: Instant::now(),
        }
    }

    fn finish(&self) -> (u64, u64) {
        if let Some(multi) = &self.multi {
            let _ = multi.clear();
        }
        self.state
            .lock()
            .map(|s| (s.finished - s.cached, s.cached))
            .unwrap_or((0, 0))
    }
}

/// The protocol's observer: every stage's events, from any worker thread.
impl Progress for Reporter {
    fn event(&self, event: Event<'_>) {
        let Ok(mut s) = self.state.lock() else {
            return;
        };
        let (stage, unit, done, total) = match event {
            Event::Planned { parts, .. } => {
                s.stages += parts;
                return;
            }
            Event::Cached { .. } => {
                s.finished += 1;
                s.cached += 1;
                return;
            }
            Event::Advanced {
                work,
                unit,
                done,
                total,
            } => (work, unit, done, total),
            Event::Episode(_) | Event::Checkpoint { .. } => return,
        };
        let what = unit.name();
        let key = format!("{stage} {what}");
        let ends = done == total;
        let train_ends = ends && unit == Unit::Steps;
        // A Table 3 evaluation or a Table 2 trial's evaluation ends its stage; a
        // training run ends a Table 3 training stage (the low-level ones and the high level).
        let stage_ends =
            (ends && unit == Unit::Episodes) || (train_ends && stage.starts_with("table3/"));
        if let Some(multi) = &self.multi {
            let bar = s.bars.entry(key.clone()).or_insert_with(|| {
                let bar = multi.add(ProgressBar::new(total));
                if let Ok(style) = ProgressStyle::with_template(
                    "{prefix:38} [{bar:25}] {pos}/{len} {msg} {per_sec} ETA {eta}",
                ) {
                    bar.set_style(style.progress_chars("=> "));
                }
                bar.set_prefix(stage.to_string());
                bar.set_message(what);
                bar
            });
            bar.set_position(done);
            if ends {
                bar.finish_and_clear();
                multi.remove(bar);
                s.bars.remove(&key);
            }
        } else {
            let now = Instant::now();
            let started = *s.started.entry(key.clone()).or_insert((now, done));
            let due = s.last_line.is_none_or(|t| now - t >= PLAIN_EVERY);
            if due && !ends && done > started.1 {
                let secs = (now - started.0).as_secs_f64().max(1e-9);
                let rate = (done - started.1) as f64 / secs;
                let eta = if rate > 0.0 {
                    format!("{:.0}s", (total - done) as f64 / rate)
                } else {
                    "?".into()
                };
                eprintln!(
                    "[{:.0}s] {}/{} stages done; {}: {}/{} {what}, {rate:.0}/s, ETA {eta}",
                    self.start.elapsed().as_secs_f64(),
                    s.finished,
                    s.stages,
                    stage,
                    done,
                    total,
                );
                s.last_line = Some(now);
            }
            if ends {
                s.started.remove(&key);
            }
        }
        if stage_ends {
            s.finished += 1;
        }
    }
}

/// The low-level runs' policy selection: the default, or with --quick two
/// validations of 10 episodes (the pipeline, not the figures); Table 3's in the
/// hierarchy (`in_hierarchy`), where its policies are used.
fn selection(quick: bool, in_hierarchy: bool) -> Selection {
    let d = Selection::default();
    Selection {
        validations: if quick { 2 } else { d.validations },
        episodes: if quick { 10 } else { d.episodes },
        in_hierarchy,
    }
}

fn at_least_one(flag: &str, v: Option<u64>) -> anyhow::Result<()> {
    if v == Some(0) {
        bail!("--{flag} must be at least 1");
    }
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.table {
        Table::Table2(a) => table2(a),
        Table::Table3(a) => table3(a),
        Table::Ablation(a) => ablation(a),
        Table::Constraints(a) => constraints(a),
    }
}

fn constraints(a: ConstraintsArgs) -> anyhow::Result<()> {
    let d = ConstraintsPlan::default();
    let p = a.protocol.resolve(d.trials, d.steps, d.episodes)?;
    let plan = ConstraintsPlan {
        option: p.kind.name().into(),
        trials: p.trials,
        steps: p.steps,
        episodes: p.episodes,
        seed: a.protocol.seed,
        cost_limit: a.cost_limit.unwrap_or(d.cost_limit),
        lambda_lr: a.lambda_lr.unwrap_or(d.lambda_lr),
    };
    let out = &a.protocol.out;
    run_option_protocol(
        out,
        [CONSTRAINTS_FILE, CONSTRAINTS_CHART],
        |reporter| Ok(run_constraints(out, &plan, &p.exec, reporter)?),
        |r, trained, cached| r.text(trained, cached),
    )
}

fn ablation(a: AblationArgs) -> anyhow::Result<()> {
    let d = AblationPlan::default();
    let p = a.protocol.resolve(d.trials, d.steps, d.episodes)?;
    let setup = a.setup.resolve()?;
    let plan = AblationPlan {
        option: p.kind.name().into(),
        trials: p.trials,
        steps: p.steps,
        episodes: p.episodes,
        seed: a.protocol.seed,
        profile: setup.profile,
        spec: setup.spec,
        params: setup.params,
    };
    let out = &a.protocol.out;
    run_option_protocol(
        out,
        [ABLATION_FILE, ABLATION_CHART],
        |reporter| Ok(run_ablation(out, &plan, &p.exec, reporter)?),
        |r, trained, cached| r.text(trained, cached),
    )
}

fn table2(a: Table2Args) -> anyhow::Result<()> {
    at_least_one("trials", a.trials.map(|v| v as u64))?;
    at_least_one("steps", a.steps.map(|v| v as u64))?;
    at_least_one("episodes", a.episodes)?;
    at_least_one("jobs", Some(a.jobs as u64))?;
    at_least_one("checkpoint-every", Some(a.checkpoint_every as u64))?;
    let defaults = Table2Plan::default();
    let setup = a.setup.resolve()?;
    let profile = setup.profile;
    let options = match &a.options {
        None => defaults.options.clone(),
        Some(names) => names
            .iter()
            .map(|n| {
                OptionKind::from_name(n)
                    .map(|k| k.name().to_string())
                    .map_err(|e| anyhow::anyhow!("--options: {e}"))
            })
            .collect::<anyhow::Result<Vec<_>>>()?,
    };
    let plan = Table2Plan {
        options,
        trials: a
            .trials
            .unwrap_or(if a.quick { 2 } else { defaults.trials }),
        steps: a
            .steps
            .unwrap_or(if a.quick { 2_000 } else { defaults.steps }),
        episodes: a
            .episodes
            .unwrap_or(if a.quick { 20 } else { defaults.episodes }),
        seed: a.seed,
        selection: if profile.selects_on_validation() {
            selection(a.quick, false)
        } else {
            Selection::for_profile(profile)
        },
        profile,
        spec: setup.spec,
        params: setup.params,
    };
    let exec = Resources {
        jobs: a.jobs,
        checkpoint_every_low: a.checkpoint_every,
        ..Resources::default()
    };
    let reporter = Reporter::new();
    let t = run_table2(&a.out, &plan, &exec, &reporter)?;
    let (trained, cached) = reporter.finish();
    println!("{}", t.text(trained, cached));
    eprintln!(
        "wrote {} and {}",
        a.out.join("table2.json").display(),
        a.out.join("table2.png").display()
    );
    Ok(())
}

/// The world and scenario of `reproduce table3`'s `--world` and `--scenario`: the
/// file is checked whole; its world must be `--world`'s when both are given.
fn table3_scenario(
    world: Option<WorldKind>,
    file: Option<&std::path::Path>,
) -> anyhow::Result<(WorldKind, Option<wisemove_worlds::Scenario>)> {
    let Some(path) = file else {
        return Ok((world.unwrap_or_default(), None));
    };
    let scenario = crate::episode::load_scenario(Some(path))?;
    if let Some(w) = world.filter(|w| *w != scenario.world) {
        bail!(
            "--world {w} and --scenario {} (a {} scenario) disagree; give one",
            path.display(),
            scenario.world
        );
    }
    Ok((scenario.world, Some(scenario)))
}

fn table3(a: Table3Args) -> anyhow::Result<()> {
    at_least_one("steps-low", a.steps_low.map(|v| v as u64))?;
    at_least_one("steps-high", a.steps_high.map(|v| v as u64))?;
    at_least_one("episodes", a.episodes)?;
    at_least_one("mcts-iterations", a.mcts_iterations.map(u64::from))?;
    at_least_one("jobs", Some(a.jobs as u64))?;
    at_least_one("checkpoint-every", Some(a.checkpoint_every as u64))?;
    let d = Table3Plan::default();
    let (world, scenario) = table3_scenario(a.world, a.scenario.as_deref())?;
    let plan = Table3Plan {
        steps_low: a
            .steps_low
            .unwrap_or(if a.quick { 2_000 } else { d.steps_low }),
        steps_high: a
            .steps_high
            .unwrap_or(if a.quick { 300 } else { d.steps_high }),
        episodes: a.episodes.unwrap_or(if a.quick { 20 } else { d.episodes }),
        mcts_iterations: a
            .mcts_iterations
            .unwrap_or(if a.quick { 20 } else { d.mcts_iterations }),
        seed: a.seed,
        selection: selection(a.quick, true),
        world,
        scenario,
    };
    let exec = Resources {
        jobs: a.jobs,
        checkpoint_every_low: a.checkpoint_every,
        ..Resources::default()
    };
    let reporter = Reporter::new();
    let t = run_table3(&a.out, &plan, &exec, &reporter)?;
    let (trained, cached) = reporter.finish();
    println!("{}", t.text(trained, cached));
    eprintln!(
        "wrote {} and {}",
        a.out.join("table3.json").display(),
        a.out.join("hierarchy.json").display()
    );
    Ok(())
}
