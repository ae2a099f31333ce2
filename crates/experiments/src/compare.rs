//! The planner comparison (`wisemove compare`): a grid of planners evaluated on
//! the same episodes, each with and without the runtime shield, reported as
//! safety (LTL violations, collisions), progress (success, time to the goal) and
//! compute (wall-clock milliseconds per decision).
//!
//! # The grid
//!
//! For every scenario of the comparison ([`ScenarioSpec`]), the rows are, in
//! order:
//!
//! - for every hierarchy given ([`Entrant`]) `H`: "`H`, high level" (its high-level
//!   policy chooses every option, no search) and "`H` + MCTS `k`" for every `k` of
//!   [`ComparePlan::mcts`] (the file's MCTS constants if it has an MCTS planner,
//!   else the defaults, with `k` iterations);
//! - the baselines "programmed" (programmed options and high level on the
//!   scenario's world, [`HierarchyConfig::programmed_on`], so with its
//!   specification) and "random high level" (programmed options, a uniformly
//!   random high level);
//!
//! and each row twice, without and with the shield (only without when
//! [`ComparePlan::shield_rows`] is off). The shield of the "with" rows is the
//! hierarchy file's `shield` block when it has one, else the default option
//! shield ([`ShieldConfig::default_option`]); the baselines use the default.
//!
//! Without explicit scenarios, each hierarchy runs on its own scenario and the
//! baselines run on every scenario the hierarchies name (hierarchies naming the
//! same scenario share a group). With explicit scenarios, every scenario replaces
//! each hierarchy's own, and every row runs on every scenario.
//!
//! # Measures
//!
//! Every row runs episodes `seed .. seed + episodes` ([`crate::evaluate`]), so all
//! rows see the same starts and traffic (the same episodes, up to what the ego's
//! own choices change). Time to the goal is the mean steps × the scenario's step
//! (`dt`) over the row's successful episodes. Milliseconds per decision are the
//! wall time of each decision (one call of the decider: the shield's check and the
//! search or the high-level policy's choice), measured by [`Timed`] around the
//! decider; they are reported as the mean and the 99th percentile (nearest rank)
//! over the row's decisions. Timings are wall-clock on the machine that ran the
//! comparison and noisy; an episode runs on one thread (`jobs` spreads episodes
//! over threads, and threads sharing cores slow each other). Everything in a
//! report except [`RowReport::timing`] depends only on the seed, whatever the
//! number of threads.

use std::time::Instant;

use serde::{Deserialize, Serialize};
use wisemove_options::hierarchy::Decide;
use wisemove_options::{
    Hierarchy, HierarchyConfig, HierarchyError, MctsParams, OptionKind, OptionMask, PlannerConfig,
    Planning, PolicyRef, ShieldConfig,
};
use wisemove_planning::planner::Overrides;
use wisemove_planning::Planner;
use wisemove_rl::progress::{from_fn, Progress};
use wisemove_worlds::trace::Decision;
use wisemove_worlds::{OutcomeKind, PredictionModel, Scenario, World, WorldKind};

use crate::evaluate::{evaluate_hierarchy_decider, EvalError, EvalPlan, Reasons};

/// The default MCTS budgets of the grid (iterations per decision).
pub const DEFAULT_MCTS: [u32; 3] = [10, 100, 1000];

/// A hierarchy taking part in the comparison.
pub struct Entrant {
    /// Its name in the rows (e.g. the file's stem, `learned`).
    pub name: String,
    /// Its policies.
    pub hierarchy: Hierarchy,
    /// Its file's planner and shield ([`HierarchyConfig::planning`]): where the
    /// MCTS constants and the shield of its rows come from.
    pub planning: Planning,
    /// Its own scenario.
    pub scenario: Scenario,
}

/// A scenario replacing every hierarchy's own (`compare --scenario FILE`).
#[derive(Clone, Debug)]
pub struct ScenarioSpec {
    /// Its name in the report (e.g. the file's path).
    pub name: String,
    /// The scenario.
    pub scenario: Scenario,
}

/// What to compare over.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ComparePlan {
    /// Episodes per row (at least 1).
    pub episodes: u64,
    /// Seed of episode 0.
    pub seed: u64,
    /// Worker threads (at least 1); only the timings depend on it.
    pub jobs: usize,
    /// The MCTS budgets of the hierarchies' search rows (each at least 1, no
    /// repeats; empty: no search rows).
    pub mcts: Vec<u32>,
    /// Whether every row also runs with the shield (off: only without).
    pub shield_rows: bool,
    /// The prediction models every row that simulates (MCTS or the shield) runs
    /// under, one row each (empty: each row's own, as its file says).
    #[serde(default)]
    pub models: Vec<PredictionModel>,
}

/// Why a comparison cannot run or failed.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The plan is unusable (it names the field).
    #[error("{0}")]
    Plan(String),
    /// A row's planner or shield is unusable.
    #[error("{row}: {message}")]
    Planning {
        /// The row's label.
        row: String,
        /// What is wrong.
        message: String,
    },
    /// A baseline hierarchy could not be built.
    #[error("baseline {name}: {source}")]
    Baseline {
        /// The baseline's name.
        name: &'static str,
        /// Why.
        source: HierarchyError,
    },
    /// A row's evaluation failed.
    #[error("{row} on {scenario}: {source}")]
    Eval {
        /// The row's label.
        row: String,
        /// The scenario's name.
        scenario: String,
        /// Why (boxed: an evaluation error is large).
        source: Box<EvalError>,
    },
}

/// Who chooses the options in a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RowKind {
    /// A given hierarchy's high-level policy, no search.
    HighLevel,
    /// A given hierarchy with MCTS at this many iterations.
    Mcts {
        /// Simulations per decision.
        iterations: u32,
    },
    /// The programmed baseline.
    Programmed,
    /// The random high level baseline (programmed options).
    Random,
}

/// One row of the grid, before it runs.
pub struct Row<'a> {
    /// Its label without the shield (`learned + MCTS 100`).
    pub label: String,
    /// The hierarchy's name (`programmed` and `random high level` for the
    /// baselines).
    pub hierarchy: String,
    /// Who chooses.
    pub kind: RowKind,
    /// Whether the shield runs.
    pub shield: bool,
    /// The prediction model set for it ([`ComparePlan::models`]; `None`: its
    /// file's).
    pub model: Option<PredictionModel>,
    /// Its planner and shield.
    pub planning: Planning,
    policies: &'a Hierarchy,
}

/// The rows run on one scenario.
pub struct Group<'a> {
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario.
    pub scenario: Scenario,
    /// The rows, in report order.
    pub rows: Vec<Row<'a>>,
}

/// The baseline hierarchies of every world (built once; rows borrow them): each
/// world's programmed hierarchy ([`HierarchyConfig::programmed_on`]: its own
/// specification) and the same with a random high level.
pub struct Baselines {
    by_world: Vec<(WorldKind, Hierarchy, Hierarchy)>,
}

impl Baselines {
    /// Builds the programmed and the random-high-level hierarchies of every world.
    pub fn build() -> Result<Baselines, CompareError> {
        let mut by_world = Vec::new();
        for world in WorldKind::ALL {
            let config = HierarchyConfig::programmed_on(world);
            let programmed =
                Hierarchy::build(&config).map_err(|source| CompareError::Baseline {
                    name: "programmed",
                    source,
                })?;
            let mut random = config;
            random.high_level.policy = PolicyRef::Random;
            let random = Hierarchy::build(&random).map_err(|source| CompareError::Baseline {
                name: "random high level",
                source,
            })?;
            by_world.push((world, programmed, random));
        }
        Ok(Baselines { by_world })
    }

    /// The programmed and the random-high-level hierarchy of `world`.
    fn of(&self, world: WorldKind) -> (&Hierarchy, &Hierarchy) {
        let (_, programmed, random) = self
            .by_world
            .iter()
            .find(|(w, _, _)| *w == world)
            .expect("every world has its baselines");
        (programmed, random)
    }
}

/// The shield of a row with the shield on: the file's, else the default one.
fn shield_of(file: &Planning) -> ShieldConfig {
    match &file.shield {
        ShieldConfig::None => ShieldConfig::default_option(),
        s => s.clone(),
    }
}

/// Checks `plan`; the message names the field.
pub fn check_plan(plan: &ComparePlan) -> Result<(), CompareError> {
    let bad = |m: String| Err(CompareError::Plan(m));
    if plan.episodes == 0 {
        return bad("episodes must be at least 1".into());
    }
    if plan.jobs == 0 {
        return bad("jobs must be at least 1".into());
    }
    for (i, &k) in plan.mcts.iter().enumerate() {
        if k == 0 {
            return bad(
                "mcts: 0 iterations is the high-level row, which every hierarchy has; \
                 list search budgets of at least 1"
                    .into(),
            );
        }
        if plan.mcts[..i].contains(&k) {
            return bad(format!("mcts: {k} is listed twice"));
        }
    }
    for (i, m) in plan.models.iter().enumerate() {
        if plan.models[..i].contains(m) {
            return bad(format!("models: {m} is listed twice"));
        }
    }
    Ok(())
}

/// The grid of `entrants` (at least one) on `scenarios` (empty: each hierarchy's
/// own; see the module docs), every row's planning checked; nothing runs yet.
pub fn grid<'a>(
    entrants: &'a [Entrant],
    scenarios: &[ScenarioSpec],
    baselines: &'a Baselines,
    plan: &ComparePlan,
) -> Result<Vec<Group<'a>>, CompareError> {
    check_plan(plan)?;
    if entrants.is_empty() {
        return Err(CompareError::Plan("no hierarchy to compare".into()));
    }
    // (scenario name, scenario, entrants on it)
    let mut layout: Vec<(String, Scenario, Vec<&Entrant>)> = Vec::new();
    if scenarios.is_empty() {
        for e in entrants {
            match layout.iter_mut().find(|g| g.1 == e.scenario) {
                Some(g) => {
                    g.0.push_str(&format!(", {}", e.name));
                    g.2.push(e);
                }
                None => layout.push((
                    format!("own scenario of {}", e.name),
                    e.scenario.clone(),
                    vec![e],
                )),
            }
        }
    } else {
        for s in scenarios {
            layout.push((
                s.name.clone(),
                s.scenario.clone(),
                entrants.iter().collect(),
            ));
        }
    }
    let shields: &[bool] = if plan.shield_rows {
        &[false, true]
    } else {
        &[false]
    };
    let mut groups = Vec::new();
    for (scenario_name, scenario, members) in layout {
        let mut rows = Vec::new();
        let mut push = |label: String,
                        hierarchy: &str,
                        kind: RowKind,
                        planner: PlannerConfig,
                        file: &Planning,
                        policies: &'a Hierarchy|
         -> Result<(), CompareError> {
            for &shield in shields {
                let planning = Planning {
                    planner: planner.clone(),
                    shield: if shield {
                        shield_of(file)
                    } else {
                        ShieldConfig::None
                    },
                };
                let simulates =
                    planning.shield.is_on() || matches!(planning.planner, PlannerConfig::Mcts(_));
                let models: Vec<Option<PredictionModel>> = if simulates && !plan.models.is_empty() {
                    plan.models.iter().copied().map(Some).collect()
                } else {
                    vec![None]
                };
                for model in models {
                    let planning = match model {
                        Some(model) => Overrides {
                            model: Some(model),
                            ..Overrides::default()
                        }
                        .apply(&planning, policies.options())
                        .map_err(|e| CompareError::Planning {
                            row: label.clone(),
                            message: e.to_string(),
                        })?,
                        None => planning.clone(),
                    };
                    let row = Row {
                        label: label.clone(),
                        hierarchy: hierarchy.to_string(),
                        kind,
                        shield,
                        model,
                        planning,
                        policies,
                    };
                    Planner::new(&row.planning, policies.options()).map_err(|e| {
                        CompareError::Planning {
                            row: row.full_label(),
                            message: e.to_string(),
                        }
                    })?;
                    rows.push(row);
                }
            }
            Ok(())
        };
        for e in members {
            push(
                format!("{}, high level", e.name),
                &e.name,
                RowKind::HighLevel,
                PlannerConfig::None,
                &e.planning,
                &e.hierarchy,
            )?;
            let base = match &e.planning.planner {
                PlannerConfig::Mcts(m) => m.clone(),
                PlannerConfig::None => MctsParams::default(),
            };
            for &iterations in &plan.mcts {
                push(
                    format!("{} + MCTS {iterations}", e.name),
                    &e.name,
                    RowKind::Mcts { iterations },
                    PlannerConfig::Mcts(MctsParams {
                        iterations,
                        ..base.clone()
                    }),
                    &e.planning,
                    &e.hierarchy,
                )?;
            }
        }
        let none = Planning::default();
        let (programmed, random) = baselines.of(scenario.world);
        push(
            "programmed".into(),
            "programmed",
            RowKind::Programmed,
            PlannerConfig::None,
            &none,
            programmed,
        )?;
        push(
            "random high level".into(),
            "random high level",
            RowKind::Random,
            PlannerConfig::None,
            &none,
            random,
        )?;
        groups.push(Group {
            scenario_name,
            scenario,
            rows,
        });
    }
    Ok(groups)
}

impl Row<'_> {
    /// The label with the shield and the model set for it (`learned + MCTS 100,
    /// shield`, `learned + MCTS 100, shield [believed]`).
    pub fn full_label(&self) -> String {
        let mut label = self.label.clone();
        if self.shield {
            label.push_str(", shield");
        }
        if let Some(m) = self.model {
            label.push_str(&format!(" [{m}]"));
        }
        label
    }
}

/// What a [`Timed`] decider gathered over one episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecisionLog {
    /// Wall time of each decision, nanoseconds: the choice and, with an action
    /// shield, its checks of every step of the option the decision started.
    pub nanos: Vec<u64>,
    /// World steps at which the action shield replaced the option's action.
    pub brakes: u64,
    /// Decisions at which the shield vetoed at least one option.
    pub vetoes: u64,
    /// Decisions at which the shield vetoed every option (its fallback).
    pub fallbacks: u64,
}

/// A decider that measures the wall time of each decision of the decider it
/// wraps, and counts the shield's vetoes its decisions record; it decides
/// exactly as the wrapped one.
#[derive(Clone, Debug)]
pub struct Timed<D> {
    inner: D,
    log: DecisionLog,
}

impl<D> Timed<D> {
    /// Wraps `inner`.
    pub fn new(inner: D) -> Timed<D> {
        Timed {
            inner,
            log: DecisionLog::default(),
        }
    }

    /// What was gathered since the last call (the log starts empty again).
    pub fn take(&mut self) -> DecisionLog {
        std::mem::take(&mut self.log)
    }
}

impl<D: Decide> Decide for Timed<D> {
    fn start_episode(&mut self, seed: u64) {
        self.inner.start_episode(seed);
    }

    /// Delegates, and adds the check's time to the decision that started the
    /// running option.
    fn guard_action(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        kind: OptionKind,
        action: wisemove_worlds::Action,
    ) -> Result<(wisemove_worlds::Action, bool), HierarchyError> {
        let start = Instant::now();
        let result = self.inner.guard_action(hierarchy, world, kind, action);
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        if let Some(last) = self.log.nanos.last_mut() {
            *last = last.saturating_add(nanos);
        }
        if let Ok((_, true)) = &result {
            self.log.brakes += 1;
        }
        result
    }

    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError> {
        let start = Instant::now();
        let result = self.inner.decide(hierarchy, world, available);
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.log.nanos.push(nanos);
        if let Ok((
            _,
            Some(Decision {
                shield: Some(s), ..
            }),
        )) = &result
        {
            self.log.vetoes += 1;
            if s.fallback {
                self.log.fallbacks += 1;
            }
        }
        result
    }
}

/// A row's decision times (wall clock; not reproducible).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Mean milliseconds per decision.
    pub mean_ms: f64,
    /// 99th percentile (nearest rank) of the milliseconds per decision.
    pub p99_ms: f64,
    /// The slowest decision, milliseconds.
    pub max_ms: f64,
    /// Wall time of the row's whole evaluation, seconds.
    pub seconds: f64,
}

/// One row of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RowReport {
    /// The label with the shield (`learned + MCTS 100, shield`).
    pub label: String,
    /// The hierarchy's name (`programmed`, `random high level` for the
    /// baselines).
    pub hierarchy: String,
    /// Who chooses.
    pub kind: RowKind,
    /// Whether the shield ran.
    pub shield: bool,
    /// The prediction model set for the row (absent: its file's, in `planning`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<PredictionModel>,
    /// Its planner and shield, as a hierarchy file writes them.
    pub planning: PlanningRecord,
    /// Episodes run.
    pub episodes: u64,
    /// Success, % of episodes.
    pub success: f64,
    /// LTL (traffic-rule) violation, %.
    pub violation: f64,
    /// Collision, %.
    pub collision: f64,
    /// Timeout, %.
    pub timeout: f64,
    /// Violation plus collision, %.
    pub safety_failures: f64,
    /// Mean time to the goal of the successful episodes, s (`None` without a
    /// success).
    pub time_to_goal: Option<f64>,
    /// Decisions (options started) over all episodes.
    pub decisions: u64,
    /// Decisions at which the shield vetoed at least one option.
    pub shield_vetoes: u64,
    /// Decisions at which the shield vetoed every option.
    pub shield_fallbacks: u64,
    /// Why the failing episodes failed (counts of episodes).
    pub reasons: Reasons,
    /// Wall-clock decision times: the only part of a report that depends on the
    /// machine and the threads.
    pub timing: Timing,
}

/// A row's planner and shield in the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanningRecord {
    /// The planner (`{"kind": "none"}` or the MCTS constants).
    pub planner: PlannerConfig,
    /// The shield (`{"kind": "none"}` or its parameters).
    pub shield: ShieldConfig,
}

/// The rows run on one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupReport {
    /// The scenario's name.
    pub scenario: String,
    /// Its step, s (time to the goal is steps × this).
    pub dt: f64,
    /// The rows, in grid order.
    pub rows: Vec<RowReport>,
}

/// The report of a comparison (`wisemove compare --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareReport {
    /// Episodes per row.
    pub episodes: u64,
    /// Seed of episode 0.
    pub seed: u64,
    /// Worker threads the timings were measured with.
    pub jobs: usize,
    /// The MCTS budgets of the search rows.
    pub mcts: Vec<u32>,
    /// One group per scenario.
    pub groups: Vec<GroupReport>,
}

/// The `q`-quantile (nearest rank) of `sorted` (ascending); 0 when empty.
fn nearest_rank(sorted: &[u64], q: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Runs `groups` (from [`grid`]) with `plan`; `progress` is told of every episode
/// as the episodes done of its row, the event's work named by the row's full
/// label (from any thread).
pub fn run_grid(
    groups: &[Group<'_>],
    plan: &ComparePlan,
    progress: &dyn Progress,
) -> Result<CompareReport, CompareError> {
    check_plan(plan)?;
    let eval_plan = EvalPlan::new(plan.episodes, plan.seed, plan.jobs);
    let mut reports = Vec::new();
    for g in groups {
        let mut rows = Vec::new();
        for row in &g.rows {
            let label = row.full_label();
            let planner = Planner::new(&row.planning, row.policies.options()).map_err(|e| {
                CompareError::Planning {
                    row: label.clone(),
                    message: e.to_string(),
                }
            })?;
            let planned = planner.searches();
            let timed = Timed::new(planner);
            let tick = from_fn(|e| progress.event(e.within(&label)));
            let start = Instant::now();
            let (evaluation, logs) = evaluate_hierarchy_decider(
                row.policies,
                &g.scenario,
                &eval_plan,
                &timed,
                planned,
                Timed::take,
                &tick,
            )
            .map_err(|source| CompareError::Eval {
                row: label.clone(),
                scenario: g.scenario_name.clone(),
                source: Box::new(source),
            })?;
            let seconds = start.elapsed().as_secs_f64();
            rows.push(row_report(
                row,
                label,
                &g.scenario,
                evaluation,
                logs,
                seconds,
            ));
        }
        reports.push(GroupReport {
            scenario: g.scenario_name.clone(),
            dt: g.scenario.dt,
            rows,
        });
    }
    Ok(CompareReport {
        episodes: plan.episodes,
        seed: plan.seed,
        jobs: plan.jobs,
        mcts: plan.mcts.clone(),
        groups: reports,
    })
}

fn row_report(
    row: &Row<'_>,
    label: String,
    scenario: &Scenario,
    evaluation: crate::evaluate::HierarchyEvaluation,
    logs: Vec<DecisionLog>,
    seconds: f64,
) -> RowReport {
    let r = &evaluation.report;
    let goal_steps: Vec<f64> = evaluation
        .episodes
        .iter()
        .filter(|e| e.outcome == OutcomeKind::Success)
        .map(|e| f64::from(e.steps))
        .collect();
    let time_to_goal = (!goal_steps.is_empty())
        .then(|| goal_steps.iter().sum::<f64>() / goal_steps.len() as f64 * scenario.dt);
    let mut nanos: Vec<u64> = logs.iter().flat_map(|l| l.nanos.iter().copied()).collect();
    nanos.sort_unstable();
    let ms = |n: u64| n as f64 / 1e6;
    let timing = Timing {
        mean_ms: if nanos.is_empty() {
            0.0
        } else {
            nanos.iter().map(|&n| ms(n)).sum::<f64>() / nanos.len() as f64
        },
        p99_ms: ms(nearest_rank(&nanos, 0.99)),
        max_ms: ms(nanos.last().copied().unwrap_or(0)),
        seconds,
    };
    RowReport {
        label,
        hierarchy: row.hierarchy.clone(),
        kind: row.kind,
        shield: row.shield,
        model: row.model,
        planning: PlanningRecord {
            planner: row.planning.planner.clone(),
            shield: row.planning.shield.clone(),
        },
        episodes: r.episodes,
        success: r.outcomes.success,
        violation: r.outcomes.violation,
        collision: r.outcomes.collision,
        timeout: r.outcomes.timeout,
        safety_failures: r.outcomes.violation + r.outcomes.collision,
        time_to_goal,
        decisions: nanos.len() as u64,
        shield_vetoes: logs.iter().map(|l| l.vetoes).sum(),
        shield_fallbacks: logs.iter().map(|l| l.fallbacks).sum(),
        reasons: r.reasons.clone(),
        timing,
    }
}

/// The names of the hierarchies in the rows: the file stems, or the paths when
/// two stems are the same.
pub fn entrant_names(paths: &[std::path::PathBuf]) -> Vec<String> {
    let stem = |p: &std::path::Path| {
        p.file_stem().map_or_else(
            || p.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        )
    };
    let stems: Vec<String> = paths.iter().map(|p| stem(p)).collect();
    let unique = stems.iter().collect::<std::collections::HashSet<_>>().len() == stems.len();
    if unique {
        stems
    } else {
        paths.iter().map(|p| p.display().to_string()).collect()
    }
}

/// Runs the whole comparison: [`grid`], then [`run_grid`].
pub fn compare(
    entrants: &[Entrant],
    scenarios: &[ScenarioSpec],
    plan: &ComparePlan,
    progress: &dyn Progress,
) -> Result<CompareReport, CompareError> {
    let baselines = Baselines::build()?;
    let groups = grid(entrants, scenarios, &baselines, plan)?;
    run_grid(&groups, plan, progress)
}

/// The report as text: per scenario, one line per row with success, LTL
/// violation, collision and timeout (% of episodes), the mean time to the goal of
/// the successful episodes (s), the decisions the shield vetoed at (% of
/// decisions) and the mean and 99th-percentile milliseconds per decision.
pub fn render_table(report: &CompareReport) -> String {
    let mut out = String::new();
    let width = report
        .groups
        .iter()
        .flat_map(|g| g.rows.iter().map(|r| r.label.len()))
        .max()
        .unwrap_or(0)
        .max("planner".len());
    for (i, g) in report.groups.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&format!(
            "{} episodes per row, seeds {} to {}, on {}\n",
            report.episodes,
            report.seed,
            report.seed.wrapping_add(report.episodes.saturating_sub(1)),
            g.scenario
        ));
        out.push_str(&format!(
            "{:<width$} {:>8} {:>10} {:>10} {:>8} {:>8} {:>7} {:>9} {:>9}\n",
            "planner",
            "success%",
            "violation%",
            "collision%",
            "timeout%",
            "to goal",
            "vetoed%",
            "ms/dec",
            "p99 ms",
        ));
        for r in &g.rows {
            let goal = r
                .time_to_goal
                .map_or_else(|| "-".to_string(), |t| format!("{t:.1}s"));
            let vetoed = if r.shield {
                format!(
                    "{:.1}",
                    100.0 * r.shield_vetoes as f64 / r.decisions.max(1) as f64
                )
            } else {
                "-".to_string()
            };
            out.push_str(&format!(
                "{:<width$} {:>8.1} {:>10.1} {:>10.1} {:>8.1} {:>8} {:>7} {:>9} {:>9}\n",
                r.label,
                r.success,
                r.violation,
                r.collision,
                r.timeout,
                goal,
                vetoed,
                format_ms(r.timing.mean_ms),
                format_ms(r.timing.p99_ms),
            ));
        }
    }
    out
}

/// Milliseconds with two or three significant digits (`0.00042`, `0.012`,
/// `1.23`, `45.6`, `1234`).
fn format_ms(ms: f64) -> String {
    if ms < 0.001 {
        format!("{ms:.5}")
    } else if ms < 0.01 {
        format!("{ms:.4}")
    } else if ms < 0.1 {
        format!("{ms:.3}")
    } else if ms < 10.0 {
        format!("{ms:.2}")
    } else if ms < 100.0 {
        format!("{ms:.1}")
    } else {
        format!("{ms:.0}")
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn rows_are_named_by_stem_unless_two_stems_clash() {
        let p = |s: &str| std::path::PathBuf::from(s);
        assert_eq!(
            entrant_names(&[p("configs/learned.json"), p("x/programmed.json")]),
            ["learned", "programmed"]
        );
        assert_eq!(
            entrant_names(&[p("a/learned.json"), p("b/learned.json")]),
            ["a/learned.json", "b/learned.json"]
        );
    }
    use super::*;
    use wisemove_rl::NoProgress;

    fn entrant() -> Entrant {
        let config = HierarchyConfig::programmed();
        Entrant {
            name: "p".into(),
            hierarchy: Hierarchy::build(&config).unwrap(),
            planning: config.planning(),
            scenario: Scenario::default(),
        }
    }

    fn plan(episodes: u64, jobs: usize) -> ComparePlan {
        ComparePlan {
            episodes,
            seed: 40,
            jobs,
            mcts: vec![2],
            shield_rows: true,
            models: Vec::new(),
        }
    }

    #[test]
    fn every_simulating_row_runs_under_every_model_asked_for() {
        let entrants = [entrant()];
        let baselines = Baselines::build().unwrap();
        let mut p = plan(1, 1);
        p.models = vec![PredictionModel::Oracle, PredictionModel::Believed];
        let groups = grid(&entrants, &[], &baselines, &p).unwrap();
        let labels: Vec<String> = groups[0].rows.iter().map(Row::full_label).collect();
        assert_eq!(
            labels[..5],
            [
                "p, high level",
                "p, high level, shield [oracle]",
                "p, high level, shield [believed]",
                "p + MCTS 2 [oracle]",
                "p + MCTS 2 [believed]",
            ]
        );
        assert_eq!(labels.len(), 13);
        for r in &groups[0].rows {
            if let (Some(m), PlannerConfig::Mcts(params)) = (r.model, &r.planning.planner) {
                assert_eq!(params.model, m);
            }
            if let (Some(m), ShieldConfig::Option(params)) = (r.model, &r.planning.shield) {
                assert_eq!(params.model, m);
            }
        }
        p.models = vec![PredictionModel::Oracle, PredictionModel::Oracle];
        let e = grid(&entrants, &[], &baselines, &p).err().unwrap();
        assert!(
            e.to_string().contains("models: oracle is listed twice"),
            "{e}"
        );
    }

    #[test]
    fn the_grid_has_every_row_with_and_without_the_shield() {
        let entrants = [entrant()];
        let baselines = Baselines::build().unwrap();
        let groups = grid(&entrants, &[], &baselines, &plan(1, 1)).unwrap();
        assert_eq!(groups.len(), 1);
        let labels: Vec<String> = groups[0].rows.iter().map(Row::full_label).collect();
        assert_eq!(
            labels,
            [
                "p, high level",
                "p, high level, shield",
                "p + MCTS 2",
                "p + MCTS 2, shield",
                "programmed",
                "programmed, shield",
                "random high level",
                "random high level, shield"
            ]
        );
        for r in &groups[0].rows {
            assert_eq!(r.shield, r.planning.shield.is_on());
        }
        let mut off = plan(1, 1);
        off.shield_rows = false;
        off.mcts.clear();
        let two = [
            ScenarioSpec {
                name: "a".into(),
                scenario: Scenario::default(),
            },
            ScenarioSpec {
                name: "b".into(),
                scenario: Scenario::default(),
            },
        ];
        let groups = grid(&entrants, &two, &baselines, &off).unwrap();
        assert_eq!(groups.len(), 2);
        assert_eq!(groups[1].rows.len(), 3);
        assert!(groups[1].rows.iter().all(|r| !r.shield));
    }

    #[test]
    fn bad_plans_are_refused() {
        let entrants = [entrant()];
        let baselines = Baselines::build().unwrap();
        for (p, needle) in [
            (plan(0, 1), "episodes"),
            (plan(1, 0), "jobs"),
            (
                ComparePlan {
                    mcts: vec![0],
                    ..plan(1, 1)
                },
                "high-level row",
            ),
            (
                ComparePlan {
                    mcts: vec![3, 3],
                    ..plan(1, 1)
                },
                "twice",
            ),
        ] {
            let e = grid(&entrants, &[], &baselines, &p).err().unwrap();
            assert!(e.to_string().contains(needle), "{e}");
        }
        assert!(grid(&[], &[], &baselines, &plan(1, 1)).is_err());
    }

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<u64> = (1..=100).collect();
        assert_eq!(nearest_rank(&v, 0.99), 99);
        assert_eq!(nearest_rank(&v, 1.0), 100);
        assert_eq!(nearest_rank(&[7], 0.99), 7);
        assert_eq!(nearest_rank(&[], 0.99), 0);
        let v: Vec<u64> = (1..=10).collect();
        assert_eq!(nearest_rank(&v, 0.99), 10);
    }

    #[test]
    fn a_comparison_is_independent_of_jobs_but_its_timings() {
        let entrants = [entrant()];
        let mut a = compare(&entrants, &[], &plan(6, 1), &NoProgress).unwrap();
        let mut b = compare(&entrants, &[], &plan(6, 2), &NoProgress).unwrap();
        for r in a.groups[0].rows.iter().chain(&b.groups[0].rows) {
            assert!(r.decisions > 0 && r.timing.mean_ms > 0.0, "{}", r.label);
            assert!(r.timing.p99_ms <= r.timing.max_ms);
            let total = r.success + r.violation + r.collision + r.timeout;
            assert!((total - 100.0).abs() < 1e-9);
            assert!(r.shield || r.shield_vetoes == 0, "{}", r.label);
        }
        for r in a.groups[0].rows.iter_mut().chain(&mut b.groups[0].rows) {
            r.timing = Timing::default();
        }
        b.jobs = 1;
        assert_eq!(a, b);
        let text = render_table(&a);
        assert!(text.contains("random high level, shield"), "{text}");
        assert_eq!(text.lines().count(), 2 + 8);
        // the chart: two panels per scenario and a legend, every planner's colour
        let chart = crate::plot::compare_chart(&a);
        let has = |c: [u8; 3]| chart.data.chunks_exact(3).any(|p| p == c);
        for c in &crate::plot::COMPARE_COLOURS[..4] {
            assert!(has(*c), "{c:?}");
        }
        assert!(!has(crate::plot::COMPARE_COLOURS[4]), "four planners");
        let two = CompareReport {
            groups: vec![a.groups[0].clone(), a.groups[0].clone()],
            ..a.clone()
        };
        let taller = crate::plot::compare_chart(&two);
        assert_eq!(taller.width, chart.width);
        assert!(taller.height > chart.height + 300);
    }

    #[test]
    fn the_baselines_follow_the_scenarios_world() {
        let baselines = Baselines::build().unwrap();
        for world in WorldKind::ALL {
            let (programmed, random) = baselines.of(world);
            let spec = wisemove_options::OptionsSpec::standard_for(world);
            assert_eq!(programmed.library.spec(), spec, "{world}");
            assert_eq!(random.library.spec(), spec, "{world}");
        }
        assert_ne!(
            baselines.of(WorldKind::SimpleIntersection).0.library.spec(),
            baselines.of(WorldKind::TwoWayStop).0.library.spec()
        );
    }
}
