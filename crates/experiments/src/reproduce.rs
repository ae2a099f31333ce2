//! The paper's experiments as resumable protocols: Table 2 (low-level policies
//! trained with and without their additional LTL) and Table 3 (five learned
//! low-level policies, a learned high level, evaluated without and with MCTS).
//!
//! Every trained policy lives in its own `train low` / `train high` run directory
//! ([`crate::runs`]) under the output directory `DIR`:
//!
//! - Table 2: `DIR/table2/{with,without}/<Option>/trial-<t>/` (the run, then
//!   `evaluation.json`, its [`OptionReport`], and `episodes.jsonl`, its episodes'
//!   records); `DIR/table2.json`, `DIR/table2.png`.
//! - Table 3: `DIR/table3/low/<Option>/`, `DIR/table3/options.json` (the five learned
//!   options under the programmed high level, what the DQN trains over),
//!   `DIR/table3/high/`, `DIR/hierarchy.json` (the learned hierarchy, paths relative
//!   to `DIR`), `DIR/table3/eval-{without,with}-mcts.json` ([`HierarchyReport`]s)
//!   with their episodes' records `eval-{without,with}-mcts-episodes.jsonl`,
//!   `DIR/table3/one-learned/<Option>.json` (the programmed hierarchy with only that
//!   option learned) with its report `<Option>-eval.json`, and `DIR/table3.json`.
//!
//! The "one learned option" evaluations are a diagnostic, not in the paper: each
//! learned option is put alone into the programmed hierarchy (programmed high level,
//! the four other options programmed, no MCTS) and run on the same episodes, so the
//! success lost there is that option's share of what the learned hierarchy loses.
//!
//! A stage whose final output exists is not redone; a training run killed midway
//! resumes from its checkpoint, which ends with the same weights as an uninterrupted
//! run, so a re-run after a kill gives the same numbers. A finished run's checkpoint
//! (weights, optimiser state, replay buffer: tens of MB) is deleted. The settings of
//! a directory are kept in `DIR/table2-plan.json` / `DIR/table3-plan.json`; a re-run
//! with other settings is refused before any work starts.
//!
//! Seeds: every training run's seed is derived from the plan's seed and the run's
//! place ([`stage_seed`]); evaluations run episodes `seed, seed + 1, ...` (the same
//! episodes for every trial, and for the default seed 0 the benchmark's seeds
//! 0..999). Independent stages run on `jobs` threads, one per training run; no
//! result depends on `jobs`.

pub mod ablation;

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};
use wisemove_options::config::{HighLevelEntry, OptionEntry};
use wisemove_options::Profile;
use wisemove_options::{
    ConfigError, Hierarchy, HierarchyConfig, HierarchyError, OptionKind, OptionLibrary,
    OptionsSpec, PlannerConfig, Planning, PolicyRef,
};
use wisemove_worlds::render::{draw_text, text_width, Frame, Rgb};
use wisemove_worlds::WorldKind;

use crate::evaluate::{
    evaluate_hierarchy_records, evaluate_hierarchy_with, evaluate_option_records, BatchStats,
    EvalError, EvalPlan, HierarchyReport, OptionReport,
};
use crate::runs::POLICY_FILE;
use crate::runs::{
    self, option_ddpg_config, write_json, HighRun, LowRun, RunError, Selection, HIERARCHY_FILE,
    RUN_FILE,
};
use wisemove_rl::Progress;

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
/// The paper's Table 3 without MCTS: (mean, std) % of success, LTL violation and
/// collision (the paper reports no timeouts).
pub const PAPER_TABLE3_WITHOUT_MCTS: [(f64, f64); 3] = [(92.0, 2.0), (5.40, 1.9), (2.60, 1.6)];
/// The paper's Table 3 with MCTS.
pub const PAPER_TABLE3_WITH_MCTS: [(f64, f64); 3] = [(98.5, 1.5), (0.9, 0.9), (0.6, 0.8)];

/// Name of the per-trial option evaluation report in a Table 2 run directory.
pub const EVALUATION_FILE: &str = "evaluation.json";

/// A Table 2 trial's per-episode records (JSON Lines of
/// [`crate::evaluate::OptionEpisodeRecord`]), beside its [`EVALUATION_FILE`].
pub const EPISODES_FILE: &str = "episodes.jsonl";

/// Writes an evaluation's per-episode records as JSON Lines to `path`, atomically.
fn write_records<T: Serialize>(path: &Path, records: &[T]) -> Result<(), RunError> {
    let io = |source: std::io::Error| RunError::Write {
        path: path.to_path_buf(),
        source: wisemove_rl::checkpoint::CheckpointError::Io {
            path: path.to_path_buf(),
            source,
        },
    };
    let mut bytes = Vec::new();
    crate::evaluate::write_jsonl(&mut bytes, records).map_err(io)?;
    wisemove_rl::checkpoint::atomic_write(path, &bytes).map_err(|source| RunError::Write {
        path: path.to_path_buf(),
        source,
    })
}
/// Training steps between progress reports.
const PROGRESS_EVERY: usize = 250;

/// Where a stage is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Reported once at the start of a protocol: `total` is the number of stages.
    Planned,
    /// Training (`done` of `total` environment steps).
    Train,
    /// Evaluating (`done` of `total` episodes).
    Evaluate,
    /// The whole stage's output was already in the directory (`done == total`).
    Cached,
}

/// A progress report of one stage. `done == total` ends the phase.
#[derive(Clone, Copy, Debug)]
pub struct StageProgress<'a> {
    /// The stage, e.g. `table2/with/Stop/trial-3`, `table3/high`.
    pub stage: &'a str,
    /// What it is doing.
    pub phase: Phase,
    /// Steps or episodes done.
    pub done: u64,
    /// Steps or episodes in all.
    pub total: u64,
}

/// The progress callback: called from any worker thread.
pub type ProgressFn<'a> = &'a (dyn Fn(&StageProgress<'_>) + Sync);

/// Why a protocol could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// The plan is unusable (which flag, why).
    #[error("{0}")]
    Plan(String),
    /// The output directory cannot be used.
    #[error("--out {dir}: {why}")]
    OutDir {
        /// The directory.
        dir: PathBuf,
        /// Why.
        why: String,
    },
    /// The directory was made with other settings.
    #[error("--out {dir}: made with --{flag} {found}, not {wanted} ({plan}); use the same settings or another --out")]
    PlanMismatch {
        /// The directory.
        dir: PathBuf,
        /// The plan file.
        plan: PathBuf,
        /// The flag that differs.
        flag: String,
        /// Its value in the directory.
        found: String,
        /// Its value now.
        wanted: String,
    },
    /// A file cannot be read or parsed.
    #[error("reading {path}: {why}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// A file or directory cannot be removed.
    #[error("removing {path}: {source}")]
    Remove {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A run failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// An evaluation failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// A hierarchy file cannot be loaded.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A hierarchy cannot be built.
    #[error(transparent)]
    Hierarchy(#[from] HierarchyError),
    /// The chart cannot be encoded.
    #[error("encoding {path}: {why}")]
    Chart {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
}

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
    /// protocol; its selection keeps the last policy); a plan file written before
    /// the field existed was `shaped`, and reads so.
    #[serde(default)]
    pub profile: Profile,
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
        }
    }
}

/// The settings of a Table 3 run (`DIR/table3-plan.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table3Plan {
    /// Training steps of each low-level policy. Default 1,000,000.
    pub steps_low: usize,
    /// Training steps (option executions) of the high-level policy. Default 200,000.
    pub steps_high: usize,
    /// Whole episodes per evaluation. Default 1000.
    pub episodes: u64,
    /// MCTS simulations per decision in the planned evaluation. Default 100.
    pub mcts_iterations: u32,
    /// Seed of the protocol (evaluation episodes `seed, seed + 1, ...`).
    pub seed: u64,
    /// Which policy of each low-level run is kept ([`Selection`]). Default: the
    /// best of 10 validations of 200 whole episodes of the programmed hierarchy with
    /// only that option learned (`in_hierarchy`), where Table 3 uses the policies.
    #[serde(default = "table3_selection")]
    pub selection: Selection,
    /// The world trained and evaluated on, with its default scenario and shipped
    /// options specification. Default `simple_intersection` (not written then, so
    /// earlier run folders resume).
    #[serde(default, skip_serializing_if = "is_simple_intersection")]
    pub world: WorldKind,
}

fn is_simple_intersection(world: &WorldKind) -> bool {
    *world == WorldKind::SimpleIntersection
}

/// The scenario and options specification a run file or hierarchy names for
/// `world`: none (the defaults) for `simple_intersection`; the world's default
/// scenario and its shipped specification for the others.
fn world_files(world: WorldKind) -> (Option<serde_json::Value>, Option<OptionsSpec>) {
    if world == WorldKind::SimpleIntersection {
        return (None, None);
    }
    (
        Some(serde_json::json!({ "world": world.as_str() })),
        Some(OptionsSpec::standard_for(world).clone()),
    )
}

impl Default for Table3Plan {
    fn default() -> Self {
        Table3Plan {
            steps_low: 1_000_000,
            steps_high: 200_000,
            episodes: 1000,
            mcts_iterations: 100,
            seed: 0,
            selection: table3_selection(),
            world: WorldKind::SimpleIntersection,
        }
    }
}

/// Table 3's low-level selection: validated in the hierarchy.
fn table3_selection() -> Selection {
    Selection {
        in_hierarchy: true,
        ..Selection::default()
    }
}

/// The resources a reproduction runs with: threads and checkpoint intervals
/// (nothing here changes a result).
#[derive(Clone, Debug)]
pub struct Resources {
    /// Worker threads. Default 1.
    pub jobs: usize,
    /// Checkpoint interval of low-level runs [environment steps]. Default 10,000.
    pub checkpoint_every_low: usize,
    /// Checkpoint interval of the high-level run [option executions]. Default 5,000.
    pub checkpoint_every_high: usize,
}

impl Default for Resources {
    fn default() -> Self {
        Resources {
            jobs: 1,
            checkpoint_every_low: 10_000,
            checkpoint_every_high: 5_000,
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
    fn of(values: Vec<f64>) -> Cell {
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

/// Serialises `(name, value)` pairs as a JSON object in their order.
fn ordered_map<T: Serialize, S: Serializer>(
    pairs: &[(String, T)],
    s: S,
) -> Result<S::Ok, S::Error> {
    let mut m = s.serialize_map(Some(pairs.len()))?;
    for (k, v) in pairs {
        m.serialize_entry(k, v)?;
    }
    m.end()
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
    /// The training profile (`verdict` or `shaped`).
    pub profile: Profile,
    /// Wall time of this invocation \[s\] (short when the stages were already done).
    pub wall_seconds: f64,
}

/// The result of Table 3 (`DIR/table3.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table3 {
    /// Always 3.
    pub table: u8,
    /// The learned high level choosing, mean (std) % over batches of 100.
    pub without_mcts: BatchStats,
    /// MCTS choosing.
    pub with_mcts: BatchStats,
    /// Per option: the programmed hierarchy with only that option's policy learned
    /// (no MCTS), mean (std) % over batches of 100; a JSON object by option name.
    #[serde(serialize_with = "ordered_map")]
    pub one_learned: Vec<(String, BatchStats)>,
    /// Training steps of each low-level policy.
    pub steps_low: usize,
    /// Training steps of the high level.
    pub steps_high: usize,
    /// Episodes per evaluation.
    pub episodes: u64,
    /// MCTS simulations per decision.
    pub mcts_iterations: u32,
    /// Seed of the protocol.
    pub seed: u64,
    /// Wall time of this invocation \[s\].
    pub wall_seconds: f64,
    /// The world (not written for `simple_intersection`).
    #[serde(default, skip_serializing_if = "is_simple_intersection")]
    pub world: WorldKind,
    /// The full reports (outcomes, batches, interactions), not in `table3.json`.
    #[serde(skip)]
    pub reports: [HierarchyReport; 2],
}

impl Table3 {
    /// The table as `wisemove reproduce table3` prints it: the protocol line, both
    /// rows beside the paper's (as the paper prints them), the one-learned-option
    /// rows, and the wall time (`trained` stages run, `cached` already done).
    pub fn text(&self, trained: u64, cached: u64) -> String {
        let batches = self.reports[0].batches.len();
        let world = match self.world {
            WorldKind::SimpleIntersection => String::new(),
            other => format!(" on the {other} world (the paper's rows are its all-way stop's)"),
        };
        let mut out = vec![format!(
            "Table 3{world}: % of {} episodes (seeds {} to {}), mean (std) over {batches} batch{} of at most 100; low-level policies {} steps, high level {} steps, MCTS {} iterations",
            self.episodes,
            self.seed,
            self.seed.wrapping_add(self.episodes.saturating_sub(1)),
            if batches == 1 { "" } else { "es" },
            self.steps_low,
            self.steps_high,
            self.mcts_iterations
        )];
        out.push(format!(
            "{:<16} {:>14} {:>14} {:>14} {:>14}",
            "", "Success", "LTL violation", "Collision", "Timeout"
        ));
        let ms = |m: crate::evaluate::MeanStd| mean_std_text(m.mean, m.std);
        let row = |label: &str, s: &BatchStats| {
            format!(
                "{label:<16} {:>14} {:>14} {:>14} {:>14}",
                ms(s.success),
                ms(s.violation),
                ms(s.collision),
                ms(s.timeout)
            )
        };
        // the paper's numbers as it prints them
        let shown = |p: [(f64, f64); 3], decimals: [usize; 3]| -> Vec<String> {
            p.iter()
                .zip(decimals)
                .map(|((m, s), d)| format!("{m:.d$} ({s:.1})"))
                .collect()
        };
        for (label, s, paper) in [
            (
                "Without MCTS",
                &self.without_mcts,
                shown(PAPER_TABLE3_WITHOUT_MCTS, [1, 2, 2]),
            ),
            (
                "With MCTS",
                &self.with_mcts,
                shown(PAPER_TABLE3_WITH_MCTS, [1, 1, 1]),
            ),
        ] {
            out.push(row(label, s));
            out.push(format!(
                "{:<16} {:>14} {:>14} {:>14} {:>14}",
                "  paper", paper[0], paper[1], paper[2], "-"
            ));
        }
        out.push(
            "One learned option at a time (the programmed hierarchy with only that option learned, no MCTS):"
                .to_string(),
        );
        for (name, s) in &self.one_learned {
            out.push(row(&format!("  {name:<14}"), s));
        }
        out.push(format!(
            "wall time {:.1} s ({trained} stages run, {cached} already done)",
            self.wall_seconds
        ));
        out.join("\n")
    }
}

/// A seed derived from `seed` and a run's place (`parts`): splitmix64 folded
/// over them, so neighbouring places get unrelated seeds.
pub fn stage_seed(seed: u64, parts: &[u64]) -> u64 {
    fn mix(z: u64) -> u64 {
        let z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    parts.iter().fold(mix(seed), |h, p| mix(h ^ mix(*p)))
}

/// Relays a training run's steps to the callback.
struct Relay<'a> {
    stage: &'a str,
    progress: ProgressFn<'a>,
}

impl Progress for Relay<'_> {
    fn on_step(&mut self, step: usize, total: usize) {
        if step % PROGRESS_EVERY == 0 || step == total {
            (self.progress)(&StageProgress {
                stage: self.stage,
                phase: Phase::Train,
                done: step as u64,
                total: total as u64,
            });
        }
    }
}

fn report(progress: ProgressFn<'_>, stage: &str, phase: Phase, done: u64, total: u64) {
    progress(&StageProgress {
        stage,
        phase,
        done,
        total,
    });
}

fn plan_error(flag: &str, why: &str) -> ReproduceError {
    ReproduceError::Plan(format!("--{flag} {why}"))
}

/// Checks `dir` can hold the run of `plan` (named `name`): creates it, refuses a
/// non-directory, a non-empty directory of something else, or one made with
/// other settings; then records the plan.
fn prepare_dir<P: Serialize>(dir: &Path, name: &str, plan: &P) -> Result<(), ReproduceError> {
    let out = |why: String| ReproduceError::OutDir {
        dir: dir.to_path_buf(),
        why,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(out("exists and is not a directory".into()));
    }
    std::fs::create_dir_all(dir).map_err(|e| out(format!("cannot create it: {e}")))?;
    let plan_path = dir.join(format!("{name}-plan.json"));
    let wanted = serde_json::to_value(plan).map_err(|e| out(e.to_string()))?;
    if plan_path.is_file() {
        let text = std::fs::read_to_string(&plan_path).map_err(|e| ReproduceError::Read {
            path: plan_path.clone(),
            why: e.to_string(),
        })?;
        let found: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| ReproduceError::Read {
                path: plan_path.clone(),
                why: e.to_string(),
            })?;
        if let Some(fields) = wanted.as_object() {
            for (key, w) in fields {
                let f = found.get(key).cloned().unwrap_or(serde_json::Value::Null);
                if &f != w {
                    let show = |v: &serde_json::Value| match v {
                        serde_json::Value::Array(a) => a
                            .iter()
                            .map(|x| x.as_str().map_or(x.to_string(), str::to_string))
                            .collect::<Vec<_>>()
                            .join(","),
                        other => other.to_string(),
                    };
                    return Err(ReproduceError::PlanMismatch {
                        dir: dir.to_path_buf(),
                        plan: plan_path,
                        flag: key.replace('_', "-"),
                        found: show(&f),
                        wanted: show(w),
                    });
                }
            }
        }
        return Ok(());
    }
    let entries = std::fs::read_dir(dir)
        .map_err(|e| out(format!("cannot list it: {e}")))?
        .count();
    if entries > 0 {
        return Err(out(format!(
            "is not empty and holds no {name} run (no {}); give an empty or new directory",
            plan_path.display()
        )));
    }
    write_json(&plan_path, &wanted).map_err(|e| out(format!("cannot write in it: {e}")))?;
    Ok(())
}

fn pool(jobs: usize) -> Result<rayon::ThreadPool, ReproduceError> {
    if jobs == 0 {
        return Err(plan_error("jobs", "must be at least 1"));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| ReproduceError::Plan(format!("thread pool: {e}")))
}

fn remove_checkpoint(dir: &Path) -> Result<(), ReproduceError> {
    let ckpt = dir.join("checkpoint");
    if ckpt.exists() {
        std::fs::remove_dir_all(&ckpt).map_err(|source| ReproduceError::Remove {
            path: ckpt.clone(),
            source,
        })?;
    }
    let history = wisemove_rl::checkpoint::history_path(&ckpt);
    if history.exists() {
        std::fs::remove_file(&history).map_err(|source| ReproduceError::Remove {
            path: history,
            source,
        })?;
    }
    Ok(())
}

/// Whether the run in `dir` may resume: it has its settings and a checkpoint.
fn resumable(dir: &Path) -> bool {
    dir.join(RUN_FILE).is_file() && wisemove_rl::checkpoint::exists(&dir.join("checkpoint"))
}

/// Trains the `train low` run `run` in `dir` unless its outputs exist; whether
/// they did.
fn low_stage(
    dir: &Path,
    stage: &str,
    run: &LowRun,
    exec: &Resources,
    progress: ProgressFn<'_>,
) -> Result<bool, ReproduceError> {
    if dir.join(HIERARCHY_FILE).is_file() && dir.join(POLICY_FILE).is_file() {
        return Ok(true);
    }
    let resume = resumable(dir);
    if !resume {
        write_json(&dir.join(RUN_FILE), run)?;
    }
    let mut relay = Relay { stage, progress };
    report(progress, stage, Phase::Train, 0, run.steps as u64);
    runs::train_low(dir, run, resume, exec.checkpoint_every_low, &mut relay)?;
    remove_checkpoint(dir)?;
    Ok(false)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ReproduceError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReproduceError::Read {
        path: path.to_path_buf(),
        why: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| ReproduceError::Read {
        path: path.to_path_buf(),
        why: e.to_string(),
    })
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
    let mut trials = Vec::new();
    for additional_ltl in [false, true] {
        let row = if additional_ltl { "with" } else { "without" };
        for kind in &kinds {
            for t in 0..plan.trials {
                let stage = format!("table2/{row}/{kind}/trial-{t}");
                trials.push(Trial {
                    dir: dir.join(&stage),
                    stage,
                    kind: *kind,
                    additional_ltl,
                    run: LowRun {
                        option: kind.name().into(),
                        steps: plan.steps,
                        additional_ltl,
                        seed: table2_trial_seed(plan.seed, *kind, additional_ltl, t),
                        scenario: None,
                        params: None,
                        spec: None,
                        profile: plan.profile,
                        config: option_ddpg_config(*kind),
                        selection: plan.selection.clone(),
                    },
                });
            }
        }
    }
    Ok(trials)
}

/// Trains (unless done) and evaluates (unless done) one trial: its success, %.
fn table2_trial(
    trial: &Trial,
    plan: &Table2Plan,
    exec: &Resources,
    progress: ProgressFn<'_>,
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
    progress: ProgressFn<'_>,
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
    report(progress, "table2", Phase::Planned, 0, trials.len() as u64);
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
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    write_json(&dir.join("table2.json"), &table)?;
    write_chart(&dir.join("table2.png"), &table2_chart(&table))?;
    Ok(table)
}

/// Writes `frame` as a PNG to `path`, atomically.
fn write_chart(path: &Path, frame: &Frame) -> Result<(), ReproduceError> {
    let bytes = crate::plot::png_bytes(frame).map_err(|e| ReproduceError::Chart {
        path: path.to_path_buf(),
        why: e.to_string(),
    })?;
    wisemove_rl::checkpoint::atomic_write(path, &bytes).map_err(|source| {
        ReproduceError::Run(RunError::Write {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// A hierarchy of the five options with learned policies at
/// `<prefix>/<Option>/policy.safetensors` and the given high level.
fn learned_options(prefix: &str, high_level: PolicyRef, world: WorldKind) -> HierarchyConfig {
    let mut config = programmed_in(world);
    for kind in OptionKind::ALL {
        *config.options.slot_mut(kind) = Some(OptionEntry {
            policy: PolicyRef::Learned(format!("{prefix}/{kind}/{POLICY_FILE}").into()),
        });
    }
    config.high_level = HighLevelEntry { policy: high_level };
    config
}

/// The programmed hierarchy on `world` ([`world_files`]).
fn programmed_in(world: WorldKind) -> HierarchyConfig {
    let mut config = HierarchyConfig::programmed();
    let (scenario, spec) = world_files(world);
    config.scenario = scenario;
    config.spec = spec.map(|s| serde_json::to_value(s).expect("a spec serialises"));
    config
}

/// Runs Table 3 in `dir` (see the module docs): the five low-level policies (in
/// parallel on `exec.jobs` threads), the high level, the two evaluations (each on
/// `exec.jobs` threads), skipping what is done; writes `table3.json` and
/// `hierarchy.json`.
pub fn run_table3(
    dir: &Path,
    plan: &Table3Plan,
    exec: &Resources,
    progress: ProgressFn<'_>,
) -> Result<Table3, ReproduceError> {
    let start = Instant::now();
    if plan.steps_low == 0 {
        return Err(plan_error("steps-low", "must be at least 1"));
    }
    if plan.steps_high == 0 {
        return Err(plan_error("steps-high", "must be at least 1"));
    }
    if plan.episodes == 0 {
        return Err(plan_error("episodes", "must be at least 1"));
    }
    if plan.mcts_iterations == 0 {
        return Err(plan_error("mcts-iterations", "must be at least 1"));
    }
    let pool = pool(exec.jobs)?;
    prepare_dir(dir, "table3", plan)?;
    // low-level policies, a stage each, then the high level, then two evaluations,
    // then one evaluation per option of the programmed hierarchy with that option learned
    report(
        progress,
        "table3",
        Phase::Planned,
        0,
        8 + OptionKind::ALL.len() as u64,
    );
    let t3 = dir.join("table3");
    pool.install(|| {
        OptionKind::ALL
            .par_iter()
            .with_max_len(1)
            .map(|kind| {
                let stage = format!("table3/low/{kind}");
                let (scenario, spec) = world_files(plan.world);
                let run = LowRun {
                    option: kind.name().into(),
                    steps: plan.steps_low,
                    additional_ltl: true,
                    seed: stage_seed(plan.seed, &[3, kind.index() as u64]),
                    scenario,
                    params: None,
                    spec,
                    profile: wisemove_options::Profile::Shaped,
                    config: option_ddpg_config(*kind),
                    selection: plan.selection.clone(),
                };
                if low_stage(&dir.join(&stage), &stage, &run, exec, progress)? {
                    report(progress, &stage, Phase::Cached, 1, 1);
                }
                Ok(())
            })
            .collect::<Result<Vec<()>, ReproduceError>>()
    })?;

    let options_file = t3.join("options.json");
    write_json(
        &options_file,
        &learned_options("low", PolicyRef::Programmed, plan.world),
    )?;
    let high_dir = t3.join("high");
    let stage = "table3/high";
    if high_dir.join(HIERARCHY_FILE).is_file() && high_dir.join(POLICY_FILE).is_file() {
        report(progress, stage, Phase::Cached, 1, 1);
    } else {
        let run = HighRun {
            hierarchy: std::fs::canonicalize(&options_file).map_err(|e| ReproduceError::Read {
                path: options_file.clone(),
                why: e.to_string(),
            })?,
            steps: plan.steps_high,
            seed: stage_seed(plan.seed, &[3, 100]),
            config: crate::runs::high_dqn_config(),
        };
        let resume = resumable(&high_dir);
        if !resume {
            write_json(&high_dir.join(RUN_FILE), &run)?;
        }
        let config = HierarchyConfig::load(&options_file)?;
        let scenario = config.scenario().map_err(|why| ReproduceError::Read {
            path: options_file.clone(),
            why,
        })?;
        let hierarchy = Hierarchy::build(&config)?;
        let mut relay = Relay { stage, progress };
        report(progress, stage, Phase::Train, 0, run.steps as u64);
        runs::train_high(
            &high_dir,
            &run,
            config,
            hierarchy,
            scenario,
            resume,
            exec.checkpoint_every_high,
            &mut relay,
        )?;
        remove_checkpoint(&high_dir)?;
    }

    let hierarchy_file = dir.join(HIERARCHY_FILE);
    write_json(
        &hierarchy_file,
        &learned_options(
            "table3/low",
            PolicyRef::Learned(format!("table3/high/{POLICY_FILE}").into()),
            plan.world,
        ),
    )?;
    let config = HierarchyConfig::load(&hierarchy_file)?;
    let scenario = config.scenario().map_err(|why| ReproduceError::Read {
        path: hierarchy_file.clone(),
        why,
    })?;
    let hierarchy = Hierarchy::build(&config)?;
    let eval_plan = EvalPlan::new(plan.episodes, plan.seed, exec.jobs);
    let mut planner = PlannerConfig::default_mcts();
    if let PlannerConfig::Mcts(m) = &mut planner {
        m.iterations = plan.mcts_iterations;
    }
    let mut reports = Vec::new();
    for (name, planner) in [
        ("without-mcts", PlannerConfig::None),
        ("with-mcts", planner),
    ] {
        let stage = format!("table3/eval-{name}");
        let path = t3.join(format!("eval-{name}.json"));
        if path.is_file() {
            report(progress, &stage, Phase::Cached, 1, 1);
            reports.push(read_json::<HierarchyReport>(&path)?);
            continue;
        }
        let total = plan.episodes;
        let tick = |done: u64| {
            if done % 10 == 0 || done == total {
                report(progress, &stage, Phase::Evaluate, done, total);
            }
        };
        let e = evaluate_hierarchy_records(
            &hierarchy,
            &scenario,
            &eval_plan,
            &planner.clone().into(),
            &tick,
        )?;
        // the records first: the report marks the stage done
        write_records(&t3.join(format!("eval-{name}-episodes.jsonl")), &e.episodes)?;
        write_json(&path, &e.report)?;
        reports.push(e.report);
    }
    let mut one_learned = Vec::new();
    for kind in OptionKind::ALL {
        let stage = format!("table3/one-learned/{kind}");
        let config_path = t3.join("one-learned").join(format!("{kind}.json"));
        let path = t3.join("one-learned").join(format!("{kind}-eval.json"));
        let mut config = programmed_in(plan.world);
        *config.options.slot_mut(kind) = Some(OptionEntry {
            policy: PolicyRef::Learned(format!("../low/{kind}/{POLICY_FILE}").into()),
        });
        write_json(&config_path, &config)?;
        let r = if path.is_file() {
            report(progress, &stage, Phase::Cached, 1, 1);
            read_json::<HierarchyReport>(&path)?
        } else {
            let config = HierarchyConfig::load(&config_path)?;
            let hierarchy = Hierarchy::build(&config)?;
            let total = plan.episodes;
            let tick = |done: u64| {
                if done % 10 == 0 || done == total {
                    report(progress, &stage, Phase::Evaluate, done, total);
                }
            };
            let r = evaluate_hierarchy_with(
                &hierarchy,
                &scenario,
                &eval_plan,
                &Planning::default(),
                &tick,
            )?;
            write_json(&path, &r)?;
            r
        };
        one_learned.push((kind.name().to_owned(), r.batch_stats));
    }
    let [without, with]: [HierarchyReport; 2] = reports
        .try_into()
        .map_err(|_| ReproduceError::Plan("two evaluations expected".into()))?;
    let table = Table3 {
        table: 3,
        without_mcts: without.batch_stats.clone(),
        with_mcts: with.batch_stats.clone(),
        one_learned,
        steps_low: plan.steps_low,
        steps_high: plan.steps_high,
        episodes: plan.episodes,
        mcts_iterations: plan.mcts_iterations,
        seed: plan.seed,
        wall_seconds: start.elapsed().as_secs_f64(),
        world: plan.world,
        reports: [without, with],
    };
    write_json(&dir.join("table3.json"), &table)?;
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
    progress: ProgressFn<'_>,
) -> Result<TrialScore, ReproduceError> {
    let exec = Resources {
        checkpoint_every_low: checkpoint_every,
        ..Resources::default()
    };
    let r = train_and_evaluate(dir, stage, run, episodes, eval_seed, None, &exec, progress)?;
    Ok(TrialScore {
        success: r.success,
        additional_ltl_violation: r.additional_ltl_violation,
    })
}

/// Trains `run` in `dir` unless done, then evaluates its policy on `episodes`
/// option episodes from `eval_seed` unless `dir` holds its `evaluation.json`,
/// writing the episodes' records first. Scored with the run's own spec, or with
/// `scoring` (the ablation scores every variant against the whole shipped spec).
#[allow(clippy::too_many_arguments)]
fn train_and_evaluate(
    dir: &Path,
    stage: &str,
    run: &LowRun,
    episodes: u64,
    eval_seed: u64,
    scoring: Option<&OptionsSpec>,
    exec: &Resources,
    progress: ProgressFn<'_>,
) -> Result<OptionReport, ReproduceError> {
    let eval_path = dir.join(EVALUATION_FILE);
    if eval_path.is_file() {
        report(progress, stage, Phase::Cached, 1, 1);
        return read_json(&eval_path);
    }
    let kind =
        OptionKind::from_name(&run.option).map_err(|e| plan_error("options", &format!(": {e}")))?;
    low_stage(dir, stage, run, exec, progress)?;
    let config = HierarchyConfig::load(&dir.join(HIERARCHY_FILE))?;
    let scenario = config.scenario().map_err(|why| ReproduceError::Read {
        path: dir.join(HIERARCHY_FILE),
        why,
    })?;
    let hierarchy = Hierarchy::build(&config)?;
    debug_assert_eq!(hierarchy.library.additional_ltl(), run.additional_ltl);
    let policy = hierarchy.low[kind.index()]
        .as_deref()
        .ok_or_else(|| ReproduceError::Read {
            path: dir.join(HIERARCHY_FILE),
            why: format!("option {kind} is not in it"),
        })?;
    let library = match scoring {
        None => hierarchy.library.clone(),
        Some(spec) => OptionLibrary::with_spec(spec.clone(), config.params.clone(), true)
            .map_err(|e| ReproduceError::Plan(format!("spec: {e}")))?,
    };
    let tick = |done: u64| {
        if done % 10 == 0 || done == episodes {
            report(progress, stage, Phase::Evaluate, done, episodes);
        }
    };
    let e = evaluate_option_records(
        kind,
        policy,
        &scenario,
        &library,
        &EvalPlan::new(episodes, eval_seed, 1),
        &tick,
    )?;
    // the records first: the report marks the stage done
    write_records(&dir.join(EPISODES_FILE), &e.episodes)?;
    write_json(&eval_path, &e.report)?;
    Ok(e.report)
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
    cell
}

/// A mean (std) pair as the tables print it: `78.1 (29.4)`.
pub fn mean_std_text(mean: f64, std: f64) -> String {
    format!("{mean:.1} ({std:.1})")
}

/// The line that ends a printed table: the wall time, the stages run and those
/// already done.
pub fn wall_time_text(wall_seconds: f64, trained: u64, cached: u64) -> String {
    format!("wall time {wall_seconds:.1} s ({trained} stages run, {cached} already done)")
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
             counted apart, never as a failure)",
            self.profile,
            self.trials,
            self.episodes,
            self.evaluation_seed,
            self.evaluation_seed
                .wrapping_add(self.episodes.saturating_sub(1)),
            self.steps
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
                let p = OptionKind::from_name(n).map_or((f64::NAN, f64::NAN), |k| paper[k.index()]);
                paper_line.push_str(&format!(" {:>14}", mean_std_text(p.0, p.1)));
            }
            out.extend([line, interval, violations, paper_line]);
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

const WHITE: Rgb = [255, 255, 255];
const AXIS: Rgb = [40, 40, 40];
const GRID: Rgb = [225, 225, 225];
/// Bar colour of the policies trained without the additional LTL.
pub const WITHOUT_COLOUR: Rgb = [230, 140, 60];
/// Bar colour of the policies trained with the additional LTL.
pub const WITH_COLOUR: Rgb = [40, 90, 200];
/// Colour of the paper's values (a short line over each bar).
pub const PAPER_COLOUR: Rgb = [200, 30, 30];
const SCALE: u32 = 2;

/// Table 2 as a grouped bar chart: per option, the mean success without (orange)
/// and with (blue) the additional LTL, ± one standard deviation as error bars
/// (clipped to 0–100 %), the paper's means as red lines across the bars.
pub fn table2_chart(table: &Table2) -> Frame {
    let names: Vec<&str> = OptionKind::ALL
        .iter()
        .map(|k| k.name())
        .filter(|n| table.with.get(n).is_some() || table.without.get(n).is_some())
        .collect();
    let (w, h) = (140 + 150 * names.len().max(1) as u32, 420u32);
    let mut f = Frame::new(w, h, WHITE);
    let glyph_h = 7.0 * SCALE as f64;
    let (x0, x1, y0, y1) = (70.0, w as f64 - 20.0, 70.0, h as f64 - 50.0);
    let py = |v: f64| y1 - v.clamp(0.0, 100.0) / 100.0 * (y1 - y0);
    for k in 0..=4 {
        let v = 25.0 * k as f64;
        f.draw_line((x0, py(v)), (x1, py(v)), 1.0, GRID);
        let text = format!("{}%", k * 25);
        let tw = text_width(&text, SCALE) as f64;
        draw_text(
            &mut f,
            (x0 - 6.0 - tw).max(0.0) as u32,
            (py(v) - glyph_h / 2.0) as u32,
            &text,
            SCALE,
            AXIS,
        );
    }
    f.draw_line((x0, y1), (x1, y1), 1.5, AXIS);
    f.draw_line((x0, y0), (x0, y1), 1.5, AXIS);
    let group = (x1 - x0) / names.len().max(1) as f64;
    let bar = group * 0.32;
    for (i, name) in names.iter().enumerate() {
        let centre = x0 + group * (i as f64 + 0.5);
        let kind_index = OptionKind::from_name(name).map_or(0, |k| k.index());
        for (j, (cells, colour, paper)) in [
            (&table.without, WITHOUT_COLOUR, PAPER_TABLE2_WITHOUT),
            (&table.with, WITH_COLOUR, PAPER_TABLE2_WITH),
        ]
        .into_iter()
        .enumerate()
        {
            let left = centre - bar - 2.0 + j as f64 * (bar + 4.0);
            let mid = left + bar / 2.0;
            if let Some(c) = cells.get(name) {
                f.fill_rect(left, py(c.mean), left + bar, y1, colour);
                let (lo, hi) = (py(c.mean - c.std), py(c.mean + c.std));
                f.draw_line((mid, lo), (mid, hi), 2.0, AXIS);
                f.draw_line((mid - 6.0, lo), (mid + 6.0, lo), 2.0, AXIS);
                f.draw_line((mid - 6.0, hi), (mid + 6.0, hi), 2.0, AXIS);
            }
            let p = py(paper[kind_index].0);
            f.draw_line((left - 3.0, p), (left + bar + 3.0, p), 3.0, PAPER_COLOUR);
        }
        let upper = name.to_uppercase();
        let tw = text_width(&upper, SCALE) as f64;
        draw_text(
            &mut f,
            (centre - tw / 2.0).max(0.0) as u32,
            (y1 + 10.0) as u32,
            &upper,
            SCALE,
            AXIS,
        );
    }
    let title = format!(
        "TABLE 2: % SUCCESS, MEAN (STD) OVER {} TRIALS, {} STEPS",
        table.trials, table.steps
    );
    draw_text(&mut f, x0 as u32, 12, &title, SCALE, AXIS);
    let mut x = x0;
    for (label, colour) in [
        ("WITHOUT ADD'L LTL", WITHOUT_COLOUR),
        ("WITH ADD'L LTL", WITH_COLOUR),
        ("PAPER", PAPER_COLOUR),
    ] {
        f.fill_rect(x, 40.0, x + 14.0, 40.0 + glyph_h, colour);
        draw_text(&mut f, (x + 20.0) as u32, 40, label, SCALE, AXIS);
        x += 40.0 + text_width(label, SCALE) as f64;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_seeds_differ_by_place_and_are_stable() {
        let a = stage_seed(0, &[2, 1, 1, 0]);
        assert_eq!(a, stage_seed(0, &[2, 1, 1, 0]));
        assert_ne!(a, stage_seed(0, &[2, 1, 1, 1]));
        assert_ne!(a, stage_seed(0, &[2, 1, 0, 0]));
        assert_ne!(a, stage_seed(1, &[2, 1, 1, 0]));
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
    fn cells_are_a_json_object_in_order_and_the_chart_draws_them() {
        let cells = Cells(vec![
            ("Stop".into(), Cell::of(vec![50.0, 100.0])),
            ("KeepLane".into(), Cell::of(vec![10.0])),
        ]);
        let text = serde_json::to_string(&cells).unwrap();
        assert!(text.starts_with("{\"Stop\":{\"mean\":75.0,\"std\":25.0,\"trials\":2"));
        let table = Table2 {
            table: 2,
            with: cells.clone(),
            without: cells,
            steps: 10,
            episodes: 5,
            trials: 2,
            seed: 0,
            evaluation_seed: 0,
            profile: Profile::Verdict,
            wall_seconds: 0.0,
        };
        let f = table2_chart(&table);
        let has = |c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
        assert!(has(WITH_COLOUR) && has(WITHOUT_COLOUR) && has(PAPER_COLOUR));
    }

    #[test]
    fn table2_text_prints_the_rows_with_cells_and_reads_back_from_its_json() {
        let score = |success, v| TrialScore {
            success,
            additional_ltl_violation: v,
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
            wall_seconds: 2.04,
        };
        let text = table.text(2, 1);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with("Table 2 (shaped profile):"), "{text}");
        assert!(lines[0].contains("over 2 trials (the paper: 100) of 5 option episodes (seeds 10 to 14), 300 training steps each"));
        // no "without" cells: that row is not printed
        assert_eq!(lines.len(), 2 + 4 + 1, "{text}");
        assert_eq!(lines[2], format!("{:<20} {:>14}", "With", "50.0 (10.0)"));
        assert!(lines[4].ends_with(" 3.0"), "the violations' mean: {text}");
        assert!(
            lines[5].ends_with("78.3 (28.8)"),
            "the paper's Wait: {text}"
        );
        assert_eq!(lines[6], "wall time 2.0 s (2 stages run, 1 already done)");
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
        };
        let started = std::sync::Mutex::new(Vec::<String>::new());
        let progress = |p: &StageProgress<'_>| {
            if p.phase != Phase::Train || p.done != 0 {
                return;
            }
            let mut started = started.lock().unwrap();
            for earlier in started.iter() {
                let eval = dir.join(earlier).join(EVALUATION_FILE);
                assert!(
                    eval.is_file(),
                    "{} trains before {} is written",
                    p.stage,
                    eval.display()
                );
            }
            started.push(p.stage.to_string());
        };
        run_table2(&dir, &plan, &Resources::default(), &progress).unwrap();
        assert_eq!(started.lock().unwrap().len(), 4);
    }

    #[test]
    fn a_directory_of_other_settings_or_contents_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let plan = Table2Plan::default();
        prepare_dir(&dir, "table2", &plan).unwrap();
        prepare_dir(&dir, "table2", &plan).unwrap();
        let other = Table2Plan {
            steps: 5,
            ..Table2Plan::default()
        };
        let err = prepare_dir(&dir, "table2", &other).unwrap_err().to_string();
        assert!(err.contains("--steps 100000, not 5"), "{err}");
        std::fs::write(tmp.path().join("file"), "x").unwrap();
        let err = prepare_dir(&tmp.path().join("file"), "table2", &plan)
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a directory"), "{err}");
        let err = prepare_dir(tmp.path(), "table2", &plan)
            .unwrap_err()
            .to_string();
        assert!(err.contains("not empty"), "{err}");
    }
}
