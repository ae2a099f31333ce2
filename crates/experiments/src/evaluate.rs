//! Evaluation loops: many episodes of a hierarchy (the paper's Table 3 layout) or of
//! one option in its own environment (Table 2), in parallel, with results that do
//! not depend on the number of threads.
//!
//! Episode `k` (0-based) runs with seed `seed + k`; episodes are grouped into
//! batches of `batch` consecutive episodes (the paper: 100), and the report gives
//! each outcome's percentage over all episodes and its mean and (population)
//! standard deviation over the batches. Work is spread over a rayon pool of `jobs`
//! threads; each episode depends only on its seed, so `--jobs` changes nothing but
//! the time.
//!
//! With a planner or a shield ([`evaluate_hierarchy_with`]), each thread has its
//! own [`Planner`], re-seeded at every episode from the episode's seed (see
//! [`wisemove_planning::mcts`] and [`wisemove_planning::shield`]), so planning keeps
//! that independence.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wisemove_options::hierarchy::Decide;
use wisemove_options::{
    run_hierarchy_episode_with, run_option_episode_with, Hierarchy, HierarchyError, LowLevelPolicy,
    OptionEnv, OptionEnvError, OptionKind, OptionLibrary, Planning, ProgrammedLowLevel,
    Termination,
};
use wisemove_worlds::{
    Cause, CollisionPlace, InteractionStats, InteractionSummary, OutcomeKind, PerOutcome, Scenario,
    World, WorldError,
};

use wisemove_planning::Planner;
use wisemove_rl::progress::{Counter, Progress, Unit};

/// What to evaluate over.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EvalPlan {
    /// Episodes to run.
    pub episodes: u64,
    /// Seed of episode 0.
    pub seed: u64,
    /// Worker threads (at least 1).
    pub jobs: usize,
    /// Episodes per batch. Default 100 (the paper's trials).
    pub batch: u64,
}

impl EvalPlan {
    /// `episodes` from `seed` on `jobs` threads, batches of 100.
    pub fn new(episodes: u64, seed: u64, jobs: usize) -> EvalPlan {
        EvalPlan {
            episodes,
            seed,
            jobs,
            batch: 100,
        }
    }
}

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The world could not be built.
    #[error(transparent)]
    World(#[from] WorldError),
    /// An episode failed (a NaN action, an unavailable option ...); which one.
    #[error("episode {episode} (seed {seed}): {source}")]
    Hierarchy {
        /// The episode's index.
        episode: u64,
        /// Its seed.
        seed: u64,
        /// What went wrong.
        source: HierarchyError,
    },
    /// An option episode failed.
    #[error("option episode {episode} (seed {seed}): {source}")]
    Option {
        /// The episode's index.
        episode: u64,
        /// Its seed.
        seed: u64,
        /// What went wrong.
        source: OptionEnvError,
    },
    /// The plan is unusable.
    #[error("evaluation plan: {0}")]
    Plan(String),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Pool(String),
}

/// Mean and standard deviation over batches, in %.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean over batches, %.
    pub mean: f64,
    /// Population standard deviation over batches, %.
    pub std: f64,
}

fn mean_std(values: &[f64]) -> MeanStd {
    if values.is_empty() {
        return MeanStd::default();
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    MeanStd {
        mean,
        std: var.sqrt(),
    }
}

fn pct(k: u64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        100.0 * k as f64 / n as f64
    }
}

/// One batch of whole episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutcomeBatch {
    /// Episodes in the batch.
    pub episodes: u64,
    /// Each outcome's share of the batch's episodes, %.
    #[serde(flatten)]
    pub outcomes: PerOutcome<f64>,
}

/// The report of a hierarchy evaluation (`wisemove evaluate --hierarchy`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HierarchyReport {
    /// Episodes run.
    pub episodes: u64,
    /// Seed of episode 0.
    pub seed: u64,
    /// Each outcome's share of all episodes, %.
    #[serde(flatten)]
    pub outcomes: PerOutcome<f64>,
    /// Mean (std) over batches of each outcome.
    pub batch_stats: BatchStats,
    /// Each batch.
    pub batches: Vec<OutcomeBatch>,
    /// Mean world steps per episode.
    pub mean_steps: f64,
    /// Mean options run per episode.
    pub mean_options: f64,
    /// What happened around the ego over the episodes (counts of episodes).
    pub interaction: InteractionSummary,
    /// Why the failing episodes failed, counts of episodes ([`Reasons`]). Absent
    /// from reports written before it existed (read back empty).
    #[serde(default)]
    pub reasons: Reasons,
    /// The constraint costs of the episodes ([`Costs`]). Absent from reports
    /// written before it existed (read back empty).
    #[serde(default)]
    pub costs: Costs,
}

/// What the episodes cost: the violations the verdicts recorded and their
/// weighted sum (the per-step costs of the environments, summed).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Costs {
    /// Mean cost per episode (each episode's sum of its steps' costs).
    pub per_episode: f64,
    /// Violations over all episodes, by what was violated: each traffic rule
    /// (episodes in which its verdict became FALSE; a verdict is final, so at
    /// most one each), `collision`, and `additional_ltl` (the times an option's
    /// additional property became FALSE). With every weight at its default 1
    /// their sum is `per_episode` × episodes.
    pub violations: BTreeMap<String, u64>,
}

/// What one episode of a hierarchy evaluation cost.
struct EpisodeCost {
    /// The sum of its steps' costs.
    cost: f64,
    /// The traffic rules FALSE at its end (bit i: rule i).
    rules_false: u64,
    /// The times an option's additional property became FALSE.
    additional: u32,
    /// The ego collided.
    collided: bool,
}

/// The failures of an evaluation by reason, counts of episodes.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reasons {
    /// Collisions by place ([`CollisionPlace::as_str`]: `leader`, `crossing`,
    /// `after_intersection`, `behind`), every place present.
    pub collisions: BTreeMap<String, u64>,
    /// Violations by traffic rule (its name; `left_road` when the ego left the
    /// road with the rules off), every rule of the scenario present.
    pub violations: BTreeMap<String, u64>,
    /// Timeouts by the option running when the step limit was reached.
    pub timeouts: BTreeMap<String, u64>,
}

impl Reasons {
    /// Every collision place and every rule of `world` at 0.
    fn empty(world: &World) -> Reasons {
        let rules = world.rules();
        Reasons {
            collisions: CollisionPlace::ALL
                .iter()
                .map(|p| (p.as_str().to_string(), 0))
                .collect(),
            violations: (0..rules.len())
                .map(|i| (rules.name(i).to_string(), 0))
                .collect(),
            timeouts: BTreeMap::new(),
        }
    }

    /// Counts `record` (a success counts nowhere).
    fn add(&mut self, record: &EpisodeRecord) {
        let Some(key) = record.category() else {
            return;
        };
        let map = match record.outcome {
            OutcomeKind::Collision => &mut self.collisions,
            OutcomeKind::Violation => &mut self.violations,
            OutcomeKind::Timeout => &mut self.timeouts,
            OutcomeKind::Success => return,
        };
        *map.entry(key.to_string()).or_insert(0) += 1;
    }
}

/// One episode of a hierarchy evaluation, as `wisemove evaluate --episodes-out`
/// writes it (one JSON line each).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The episode's index (0-based).
    pub episode: u64,
    /// Its seed (`wisemove episode --hierarchy FILE --seed S` replays it).
    pub seed: u64,
    /// How it ended (written `success`, `collision`, `violation` or `timeout`).
    pub outcome: OutcomeKind,
    /// The world's reason, in words.
    pub reason: String,
    /// A violation's traffic rule (`left_road` when the ego left the road with the
    /// rules off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rule: Option<String>,
    /// The violated rule's formula.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formula: Option<String>,
    /// A collision's vehicle (its id in the episode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<u32>,
    /// A collision's place (written as [`CollisionPlace::as_str`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<CollisionPlace>,
    /// World steps.
    pub steps: u32,
    /// The options run, in order.
    pub options: Vec<String>,
    /// With a planner: the simulations behind each decision (the sum of its root
    /// visit counts; 0 where one option was available or at 0 iterations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulations: Option<Vec<u32>>,
}

impl EpisodeRecord {
    /// Whether the episode failed (any outcome but success).
    pub fn failed(&self) -> bool {
        self.outcome.is_failure()
    }

    /// The key the failure is counted under in [`Reasons`]: the collision's place,
    /// the violated rule, or the option running at a timeout; `None` for a success.
    pub fn category(&self) -> Option<&str> {
        match self.outcome {
            OutcomeKind::Collision => self.collision.map(CollisionPlace::as_str),
            OutcomeKind::Violation => self.rule.as_deref(),
            OutcomeKind::Timeout => Some(self.options.last().map_or("none", String::as_str)),
            OutcomeKind::Success => None,
        }
    }
}

/// A hierarchy evaluation: the report and every episode's record, in episode
/// order.
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchyEvaluation {
    /// The report (`wisemove evaluate --json`).
    pub report: HierarchyReport,
    /// One record per episode.
    pub episodes: Vec<EpisodeRecord>,
}

/// Why an option episode failed, by what the ego did: the classes that tell
/// "simply waiting" (the paper's explanation of a policy that avoids collisions by
/// not completing its option) from the other ways to fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureClass {
    /// Ran out of time having stood still for at least [`WAITED_SHARE`] of its steps.
    Waited,
    /// Collided.
    Collided,
    /// Left the road: a traffic rule's verdict (or, with the rules off, the
    /// world's) with the ego off its route.
    LeftRoad,
    /// Broke a traffic rule, on the road.
    BrokeRule,
    /// Its precondition became FALSE.
    Precondition,
    /// Ran out of time while moving.
    TimedOutMoving,
    /// Any other end without success: an additional property where it ends the
    /// option, the world's goal before the manoeuvre.
    Other,
}

/// The share of an option episode's steps the ego must stand still for a timeout
/// to count as [`FailureClass::Waited`]: most of the run.
pub const WAITED_SHARE: f64 = 0.5;

impl FailureClass {
    /// Every class, in the order of the reports.
    pub const ALL: [FailureClass; 7] = [
        FailureClass::Waited,
        FailureClass::Collided,
        FailureClass::LeftRoad,
        FailureClass::BrokeRule,
        FailureClass::Precondition,
        FailureClass::TimedOutMoving,
        FailureClass::Other,
    ];

    /// Its name in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            FailureClass::Waited => "waited",
            FailureClass::Collided => "collided",
            FailureClass::LeftRoad => "left_road",
            FailureClass::BrokeRule => "broke_rule",
            FailureClass::Precondition => "precondition",
            FailureClass::TimedOutMoving => "timed_out_moving",
            FailureClass::Other => "other",
        }
    }

    /// The class of a failed option episode that ended on `termination`, the ego
    /// stopped on `stopped` of its `steps` steps and on the road (`on_road`) at
    /// its end.
    pub fn of(termination: Option<&Termination>, stopped: u32, steps: u32, on_road: bool) -> Self {
        let waited = f64::from(stopped) >= WAITED_SHARE * f64::from(steps.max(1));
        match termination {
            Some(Termination::Collision) => FailureClass::Collided,
            Some(Termination::RuleViolated { .. }) if !on_road => FailureClass::LeftRoad,
            Some(Termination::RuleViolated { .. }) => FailureClass::BrokeRule,
            Some(Termination::PreconditionViolated) => FailureClass::Precondition,
            Some(Termination::Timeout | Termination::EpisodeEnded(OutcomeKind::Timeout)) => {
                if waited {
                    FailureClass::Waited
                } else {
                    FailureClass::TimedOutMoving
                }
            }
            Some(
                Termination::Success
                | Termination::AdditionalLtl(_)
                | Termination::EpisodeEnded(_)
                | Termination::GoalBeforeManoeuvre,
            )
            | None => FailureClass::Other,
        }
    }
}

impl std::fmt::Display for FailureClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One option episode of an option evaluation (`wisemove evaluate --option
/// --episodes-out`, one JSON line each).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptionEpisodeRecord {
    /// The episode's index (0-based).
    pub episode: u64,
    /// Its seed.
    pub seed: u64,
    /// Whether the option itself succeeded (written `success` or `failure`).
    pub outcome: OptionOutcome,
    /// How the option ended ([`wisemove_options::Termination::reason`]).
    pub termination: String,
    /// The same in words (with the rule's reason or the property's name).
    pub reason: String,
    /// The world's step count when the option ended (its start may be some steps
    /// into the world's episode).
    pub steps: u32,
    /// The option's steps on which the ego stood still (the true `stopped_now`).
    /// Absent from records written before it existed.
    #[serde(default)]
    pub stopped_steps: u32,
    /// Why it failed; absent on success.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<FailureClass>,
}

/// How an option episode ended for the option: its own success or not (why not
/// is the record's [`FailureClass`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptionOutcome {
    /// The option's success condition held, with no collision or violation.
    Success,
    /// Anything else.
    Failure,
}

/// An option evaluation: the report and every option episode's record.
#[derive(Clone, Debug, PartialEq)]
pub struct OptionEvaluation {
    /// The report (`wisemove evaluate --option --json`).
    pub report: OptionReport,
    /// One record per option episode.
    pub episodes: Vec<OptionEpisodeRecord>,
}

/// Writes `records` as JSON Lines to the file `path`, atomically
/// ([`wisemove_host::atomic`]); its folder must exist.
pub fn write_jsonl_file<T: Serialize>(
    path: &std::path::Path,
    records: &[T],
) -> std::io::Result<()> {
    wisemove_host::atomic::write_with(path, |e| e, |out| write_jsonl(out, records))
}

/// Writes `records` as JSON Lines (one record per line) to `out`.
pub fn write_jsonl<T: Serialize>(
    out: &mut impl std::io::Write,
    records: &[T],
) -> std::io::Result<()> {
    for r in records {
        serde_json::to_writer(&mut *out, r)?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// Mean (std) over batches of each outcome, %.
pub type BatchStats = PerOutcome<MeanStd>;

/// The report of an option evaluation (`wisemove evaluate --option`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptionReport {
    /// The option.
    pub option: String,
    /// Whether the additional LTL was on.
    pub additional_ltl: bool,
    /// Option episodes run.
    pub episodes: u64,
    /// Seed of episode 0.
    pub seed: u64,
    /// Success over all episodes, %.
    pub success: f64,
    /// Mean (std) of success over batches, %.
    pub batch_success: MeanStd,
    /// Success of each batch, %.
    pub batches: Vec<f64>,
    /// How the option episodes ended, by reason (`Termination::reason`), counts.
    pub terminations: BTreeMap<String, u64>,
    /// Episodes in which at least one additional property was violated, %.
    /// Monitored in every evaluation, whether the policy was trained with the
    /// additional LTL or without it; a violation does not end the episode nor
    /// count against its success (see [`OptionLibrary::scoring`]).
    #[serde(default)]
    pub additional_ltl_violation: f64,
    /// Per additional property, the episodes in which it was violated, %.
    #[serde(default)]
    pub additional_ltl_violations: BTreeMap<String, f64>,
    /// The constraint costs of the option episodes ([`Costs`]: here by traffic
    /// rule, `collision` and each additional property by name). Absent from
    /// reports written before it existed (read back empty).
    #[serde(default)]
    pub costs: Costs,
    /// The failed episodes by [`FailureClass`], every class present. Absent from
    /// reports written before it existed (read back empty).
    #[serde(default)]
    pub failures: BTreeMap<FailureClass, u64>,
}

/// One option episode of an option evaluation, with what it cost.
struct OptionEpisode {
    record: OptionEpisodeRecord,
    why: &'static str,
    /// Bit i: additional property i was violated.
    violated: u64,
    cost: EpisodeCost,
}

/// `run(state, k)` for every episode `k` in `0..episodes`, in order, on `jobs`
/// threads at most (capped at the episodes: more threads would only cost their
/// start-up); each thread starts from `init()`.
///
/// One thread runs on the calling thread, without a pool. This is not only
/// cheaper: a call from inside another rayon pool (the trials of a reproduce
/// command, each evaluating its policy on one thread) would wait in
/// `ThreadPool::install`, and rayon lets a waiting worker run other work of its
/// own pool meanwhile, so the next trial's whole training ran nested inside this
/// evaluation and every trial's `evaluation.json` was written only when the
/// whole protocol ended (a kill lost them all).
fn map_episodes<S, T: Send>(
    jobs: usize,
    episodes: u64,
    init: impl Fn() -> S + Sync + Send,
    run: impl Fn(&mut S, u64) -> Result<T, EvalError> + Sync + Send,
) -> Result<Vec<T>, EvalError> {
    if jobs == 0 {
        return Err(EvalError::Plan("jobs must be at least 1".into()));
    }
    let threads = jobs.min(usize::try_from(episodes).unwrap_or(usize::MAX).max(1));
    if threads == 1 {
        let mut state = init();
        return (0..episodes).map(|k| run(&mut state, k)).collect();
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| EvalError::Pool(e.to_string()))?
        .install(|| {
            (0..episodes)
                .into_par_iter()
                .map_init(&init, &run)
                .collect()
        })
}

fn check(plan: &EvalPlan) -> Result<(), EvalError> {
    if plan.batch == 0 {
        return Err(EvalError::Plan("batch must be at least 1".into()));
    }
    Ok(())
}

/// Evaluates `hierarchy` on `scenario`, its high-level policy choosing every
/// option; `progress` is told of every episode done ([`Unit::Episodes`], from any
/// thread).
pub fn evaluate_hierarchy(
    hierarchy: &Hierarchy,
    scenario: &Scenario,
    plan: &EvalPlan,
    progress: &dyn Progress,
) -> Result<HierarchyReport, EvalError> {
    evaluate_hierarchy_with(hierarchy, scenario, plan, &Planning::default(), progress)
}

/// Evaluates `hierarchy` on `scenario` with `planning` choosing every option (the
/// default: the high-level policy, no shield; see [`wisemove_planning::Planner`]);
/// `progress` as for [`evaluate_hierarchy`].
pub fn evaluate_hierarchy_with(
    hierarchy: &Hierarchy,
    scenario: &Scenario,
    plan: &EvalPlan,
    planning: &Planning,
    progress: &dyn Progress,
) -> Result<HierarchyReport, EvalError> {
    evaluate_hierarchy_records(hierarchy, scenario, plan, planning, progress).map(|e| e.report)
}

/// [`evaluate_hierarchy_with`], with every episode's [`EpisodeRecord`].
pub fn evaluate_hierarchy_records(
    hierarchy: &Hierarchy,
    scenario: &Scenario,
    plan: &EvalPlan,
    planning: &Planning,
    progress: &dyn Progress,
) -> Result<HierarchyEvaluation, EvalError> {
    check(plan)?;
    // checked once; each worker thread clones the planner
    let planner =
        Planner::new(planning, hierarchy.options()).map_err(|e| EvalError::Plan(e.to_string()))?;
    let planned = planner.searches();
    evaluate_hierarchy_decider(
        hierarchy,
        scenario,
        plan,
        &planner,
        planned,
        |_| (),
        progress,
    )
    .map(|(evaluation, _)| evaluation)
}

/// [`evaluate_hierarchy_records`] with any decider: each worker thread clones
/// `decider`, whose [`Decide::start_episode`] re-seeds it at every episode, so the
/// records still depend only on the seeds as long as the decider's choices depend
/// only on its seed and the world. After each episode, `after` takes what the
/// decider gathered over it (the comparison's decision timings); those values come
/// back in episode order beside the evaluation. `planned`: whether the records
/// carry each decision's simulations (a searching decider).
pub fn evaluate_hierarchy_decider<D, X>(
    hierarchy: &Hierarchy,
    scenario: &Scenario,
    plan: &EvalPlan,
    decider: &D,
    planned: bool,
    after: impl Fn(&mut D) -> X + Sync + Send,
    progress: &dyn Progress,
) -> Result<(HierarchyEvaluation, Vec<X>), EvalError>
where
    D: Decide + Clone + Send + Sync,
    X: Send,
{
    check(plan)?;
    let template = World::new(scenario.clone())?;
    let done = Counter::new(progress, Unit::Episodes, plan.episodes);
    let results: Vec<(EpisodeRecord, InteractionStats, (X, EpisodeCost))> = map_episodes(
        plan.jobs,
        plan.episodes,
        || (template.clone(), decider.clone()),
        |(world, decider), k| {
            let seed = plan.seed.wrapping_add(k);
            let r = run_hierarchy_episode_with(hierarchy, world, seed, false, decider).map_err(
                |source| EvalError::Hierarchy {
                    episode: k,
                    seed,
                    source,
                },
            )?;
            let (mut rule, mut formula, mut vehicle, mut collision) = (None, None, None, None);
            match r.outcome.cause {
                Cause::Collision { vehicle: v, place } => {
                    vehicle = Some(v);
                    collision = Some(place);
                }
                Cause::Rule { rule: i } => {
                    rule = Some(world.rules().name(i).to_string());
                    formula = Some(world.rules().spec(i).formula.clone());
                }
                Cause::LeftRoad => rule = Some("left_road".to_string()),
                Cause::Success | Cause::StepLimit => {}
            }
            let record = EpisodeRecord {
                episode: k,
                seed,
                outcome: r.outcome.kind(),
                reason: r.outcome.reason,
                rule,
                formula,
                vehicle,
                collision,
                steps: r.steps,
                options: r
                    .terminations
                    .iter()
                    .map(|(kind, _)| kind.name().to_string())
                    .collect(),
                simulations: planned.then_some(r.simulations),
            };
            let gathered = after(decider);
            done.inc();
            // the violations as the verdicts recorded them: every rule FALSE at the end
            let rules_false = wisemove_worlds::VerdictBits::of(world.rules()).false_bits;
            let cost = EpisodeCost {
                cost: r.cost,
                rules_false,
                additional: r.additional_violations,
                collided: record.outcome == OutcomeKind::Collision,
            };
            Ok((record, r.interaction, (gathered, cost)))
        },
    )?;
    let mut costs = Costs {
        per_episode: 0.0,
        violations: (0..template.rules().len())
            .map(|i| (template.rules().name(i).to_string(), 0))
            .chain([
                ("collision".to_string(), 0),
                ("additional_ltl".to_string(), 0),
            ])
            .collect(),
    };
    for (_, _, (_, c)) in &results {
        let (rules_false, additional) = (c.rules_false, c.additional);
        costs.per_episode += c.cost / plan.episodes.max(1) as f64;
        for i in 0..template.rules().len() {
            if rules_false >> i & 1 == 1 {
                *costs
                    .violations
                    .entry(template.rules().name(i).to_string())
                    .or_default() += 1;
            }
        }
        if c.collided {
            *costs.violations.entry("collision".to_string()).or_default() += 1;
        }
        *costs
            .violations
            .entry("additional_ltl".to_string())
            .or_default() += u64::from(additional);
    }
    let results: Vec<(EpisodeRecord, InteractionStats, X)> = results
        .into_iter()
        .map(|(r, i, (x, _))| (r, i, x))
        .collect();
    let count = |rs: &[(EpisodeRecord, InteractionStats, X)], kind: OutcomeKind| {
        rs.iter().filter(|r| r.0.outcome == kind).count() as u64
    };
    let batches: Vec<OutcomeBatch> = results
        .chunks(plan.batch as usize)
        .map(|c| {
            let n = c.len() as u64;
            OutcomeBatch {
                episodes: n,
                outcomes: PerOutcome::from_fn(|k| pct(count(c, k), n)),
            }
        })
        .collect();
    let stat = |k: OutcomeKind| {
        mean_std(
            &batches
                .iter()
                .map(|b| *b.outcomes.get(k))
                .collect::<Vec<_>>(),
        )
    };
    let n = plan.episodes;
    let mut reasons = Reasons::empty(&template);
    let mut interaction = InteractionSummary::default();
    for (record, stats, _) in &results {
        reasons.add(record);
        interaction.add(stats);
    }
    let report = HierarchyReport {
        episodes: n,
        seed: plan.seed,
        outcomes: PerOutcome::from_fn(|k| pct(count(&results, k), n)),
        batch_stats: PerOutcome::from_fn(stat),
        batches,
        mean_steps: results.iter().map(|r| f64::from(r.0.steps)).sum::<f64>() / n.max(1) as f64,
        mean_options: results
            .iter()
            .map(|r| r.0.options.len() as f64)
            .sum::<f64>()
            / n.max(1) as f64,
        interaction,
        reasons,
        costs,
    };
    let (episodes, gathered) = results.into_iter().map(|r| (r.0, r.2)).unzip();
    Ok((HierarchyEvaluation { report, episodes }, gathered))
}

/// Evaluates `kind`'s programmed policy in its own environment on `scenario`.
pub fn evaluate_option(
    kind: OptionKind,
    scenario: &Scenario,
    library: &OptionLibrary,
    plan: &EvalPlan,
    progress: &dyn Progress,
) -> Result<OptionReport, EvalError> {
    let policy = ProgrammedLowLevel::new(kind, library.params().programmed.clone());
    evaluate_option_with(kind, &policy, scenario, library, plan, progress)
}

/// Evaluates `policy` as `kind`'s low-level policy (programmed or learned) in the
/// option's own environment on `scenario`, scored the same whatever `library`'s
/// additional-LTL switch: with [`OptionLibrary::scoring`] (the additional
/// properties monitored and counted, never ending an episode).
pub fn evaluate_option_with(
    kind: OptionKind,
    policy: &dyn LowLevelPolicy,
    scenario: &Scenario,
    library: &OptionLibrary,
    plan: &EvalPlan,
    progress: &dyn Progress,
) -> Result<OptionReport, EvalError> {
    evaluate_option_records(kind, policy, scenario, library, plan, progress).map(|e| e.report)
}

/// [`evaluate_option_with`], with every option episode's [`OptionEpisodeRecord`].
pub fn evaluate_option_records(
    kind: OptionKind,
    policy: &dyn LowLevelPolicy,
    scenario: &Scenario,
    library: &OptionLibrary,
    plan: &EvalPlan,
    progress: &dyn Progress,
) -> Result<OptionEvaluation, EvalError> {
    check(plan)?;
    let template =
        OptionEnv::with_library(kind, scenario.clone(), library.scoring()).map_err(|source| {
            EvalError::Option {
                episode: 0,
                seed: plan.seed,
                source,
            }
        })?;
    let done = Counter::new(progress, Unit::Episodes, plan.episodes);
    let names = template.property_names();
    let results: Vec<OptionEpisode> = map_episodes(
        plan.jobs,
        plan.episodes,
        || template.clone(),
        |env, k| {
            let seed = plan.seed.wrapping_add(k);
            let fail = |source| EvalError::Option {
                episode: k,
                seed,
                source,
            };
            let mut cost = EpisodeCost {
                cost: 0.0,
                rules_false: 0,
                additional: 0,
                collided: false,
            };
            let (mut steps, mut stopped, mut on_road) = (0u32, 0u32, true);
            let s = run_option_episode_with(env, policy, seed, |step| {
                steps += 1;
                stopped += u32::from(step.stopped);
                on_road = step.on_road;
                cost.cost += step.cost;
                cost.rules_false |= step.rules_fired;
                cost.additional += step.additional_fired.count_ones();
                cost.collided |= step.collided;
            })
            .map_err(fail)?;
            done.inc();
            let why = s.termination.as_ref().map_or("none", |t| t.reason());
            let record = OptionEpisodeRecord {
                episode: k,
                seed,
                outcome: if s.success {
                    OptionOutcome::Success
                } else {
                    OptionOutcome::Failure
                },
                termination: why.to_string(),
                reason: s
                    .termination
                    .as_ref()
                    .map_or_else(|| "none".to_string(), |t| t.describe(env.world())),
                steps: env.world().step_count(),
                stopped_steps: stopped,
                failure: (!s.success)
                    .then(|| FailureClass::of(s.termination.as_ref(), stopped, steps, on_road)),
            };
            Ok(OptionEpisode {
                record,
                why,
                violated: s.violated,
                cost,
            })
        },
    )?;
    let succeeded = |r: &OptionEpisode| r.record.outcome == OptionOutcome::Success;
    let batches: Vec<f64> = results
        .chunks(plan.batch as usize)
        .map(|c| {
            pct(
                c.iter().filter(|r| succeeded(r)).count() as u64,
                c.len() as u64,
            )
        })
        .collect();
    let mut terminations = BTreeMap::new();
    for r in &results {
        *terminations.entry(r.why.to_string()).or_insert(0) += 1;
    }
    let violated = |bits: u64| results.iter().filter(|r| r.violated & bits != 0).count() as u64;
    let rules = template.world().rules();
    let mut costs = Costs {
        per_episode: results.iter().map(|r| r.cost.cost).sum::<f64>() / plan.episodes.max(1) as f64,
        violations: (0..rules.len())
            .map(|i| (rules.name(i).to_string(), 0))
            .chain([("collision".to_string(), 0)])
            .chain(names.iter().map(|n| (n.clone(), 0)))
            .collect(),
    };
    for r in &results {
        let mut count = |name: &str, hit: bool| {
            if hit {
                *costs.violations.entry(name.to_string()).or_default() += 1;
            }
        };
        for i in 0..rules.len() {
            count(rules.name(i), r.cost.rules_false >> i & 1 == 1);
        }
        count("collision", r.cost.collided);
        for (i, n) in names.iter().enumerate() {
            count(n, r.violated >> i & 1 == 1);
        }
    }
    let additional_ltl_violations = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), pct(violated(1 << i), plan.episodes)))
        .collect();
    let mut failures: BTreeMap<FailureClass, u64> =
        FailureClass::ALL.iter().map(|&c| (c, 0)).collect();
    for f in results.iter().filter_map(|r| r.record.failure) {
        *failures.entry(f).or_default() += 1;
    }
    let report = OptionReport {
        option: kind.name().to_string(),
        additional_ltl: library.additional_ltl(),
        episodes: plan.episodes,
        seed: plan.seed,
        success: pct(
            results.iter().filter(|r| succeeded(r)).count() as u64,
            plan.episodes,
        ),
        batch_success: mean_std(&batches),
        batches,
        terminations,
        additional_ltl_violation: pct(violated(u64::MAX), plan.episodes),
        additional_ltl_violations,
        costs,
        failures,
    };
    Ok(OptionEvaluation {
        report,
        episodes: results.into_iter().map(|r| r.record).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wisemove_options::HierarchyConfig;
    use wisemove_rl::NoProgress;

    #[test]
    fn mean_and_std_over_batches() {
        let m = mean_std(&[90.0, 100.0]);
        assert_eq!(m.mean, 95.0);
        assert_eq!(m.std, 5.0);
        assert_eq!(mean_std(&[]), MeanStd::default());
    }

    #[test]
    fn hierarchy_evaluation_is_deterministic_and_independent_of_jobs() {
        let config = HierarchyConfig::programmed();
        let h = Hierarchy::build(&config).unwrap();
        let sc = Scenario::default();
        let mut plan = EvalPlan::new(60, 11, 1);
        plan.batch = 25;
        let a = evaluate_hierarchy(&h, &sc, &plan, &NoProgress).unwrap();
        let b = evaluate_hierarchy(&h, &sc, &plan, &NoProgress).unwrap();
        plan.jobs = 2;
        let c = evaluate_hierarchy(&h, &sc, &plan, &NoProgress).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
        assert_eq!(a.batches.len(), 3);
        assert_eq!(a.batches[2].episodes, 10);
        let total =
            a.outcomes.success + a.outcomes.violation + a.outcomes.collision + a.outcomes.timeout;
        assert!((total - 100.0).abs() < 1e-9);
    }

    #[test]
    fn records_are_independent_of_jobs_and_the_reasons_count_them() {
        let mut config = HierarchyConfig::programmed();
        config.high_level.policy = wisemove_options::PolicyRef::Random;
        let h = Hierarchy::build(&config).unwrap();
        let sc = Scenario::default();
        let plan = EvalPlan::new(30, 100, 1);
        let a =
            evaluate_hierarchy_records(&h, &sc, &plan, &Planning::default(), &NoProgress).unwrap();
        let b = evaluate_hierarchy_records(
            &h,
            &sc,
            &EvalPlan::new(30, 100, 2),
            &Planning::default(),
            &NoProgress,
        )
        .unwrap();
        assert_eq!(a, b);
        assert_eq!(
            a.report,
            evaluate_hierarchy(&h, &sc, &plan, &NoProgress).unwrap()
        );
        let seeds: Vec<u64> = a.episodes.iter().map(|e| e.seed).collect();
        assert_eq!(seeds, (100..130).collect::<Vec<_>>());
        let failed = a.episodes.iter().filter(|e| e.failed()).count() as u64;
        assert!(failed > 0, "a random high level fails");
        let r = &a.report.reasons;
        let counted: u64 = [&r.collisions, &r.violations, &r.timeouts]
            .iter()
            .map(|m| m.values().sum::<u64>())
            .sum();
        assert_eq!(counted, failed);
        let collisions = a
            .episodes
            .iter()
            .filter(|e| e.outcome == OutcomeKind::Collision)
            .count() as u64;
        assert_eq!(r.collisions.values().sum::<u64>(), collisions);
        assert_eq!(r.collisions.len(), CollisionPlace::ALL.len());
        assert!(r.violations.contains_key("stop_in_stop_region"));
        for e in &a.episodes {
            assert_eq!(
                e.collision.is_some(),
                e.outcome == OutcomeKind::Collision,
                "{e:?}"
            );
            assert_eq!(
                e.formula.is_some(),
                e.outcome == OutcomeKind::Violation && e.rule.as_deref() != Some("left_road")
            );
            assert!(e.simulations.is_none());
        }
        let mean = a.episodes.iter().map(|e| f64::from(e.steps)).sum::<f64>() / 30.0;
        assert!((a.report.mean_steps - mean).abs() < 1e-9);
        // an older report without reasons still reads
        let mut old = serde_json::to_value(&a.report).unwrap();
        old.as_object_mut().unwrap().remove("reasons");
        let back: HierarchyReport = serde_json::from_value(old).unwrap();
        assert_eq!(back.reasons, Reasons::default());
    }

    #[test]
    fn option_evaluation_is_independent_of_jobs() {
        let lib = OptionLibrary::standard();
        let sc = Scenario::default();
        let mut plan = EvalPlan::new(40, 3, 1);
        let a = evaluate_option(OptionKind::Stop, &sc, &lib, &plan, &NoProgress).unwrap();
        plan.jobs = 2;
        let b = evaluate_option(OptionKind::Stop, &sc, &lib, &plan, &NoProgress).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.terminations.values().sum::<u64>(), 40);
    }
}
