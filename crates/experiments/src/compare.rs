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
//!   scenario's world, [`HierarchyConfig::programmed_on`](wisemove_options::HierarchyConfig::programmed_on), so with its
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

mod grid;
mod table;
mod timed;

use std::time::Instant;

use serde::{Deserialize, Serialize};
use wisemove_options::{PlannerConfig, ShieldConfig};
use wisemove_planning::Planner;
use wisemove_rl::progress::{from_fn, Progress};
use wisemove_worlds::{OutcomeKind, PredictionModel, Scenario};

use crate::evaluate::{evaluate_hierarchy_decider, EvalPlan, Reasons};

pub use grid::{
    check_plan, grid, Baselines, CompareError, ComparePlan, Entrant, Group, Row, RowKind,
    ScenarioSpec, DEFAULT_MCTS,
};
pub use table::render_table;
pub use timed::{DecisionLog, Timed};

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

/// Runs `groups` (from [`grid`](fn@grid)) with `plan`; `progress` is told of every episode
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

/// Runs the whole comparison: [`grid`](fn@grid), then [`run_grid`].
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
    use wisemove_options::{Hierarchy, HierarchyConfig};
    use wisemove_rl::NoProgress;
    use wisemove_worlds::WorldKind;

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
