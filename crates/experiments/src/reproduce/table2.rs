//! Table 2 (see the module docs of [`super`]): low-level policies trained with and
//! without their additional LTL, each trial a `train low` run evaluated on option
//! episodes, the cells' statistics and the printed table; and the pieces a sweep of
//! the protocol reuses (`python -m wisemove.sweep`: [`run_table2_trial`],
//! [`table2_scored_cell`], [`table2_grid_text`]), so that it gives and prints
//! exactly the command's numbers. The chart is [`crate::plot::table2_chart`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize, Serializer};
use wisemove_options::{OptionKind, OptionParams, OptionsSpec, Profile};
use wisemove_rl::{Event, Progress};

use super::{
    mean_std_text, ordered_map, plan_error, pool, prepare_dir, stage_seed, train_and_evaluate,
    wall_time_text, write_chart, ReproduceError, Resources,
};
use crate::evaluate::FailureClass;
use crate::runs::{write_json, LowRun, Selection};

/// The paper's Table 2, mean (std) % success per option (KeepLane, Stop, Wait,
/// Follow, ChangeLane), trained without the additional LTL.
pub const PAPER_TABLE2_WITHOUT: [(f64, f64); 5] = [
    (7.7, 21.4),
    (53.9, 32.0),
    (36.7, 43.3),
    (52.0, 19.6),
    (60.9, 34.0),
];
/// The paper's Table 2, trained with the additional LTL.
pub const PAPER_TABLE2_WITH: [(f64, f64); 5] = [
    (78.1, 29.4),
    (87.6, 20.4),
    (78.3, 28.8),
    (81.0, 15.4),
    (92.8, 14.3),
];

/// The settings of a Table 2 run (`DIR/table2-plan.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2Plan {
    /// The options, by name (default all five, in the paper's order).
    pub options: Vec<String>,
    /// Independently trained policies per cell. Default 10.
    pub trials: usize,
    /// Training steps per policy. Default 100,000.
    pub steps: usize,
    /// Option episodes per evaluation. Default 100.
    pub episodes: u64,
    /// Seed of the protocol.
    pub seed: u64,
    /// Which policy of each trial is kept ([`Selection`]; a plan file without it
    /// gets the default).
    #[serde(default)]
    pub selection: Selection,
    /// The training profile of every trial. Default `verdict` (the paper's
    /// protocol; its selection keeps the last policy); a plan file without this
    /// field gets `shaped`, [`Profile`]'s default.
    #[serde(default)]
    pub profile: Profile,
    /// The options specification every trial trains and is scored with; the
    /// shipped one when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<OptionsSpec>,
    /// The options' constants every trial trains and is scored with; the
    /// defaults when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<OptionParams>,
}

impl Default for Table2Plan {
    fn default() -> Self {
        Table2Plan {
            options: OptionKind::ALL
                .iter()
                .map(|k| k.name().to_string())
                .collect(),
            trials: 10,
            steps: 100_000,
            episodes: 100,
            seed: 0,
            selection: Selection {
                validations: 0,
                ..Selection::default()
            },
            profile: Profile::Verdict,
            spec: None,
            params: None,
        }
    }
}

/// Mean (std) of success over a cell's trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Mean of the trials' success, %.
    pub mean: f64,
    /// Population standard deviation of the trials' success, %.
    pub std: f64,
    /// Trials.
    pub trials: usize,
    /// Each trial's success over its option episodes, %.
    pub values: Vec<f64>,
    /// The 95 % confidence interval of the mean success over trials, %: mean ±
    /// t(0.975, n−1) · s/√n with the sample standard deviation s (Student's t;
    /// clipped to 0–100; the mean alone for one trial).
    #[serde(default)]
    pub interval95: [f64; 2],
    /// Mean over trials of the option episodes in which an additional property was
    /// violated, %: monitored in both rows alike, never counted as a failure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub additional_ltl_violation: Option<f64>,
    /// Mean over trials of the option episodes that failed by waiting (ran out of
    /// time having stood still for most of the run:
    /// [`crate::evaluate::FailureClass::Waited`]), %; absent when a trial's
    /// evaluation has no failure classes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waited: Option<f64>,
}

/// The 0.975 quantile of Student's t with `df` degrees of freedom (the normal
/// one's 1.96 above 30).
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    T.get(df.wrapping_sub(1)).copied().unwrap_or(1.96)
}

impl Cell {
    /// The cell of the trials' success `values` (%), in trial order.
    pub(super) fn of(values: Vec<f64>) -> Cell {
        let n = values.len().max(1) as f64;
        let mean = values.iter().sum::<f64>() / n;
        let squares = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
        let half = if values.len() > 1 {
            t975(values.len() - 1) * (squares / (n - 1.0)).sqrt() / n.sqrt()
        } else {
            0.0
        };
        Cell {
            mean,
            std: (squares / n).sqrt(),
            trials: values.len(),
            values,
            interval95: [(mean - half).max(0.0), (mean + half).min(100.0)],
            additional_ltl_violation: None,
            waited: None,
        }
    }
}

/// The difference of two cells' mean success (`self` − `other`), points, with the
/// 95 % interval of the difference of means over independent trials (Welch:
/// t(0.975) at the Welch–Satterthwaite degrees of freedom, rounded down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Difference {
    /// The difference of the means, points.
    pub mean: f64,
    /// Its 95 % interval, points (the difference alone when either cell has one
    /// trial).
    pub interval95: [f64; 2],
}

impl Cell {
    /// `self` − `other` ([`Difference`]): the two rows of an option are trained
    /// on different seeds, so their trials are independent samples.
    pub fn minus(&self, other: &Cell) -> Difference {
        let mean = self.mean - other.mean;
        let variance = |c: &Cell| {
            let n = c.values.len() as f64;
            c.values.iter().map(|v| (v - c.mean).powi(2)).sum::<f64>() / (n - 1.0) / n
        };
        if self.values.len() < 2 || other.values.len() < 2 {
            return Difference {
                mean,
                interval95: [mean, mean],
            };
        }
        let (a, b) = (variance(self), variance(other));
        let se = (a + b).sqrt();
        let df = if a + b > 0.0 {
            (a + b).powi(2)
                / (a * a / (self.values.len() - 1) as f64 + b * b / (other.values.len() - 1) as f64)
        } else {
            1.0
        };
        let half = t975((df.floor() as usize).max(1)) * se;
        Difference {
            mean,
            interval95: [mean - half, mean + half],
        }
    }
}

/// What one Table 2 trial scored on its option episodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialScore {
    /// Success, %.
    pub success: f64,
    /// Episodes with an additional property violated, %.
    pub additional_ltl_violation: f64,
    /// Episodes that failed by waiting, %; `None` for an evaluation without
    /// failure classes.
    pub waited: Option<f64>,
}

/// A row of Table 2: cells by option name, in the paper's option order (a JSON
/// object).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cells(pub Vec<(String, Cell)>);

impl Cells {
    /// The cell of `option`.
    pub fn get(&self, option: &str) -> Option<&Cell> {
        self.0.iter().find(|(k, _)| k == option).map(|(_, c)| c)
    }
}

impl Serialize for Cells {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ordered_map(&self.0, s)
    }
}

impl<'de> Deserialize<'de> for Cells {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct InOrder;
        impl<'de> serde::de::Visitor<'de> for InOrder {
            type Value = Cells;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object of cells by option name")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Cells, A::Error> {
                let mut cells = Vec::new();
                while let Some(entry) = m.next_entry::<String, Cell>()? {
                    cells.push(entry);
                }
                Ok(Cells(cells))
            }
        }
        d.deserialize_map(InOrder)
    }
}

/// The result of Table 2 (`DIR/table2.json`); [`Table2::text`] is the table as
/// `wisemove reproduce table2` and the sweeps print it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    /// Always 2.
    pub table: u8,
    /// Trained with the additional LTL.
    pub with: Cells,
    /// Trained without it.
    pub without: Cells,
    /// Training steps per policy.
    pub steps: usize,
    /// Option episodes per evaluation.
    pub episodes: u64,
    /// Trials per cell (the paper: 100).
    pub trials: usize,
    /// Seed of the protocol.
    pub seed: u64,
    /// The first evaluation episode's seed (episodes `evaluation_seed`,
    /// `evaluation_seed + 1`, ...; `reproduce table2` evaluates from `seed`, a
    /// sweep file may choose another).
    pub evaluation_seed: u64,
    /// The training profile (`verdict`, `shaped` or `generic`).
    pub profile: Profile,
    /// Whether the plan gave its own options specification or parameters
    /// (`--spec`, `--params`; recorded in `table2-plan.json`) instead of the
    /// shipped ones; the heading says so. Absent (false) otherwise.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub own_setup: bool,
    /// Wall time of this invocation \[s\] (short when the stages were already done).
    pub wall_seconds: f64,
}

/// The place of one Table 2 trial in the table's layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TrialPlace {
    /// Trained with the additional LTL (the "with" row).
    pub additional_ltl: bool,
    /// The option.
    pub kind: OptionKind,
    /// The trial's number in its cell.
    pub trial: usize,
    /// Its training seed ([`table2_trial_seed`]).
    pub seed: u64,
    /// `{with|without}/{option}/trial-{t}`: its run directory under the table's
    /// folder, and (after `table2/`) its stage name in progress reports.
    pub name: String,
}

/// Table 2's trials in their order: the `rows` given (without the additional LTL,
/// then with it), the options in the order given, `trials` per cell, seeded from
/// the protocol seed `seed`. The one layout of `reproduce table2` and the Python
/// sweep.
pub fn table2_layout(
    kinds: &[OptionKind],
    rows: &[bool],
    trials: usize,
    seed: u64,
) -> Vec<TrialPlace> {
    let mut places = Vec::new();
    for additional_ltl in [false, true].into_iter().filter(|r| rows.contains(r)) {
        let row = if additional_ltl { "with" } else { "without" };
        for &kind in kinds {
            for trial in 0..trials {
                places.push(TrialPlace {
                    additional_ltl,
                    kind,
                    trial,
                    seed: table2_trial_seed(seed, kind, additional_ltl, trial),
                    name: format!("{row}/{kind}/trial-{trial}"),
                });
            }
        }
    }
    places
}

/// One Table 2 trial: where, and its settings.
struct Trial {
    stage: String,
    dir: PathBuf,
    kind: OptionKind,
    additional_ltl: bool,
    run: LowRun,
}

fn table2_trials(dir: &Path, plan: &Table2Plan) -> Result<Vec<Trial>, ReproduceError> {
    let kinds = plan
        .options
        .iter()
        .map(|n| OptionKind::from_name(n).map_err(|e| plan_error("options", &format!(": {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let trials = table2_layout(&kinds, &[false, true], plan.trials, plan.seed)
        .into_iter()
        .map(|place| {
            let stage = format!("table2/{}", place.name);
            Trial {
                dir: dir.join(&stage),
                stage,
                kind: place.kind,
                additional_ltl: place.additional_ltl,
                run: LowRun {
                    steps: plan.steps,
                    additional_ltl: place.additional_ltl,
                    seed: place.seed,
                    params: plan.params.clone(),
                    spec: plan.spec.clone(),
                    selection: plan.selection.clone(),
                    ..LowRun::fresh(place.kind, plan.profile)
                },
            }
        })
        .collect();
    Ok(trials)
}

/// Trains (unless done) and evaluates (unless done) one trial: its success, %.
fn table2_trial(
    trial: &Trial,
    plan: &Table2Plan,
    exec: &Resources,
    progress: &dyn Progress,
) -> Result<TrialScore, ReproduceError> {
    debug_assert_eq!(trial.run.additional_ltl, trial.additional_ltl);
    debug_assert_eq!(trial.run.option, trial.kind.name());
    run_table2_trial(
        &trial.dir,
        &trial.stage,
        &trial.run,
        plan.episodes,
        plan.seed,
        exec.checkpoint_every_low,
        progress,
    )
}

/// Runs Table 2 in `dir` (see the module docs): trains and evaluates every trial
/// not done yet, on `exec.jobs` threads; writes `table2.json` and `table2.png`.
pub fn run_table2(
    dir: &Path,
    plan: &Table2Plan,
    exec: &Resources,
    progress: &dyn Progress,
) -> Result<Table2, ReproduceError> {
    let start = Instant::now();
    if plan.trials == 0 {
        return Err(plan_error("trials", "must be at least 1"));
    }
    if plan.steps == 0 {
        return Err(plan_error("steps", "must be at least 1"));
    }
    if plan.episodes == 0 {
        return Err(plan_error("episodes", "must be at least 1"));
    }
    if plan.options.is_empty() {
        return Err(plan_error("options", "lists no option"));
    }
    let trials = table2_trials(dir, plan)?;
    let pool = pool(exec.jobs)?;
    prepare_dir(dir, "table2", plan)?;
    progress.event(Event::Planned {
        work: "table2",
        parts: trials.len() as u64,
    });
    let values: Vec<TrialScore> = pool.install(|| {
        trials
            .par_iter()
            .with_max_len(1)
            .map(|t| table2_trial(t, plan, exec, progress))
            .collect::<Result<Vec<_>, _>>()
    })?;
    let mut with = Cells::default();
    let mut without = Cells::default();
    let per_cell = plan.trials;
    for (chunk, first) in values.chunks(per_cell).zip(trials.iter().step_by(per_cell)) {
        let cells = if first.additional_ltl {
            &mut with
        } else {
            &mut without
        };
        cells
            .0
            .push((first.kind.name().to_string(), table2_scored_cell(chunk)));
    }
    let table = Table2 {
        table: 2,
        with,
        without,
        steps: plan.steps,
        episodes: plan.episodes,
        trials: plan.trials,
        seed: plan.seed,
        evaluation_seed: plan.seed,
        profile: plan.profile,
        own_setup: plan.spec.is_some() || plan.params.is_some(),
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    write_json(&dir.join("table2.json"), &table)?;
    write_chart(&dir.join("table2.png"), &crate::plot::table2_chart(&table))?;
    Ok(table)
}

/// The training seed of Table 2's trial `trial` of `kind` with or without the
/// additional LTL under the protocol seed `seed` (its place in the table).
pub fn table2_trial_seed(seed: u64, kind: OptionKind, additional_ltl: bool, trial: usize) -> u64 {
    stage_seed(
        seed,
        &[
            2,
            kind.index() as u64,
            u64::from(additional_ltl),
            trial as u64,
        ],
    )
}

/// One Table 2 trial in its run directory `dir` (named `stage` in progress
/// reports): trains the `train low` run `run` unless its policy exists (resuming
/// from its checkpoint if one is there), then evaluates the policy on `episodes`
/// option episodes (seeds `eval_seed, eval_seed + 1, ...`) unless `dir` holds its
/// `evaluation.json`; its success, %. `run_table2` runs every trial through this.
pub fn run_table2_trial(
    dir: &Path,
    stage: &str,
    run: &LowRun,
    episodes: u64,
    eval_seed: u64,
    checkpoint_every: usize,
    progress: &dyn Progress,
) -> Result<TrialScore, ReproduceError> {
    let exec = Resources {
        checkpoint_every_low: checkpoint_every,
        ..Resources::default()
    };
    let r = train_and_evaluate(dir, stage, run, episodes, eval_seed, None, &exec, progress)?;
    Ok(TrialScore {
        success: r.success,
        additional_ltl_violation: r.additional_ltl_violation,
        waited: r
            .failures
            .get(&FailureClass::Waited)
            .map(|&n| 100.0 * n as f64 / r.episodes.max(1) as f64),
    })
}

/// A Table 2 cell from its trials' success values (%), in trial order: mean and
/// population standard deviation, as `run_table2` computes them.
pub fn table2_cell(values: Vec<f64>) -> Cell {
    Cell::of(values)
}

/// A Table 2 cell from its trials' scores, in trial order, as `run_table2` makes
/// each: [`table2_cell`] of their success with the mean of their additional-LTL
/// violations.
pub fn table2_scored_cell(scores: &[TrialScore]) -> Cell {
    let mut cell = Cell::of(scores.iter().map(|t| t.success).collect());
    cell.additional_ltl_violation = Some(
        scores
            .iter()
            .map(|t| t.additional_ltl_violation)
            .sum::<f64>()
            / scores.len().max(1) as f64,
    );
    cell.waited = scores
        .iter()
        .map(|t| t.waited)
        .sum::<Option<f64>>()
        .map(|w| w / scores.len().max(1) as f64);
    cell
}

/// The paper's (mean, std) % of one row of Table 2, by option index.
type PaperRow = [(f64, f64); 5];

/// The rows of Table 2 (trained without the additional LTL, then with it) and the
/// paper's values of each.
const TABLE2_ROWS: [(&str, bool, PaperRow); 2] = [
    ("Without", false, PAPER_TABLE2_WITHOUT),
    ("With", true, PAPER_TABLE2_WITH),
];

impl Table2 {
    /// The row trained with (`true`) or without the additional LTL.
    pub fn row(&self, additional_ltl: bool) -> &Cells {
        if additional_ltl {
            &self.with
        } else {
            &self.without
        }
    }

    /// The options with a cell in either row, in the paper's order.
    fn option_names(&self) -> Vec<&'static str> {
        OptionKind::ALL
            .iter()
            .map(|k| k.name())
            .filter(|n| self.with.get(n).is_some() || self.without.get(n).is_some())
            .collect()
    }

    /// The first line of the printed table: the settings.
    fn heading(&self) -> String {
        format!(
            "Table 2 ({} profile): % success of the low-level policies, mean (std) over {} trials \
             (the paper: 100) of {} option episodes (seeds {} to {}), {} training steps each; \
             both rows scored alike (the additional properties monitored, their violations \
             counted apart, never as a failure){}",
            self.profile,
            self.trials,
            self.episodes,
            self.evaluation_seed,
            self.evaluation_seed
                .wrapping_add(self.episodes.saturating_sub(1)),
            self.steps,
            if self.own_setup {
                "; the plan's own options specification or parameters (table2-plan.json), \
                 not the shipped ones"
            } else {
                ""
            }
        )
    }

    /// The table as `wisemove reproduce table2` prints it (and a sweep of the
    /// protocol): the settings, per row with cells (without, then with the
    /// additional LTL) each option's mean (std), 95 % interval, additional-LTL
    /// violations and the paper's value, then the wall time with `trained` stages
    /// run and `cached` already done.
    pub fn text(&self, trained: u64, cached: u64) -> String {
        let names = self.option_names();
        let mut out = vec![self.heading()];
        let mut header = format!("{:<20}", "Add'l LTL");
        for n in &names {
            header.push_str(&format!(" {n:>14}"));
        }
        out.push(header);
        for (label, ltl, paper) in TABLE2_ROWS {
            let cells = self.row(ltl);
            if cells.0.is_empty() {
                continue;
            }
            let mut line = format!("{label:<20}");
            let mut interval = format!("{:<20}", "  95% interval");
            let mut violations = format!("{:<20}", "  add'l LTL viol. %");
            let mut waited = format!("{:<20}", "  waited %");
            let mut paper_line = format!("{:<20}", "  paper (100 trials)");
            for n in &names {
                let c = cells.get(n);
                let (mean, std) = c.map_or((f64::NAN, f64::NAN), |c| (c.mean, c.std));
                line.push_str(&format!(" {:>14}", mean_std_text(mean, std)));
                interval.push_str(&format!(
                    " {:>14}",
                    c.map_or("-".to_string(), |c| format!(
                        "{:.1}-{:.1}",
                        c.interval95[0], c.interval95[1]
                    ))
                ));
                violations.push_str(&format!(
                    " {:>14}",
                    c.and_then(|c| c.additional_ltl_violation)
                        .map_or("-".to_string(), |v| format!("{v:.1}"))
                ));
                waited.push_str(&format!(
                    " {:>14}",
                    c.and_then(|c| c.waited)
                        .map_or("-".to_string(), |v| format!("{v:.1}"))
                ));
                let p = OptionKind::from_name(n).map_or((f64::NAN, f64::NAN), |k| paper[k.index()]);
                paper_line.push_str(&format!(" {:>14}", mean_std_text(p.0, p.1)));
            }
            out.extend([line, interval, violations, waited, paper_line]);
        }
        if !self.with.0.is_empty() && !self.without.0.is_empty() {
            let mut diff = format!("{:<20}", "With - without");
            let mut paper_diff = format!("{:<20}", "  paper");
            for n in &names {
                let d = self
                    .with
                    .get(n)
                    .zip(self.without.get(n))
                    .map(|(w, o)| w.minus(o));
                diff.push_str(&format!(
                    " {:>14}",
                    d.map_or("-".to_string(), |d| format!(
                        "{:+.1} [{:+.0},{:+.0}]",
                        d.mean, d.interval95[0], d.interval95[1]
                    ))
                ));
                let p = OptionKind::from_name(n).map_or(f64::NAN, |k| {
                    TABLE2_ROWS[1].2[k.index()].0 - TABLE2_ROWS[0].2[k.index()].0
                });
                paper_diff.push_str(&format!(" {:>14}", format!("{p:+.1}")));
            }
            out.extend([diff, paper_diff]);
        }
        out.push(wall_time_text(self.wall_seconds, trained, cached));
        out.join("\n")
    }
}

/// Table 2 at each point of a sweep's grid, as the sweep prints it: the settings
/// of the first point (every point shares them) and the number of points, then per
/// row (without, then with the additional LTL, those with cells) a line per point
/// (`label`, its mean (std) per option) and the paper's values, then the wall time
/// of the first point with `trained` stages run and `cached` already done.
pub fn table2_grid_text(points: &[(String, Table2)], trained: u64, cached: u64) -> String {
    let Some((_, first)) = points.first() else {
        return wall_time_text(0.0, trained, cached);
    };
    let mut names: Vec<&str> = Vec::new();
    for (_, t) in points {
        for n in t.option_names() {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    names.sort_by_key(|n| OptionKind::from_name(n).map_or(usize::MAX, |k| k.index()));
    let width = points
        .iter()
        .map(|(l, _)| l.len())
        .max()
        .unwrap_or(0)
        .max("grid point".len());
    let mut out = vec![format!(
        "{}, {} DdpgConfig grid points",
        first.heading(),
        points.len()
    )];
    let mut header = format!("{:<16} {:<width$}", "Add'l LTL", "grid point");
    for n in &names {
        header.push_str(&format!(" {n:>14}"));
    }
    out.push(header);
    for (label, ltl, paper) in TABLE2_ROWS {
        if points.iter().all(|(_, t)| t.row(ltl).0.is_empty()) {
            continue;
        }
        for (point, t) in points {
            let mut line = format!("{label:<16} {point:<width$}");
            for n in &names {
                let (mean, std) = t
                    .row(ltl)
                    .get(n)
                    .map_or((f64::NAN, f64::NAN), |c| (c.mean, c.std));
                line.push_str(&format!(" {:>14}", mean_std_text(mean, std)));
            }
            out.push(line);
        }
        let mut paper_line = format!("{:<16} {:<width$}", "  paper", "");
        for n in &names {
            let p = OptionKind::from_name(n).map_or((f64::NAN, f64::NAN), |k| paper[k.index()]);
            paper_line.push_str(&format!(" {:>14}", mean_std_text(p.0, p.1)));
        }
        out.push(paper_line);
    }
    out.push(wall_time_text(first.wall_seconds, trained, cached));
    out.join("\n")
}

#[cfg(test)]
mod tests {
    use super::super::EVALUATION_FILE;
    use super::*;
    use wisemove_rl::progress::{from_fn, Unit};

    #[test]
    fn a_difference_of_cells_has_welchs_interval() {
        // means 85 and 60; variances of the means 25 and 100; Welch's df 1.47 -> 1
        let d = Cell::of(vec![80.0, 90.0]).minus(&Cell::of(vec![50.0, 70.0]));
        assert!((d.mean - 25.0).abs() < 1e-12);
        let half = 12.706 * 125f64.sqrt();
        assert!((d.interval95[0] - (25.0 - half)).abs() < 1e-9, "{d:?}");
        assert!((d.interval95[1] - (25.0 + half)).abs() < 1e-9, "{d:?}");
        // ten trials each, equal spread: df 18, t 2.101
        let a: Vec<f64> = (0..10).map(|i| 50.0 + f64::from(i % 2) * 10.0).collect();
        let b: Vec<f64> = a.iter().map(|v| v - 20.0).collect();
        let d = Cell::of(a).minus(&Cell::of(b));
        let se = (2.0 * (250.0 / 9.0) / 10.0f64).sqrt();
        assert!(
            (d.interval95[1] - (20.0 + 2.101 * se)).abs() < 1e-9,
            "{d:?}"
        );
        // one trial: the difference alone
        let d = Cell::of(vec![40.0]).minus(&Cell::of(vec![30.0]));
        assert_eq!(d.interval95, [10.0, 10.0]);
    }

    #[test]
    fn a_cells_95_percent_interval_uses_students_t_over_the_trials() {
        // two trials 50 and 100: s = 35.36, t(0.975, 1) = 12.706, half 317.6 -> clipped
        let c = Cell::of(vec![50.0, 100.0]);
        assert_eq!(c.interval95, [0.0, 100.0]);
        // ten trials of 80 and 90 alternately: s = 5.27, t(0.975, 9) = 2.262
        let c = Cell::of(
            (0..10)
                .map(|i| if i % 2 == 0 { 80.0 } else { 90.0 })
                .collect(),
        );
        let half = 2.262 * (250.0f64 / 9.0).sqrt() / 10f64.sqrt();
        assert!(
            (c.interval95[0] - (85.0 - half)).abs() < 1e-9,
            "{:?}",
            c.interval95
        );
        assert!((c.interval95[1] - (85.0 + half)).abs() < 1e-9);
        assert_eq!(Cell::of(vec![70.0]).interval95, [70.0, 70.0]);
    }

    #[test]
    fn cells_are_a_json_object_in_order() {
        let cells = Cells(vec![
            ("Stop".into(), Cell::of(vec![50.0, 100.0])),
            ("KeepLane".into(), Cell::of(vec![10.0])),
        ]);
        let text = serde_json::to_string(&cells).unwrap();
        assert!(text.starts_with("{\"Stop\":{\"mean\":75.0,\"std\":25.0,\"trials\":2"));
        let back: Cells = serde_json::from_str(&text).unwrap();
        assert_eq!(back, cells);
    }

    #[test]
    fn table2_text_prints_the_rows_with_cells_and_reads_back_from_its_json() {
        let score = |success, v| TrialScore {
            success,
            additional_ltl_violation: v,
            waited: Some(v / 2.0),
        };
        let table = Table2 {
            table: 2,
            with: Cells(vec![(
                "Wait".into(),
                table2_scored_cell(&[score(40.0, 2.0), score(60.0, 4.0)]),
            )]),
            without: Cells::default(),
            steps: 300,
            episodes: 5,
            trials: 2,
            seed: 1,
            evaluation_seed: 10,
            profile: Profile::Shaped,
            own_setup: false,
            wall_seconds: 2.04,
        };
        let text = table.text(2, 1);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with("Table 2 (shaped profile):"), "{text}");
        assert!(!lines[0].contains("not the shipped"), "{text}");
        let own = Table2 {
            own_setup: true,
            ..table.clone()
        };
        assert!(
            own.text(2, 1).lines().next().unwrap().ends_with(
                "; the plan's own options specification or parameters (table2-plan.json), not the shipped ones"
            ),
            "a variant's heading says so"
        );
        // the shipped setup writes no such field
        assert!(!serde_json::to_string(&table).unwrap().contains("own_setup"));
        assert!(lines[0].contains("over 2 trials (the paper: 100) of 5 option episodes (seeds 10 to 14), 300 training steps each"));
        // no "without" cells: that row is not printed
        assert_eq!(lines.len(), 2 + 5 + 1, "{text}");
        assert_eq!(lines[2], format!("{:<20} {:>14}", "With", "50.0 (10.0)"));
        assert!(lines[4].ends_with(" 3.0"), "the violations' mean: {text}");
        assert!(
            lines[5].starts_with("  waited %") && lines[5].ends_with(" 1.5"),
            "the waited shares' mean: {text}"
        );
        assert!(
            lines[6].ends_with("78.3 (28.8)"),
            "the paper's Wait: {text}"
        );
        assert_eq!(lines[7], "wall time 2.0 s (2 stages run, 1 already done)");
        let back: Table2 = serde_json::from_str(&serde_json::to_string(&table).unwrap()).unwrap();
        assert_eq!(back, table);
        let grid = table2_grid_text(
            &[("lr=1".into(), table.clone()), ("lr=10".into(), table)],
            2,
            0,
        );
        let lines: Vec<&str> = grid.lines().collect();
        assert!(lines[0].ends_with(", 2 DdpgConfig grid points"), "{grid}");
        assert_eq!(
            lines[2],
            format!("{:<16} {:<10} {:>14}", "With", "lr=1", "50.0 (10.0)")
        );
        assert_eq!(
            lines[3],
            format!("{:<16} {:<10} {:>14}", "With", "lr=10", "50.0 (10.0)")
        );
        assert_eq!(lines.len(), 6, "{grid}");
    }

    #[test]
    fn each_table2_trial_writes_its_evaluation_before_the_next_trial_trains() {
        // one thread: the trials run one after the other, so when a trial starts
        // training every trial started before it has its evaluation on disk (a
        // kill then loses at most the trial under way)
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let plan = Table2Plan {
            options: vec!["Stop".into()],
            trials: 2,
            steps: 200,
            episodes: 3,
            seed: 0,
            selection: Selection {
                validations: 1,
                episodes: 2,
                in_hierarchy: false,
            },
            profile: Profile::Shaped,
            spec: None,
            params: None,
        };
        let started = std::sync::Mutex::new(Vec::<String>::new());
        let progress = from_fn(|e| {
            let Event::Advanced {
                work,
                unit: Unit::Steps,
                done: 0,
                ..
            } = e
            else {
                return;
            };
            let mut started = started.lock().unwrap();
            for earlier in started.iter() {
                let eval = dir.join(earlier).join(EVALUATION_FILE);
                assert!(
                    eval.is_file(),
                    "{work} trains before {} is written",
                    eval.display()
                );
            }
            started.push(work.to_string());
        });
        run_table2(&dir, &plan, &Resources::default(), &progress).unwrap();
        assert_eq!(started.lock().unwrap().len(), 4);
    }
}
