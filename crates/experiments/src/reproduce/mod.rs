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
//!   to `DIR`), `DIR/table3/eval-{without,with}-mcts.json` ([`crate::evaluate::HierarchyReport`]s)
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
//!
//! Progress: a protocol tells its observer ([`Progress`]) how many stages it
//! has ([`Event::Planned`]), which were done before ([`Event::Cached`]) and how
//! the others' training and evaluation advance ([`Event::Advanced`], named by the
//! stage, e.g. `table2/with/Stop/trial-3`, `table3/high`), from the worker
//! threads.
//!
//! Files: this module holds what the protocols share (the stages' progress relay,
//! the output directory and its plan, a low-level run trained then evaluated, the
//! errors); `table2` holds Table 2 and the pieces its sweep reuses, `table3`
//! Table 3, [`ablation`] the per-property ablation, [`constraints`] the additional
//! LTL against the same properties as costs under a Lagrangian limit. The charts are drawn in
//! [`crate::plot`].

pub mod ablation;
pub mod constraints;
mod table2;
mod table3;

pub use table2::{
    run_table2, run_table2_trial, table2_cell, table2_grid_text, table2_layout, table2_scored_cell,
    table2_trial_seed, Cell, Cells, Difference, Table2, Table2Plan, TrialPlace, TrialScore,
    PAPER_TABLE2_WITH, PAPER_TABLE2_WITHOUT,
};
pub use table3::{
    run_table3, Table3, Table3Plan, PAPER_TABLE3_WITHOUT_MCTS, PAPER_TABLE3_WITH_MCTS,
};

use std::path::{Path, PathBuf};

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use wisemove_options::{
    ConfigError, Hierarchy, HierarchyConfig, HierarchyError, OptionKind, OptionLibrary, OptionsSpec,
};
use wisemove_worlds::render::{Frame, RenderError};

use crate::evaluate::{evaluate_option_records, EvalError, EvalPlan, OptionReport};
use crate::runs::{self, write_json, LowRun, RunError, HIERARCHY_FILE, POLICY_FILE, RUN_FILE};
use wisemove_host::atomic::WriteError;
use wisemove_rl::{Event, Progress, Unit};

/// Name of the per-trial option evaluation report in a Table 2 run directory.
pub const EVALUATION_FILE: &str = "evaluation.json";

/// A Table 2 trial's per-episode records (JSON Lines of
/// [`crate::evaluate::OptionEpisodeRecord`]), beside its [`EVALUATION_FILE`].
pub const EPISODES_FILE: &str = "episodes.jsonl";

/// Writes an evaluation's per-episode records as JSON Lines to `path`, atomically.
fn write_records<T: Serialize>(path: &Path, records: &[T]) -> Result<(), RunError> {
    crate::evaluate::write_jsonl_file(path, records).map_err(|source| RunError::Write {
        path: path.to_path_buf(),
        source: WriteError::at(path)(source),
    })
}

/// Training steps between a stage's progress reports.
const PROGRESS_EVERY: u64 = 250;
/// Evaluation episodes between a stage's progress reports.
const EVAL_PROGRESS_EVERY: u64 = 10;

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

/// Relays one stage's training run or evaluation to the protocol's observer:
/// its [`Event::Advanced`] named by the stage, every [`PROGRESS_EVERY`] steps or
/// [`EVAL_PROGRESS_EVERY`] episodes and at the end; the run's other events
/// (episodes, checkpoints) are not relayed.
struct Relay<'a> {
    stage: &'a str,
    progress: &'a dyn Progress,
}

impl<'a> Relay<'a> {
    /// The relay of a training stage of `steps` steps, after telling the
    /// protocol's observer that the stage has started (0 of `steps` done).
    fn training(stage: &'a str, progress: &'a dyn Progress, steps: usize) -> Relay<'a> {
        progress.event(Event::Advanced {
            work: stage,
            unit: Unit::Steps,
            done: 0,
            total: steps as u64,
        });
        Relay { stage, progress }
    }
}

impl Progress for Relay<'_> {
    fn event(&self, event: Event<'_>) {
        if let Event::Advanced {
            unit, done, total, ..
        } = event
        {
            let every = match unit {
                Unit::Steps => PROGRESS_EVERY,
                Unit::Episodes => EVAL_PROGRESS_EVERY,
            };
            if done % every == 0 || done == total {
                self.progress.event(event.within(self.stage));
            }
        }
    }
}

fn plan_error(flag: &str, why: &str) -> ReproduceError {
    ReproduceError::Plan(format!("--{flag} {why}"))
}

/// Checks `dir` can hold the run of `plan` (named `name`): creates it, refuses a
/// non-directory, a non-empty directory of something else, or one made with
/// other settings (named by the flag that differs); then records the plan
/// ([`crate::runs::prepare_plan_dir`]).
fn prepare_dir<P: Serialize>(dir: &Path, name: &str, plan: &P) -> Result<(), ReproduceError> {
    let out = |why: String| ReproduceError::OutDir {
        dir: dir.to_path_buf(),
        why,
    };
    let wanted = serde_json::to_value(plan).map_err(|e| out(e.to_string()))?;
    let what = format!("{name} run");
    let plan_file = format!("{name}-plan.json");
    match crate::runs::prepare_plan_dir(dir, &what, &plan_file, &wanted, None) {
        Ok(_) => Ok(()),
        Err(crate::runs::PlanDirError::Mismatch {
            plan,
            field,
            recorded,
            ..
        }) => {
            // a flag sets a whole top-level field: show that field's values
            let key = field.split('.').next().unwrap_or_default();
            let show = |doc: &serde_json::Value| match wisemove_host::json::value_at(doc, key) {
                serde_json::Value::Array(a) => a
                    .iter()
                    .map(|x| x.as_str().map_or(x.to_string(), str::to_string))
                    .collect::<Vec<_>>()
                    .join(","),
                other => other.to_string(),
            };
            Err(ReproduceError::PlanMismatch {
                dir: dir.to_path_buf(),
                flag: key.replace('_', "-"),
                found: show(&recorded),
                wanted: show(&wanted),
                plan,
            })
        }
        Err(e) => Err(out(e.to_string())),
    }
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
    progress: &dyn Progress,
) -> Result<bool, ReproduceError> {
    if dir.join(HIERARCHY_FILE).is_file() && dir.join(POLICY_FILE).is_file() {
        return Ok(true);
    }
    let resume = resumable(dir);
    if !resume {
        write_json(&dir.join(RUN_FILE), run)?;
    }
    let relay = Relay::training(stage, progress, run.steps);
    runs::train_low(dir, run, resume, exec.checkpoint_every_low, &relay)?;
    remove_checkpoint(dir)?;
    Ok(false)
}

/// Reads the JSON file `path` ([`wisemove_host::json::read`]); an error is a
/// [`ReproduceError::Read`] of it.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ReproduceError> {
    use wisemove_host::json::ReadError;
    wisemove_host::json::read(path).map_err(|e| ReproduceError::Read {
        path: path.to_path_buf(),
        why: match e {
            ReadError::Io { source, .. } => source.to_string(),
            ReadError::Parse { source, .. } => source.to_string(),
        },
    })
}

/// Writes `frame` as a PNG to `path`, atomically
/// ([`wisemove_worlds::render::write_png`]): an encoding failure is a
/// [`ReproduceError::Chart`], a failed write a [`RunError::Write`].
fn write_chart(path: &Path, frame: &Frame) -> Result<(), ReproduceError> {
    wisemove_worlds::render::write_png(frame, path).map_err(|e| match e {
        RenderError::Io { path, error } => ReproduceError::Run(RunError::Write {
            source: WriteError {
                path: path.clone(),
                source: error,
            },
            path,
        }),
        RenderError::Png { path, error } => ReproduceError::Chart {
            path,
            why: error.to_string(),
        },
        other => ReproduceError::Chart {
            path: path.to_path_buf(),
            why: other.to_string(),
        },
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
    progress: &dyn Progress,
) -> Result<OptionReport, ReproduceError> {
    let eval_path = dir.join(EVALUATION_FILE);
    if eval_path.is_file() {
        progress.event(Event::Cached { work: stage });
        return read_json(&eval_path);
    }
    let kind =
        OptionKind::from_name(&run.option).map_err(|e| plan_error("options", &format!(": {e}")))?;
    low_stage(dir, stage, run, exec, progress)?;
    let config = HierarchyConfig::load(&dir.join(HIERARCHY_FILE))?;
    let scenario = config.scenario.clone();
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
    let e = evaluate_option_records(
        kind,
        policy,
        &scenario,
        &library,
        &EvalPlan::new(episodes, eval_seed, 1),
        &Relay { stage, progress },
    )?;
    // the records first: the report marks the stage done
    write_records(&dir.join(EPISODES_FILE), &e.episodes)?;
    write_json(&eval_path, &e.report)?;
    Ok(e.report)
}

/// The option of a one-option protocol's plan, with its budgets checked.
fn option_plan(
    option: &str,
    trials: usize,
    steps: usize,
    episodes: u64,
) -> Result<OptionKind, ReproduceError> {
    let kind =
        OptionKind::from_name(option).map_err(|e| plan_error("option", &format!(": {e}")))?;
    for (flag, v) in [
        ("trials", trials as u64),
        ("steps", steps as u64),
        ("episodes", episodes),
    ] {
        if v == 0 {
            return Err(plan_error(flag, "must be at least 1"));
        }
    }
    Ok(kind)
}

/// A run of `kind` under `profile` with that profile's selection
/// ([`runs::Selection::for_profile`]), the option's DDPG settings and the shipped
/// scenario, parameters and spec: the trial of the one-option protocols
/// ([`ablation`], [`constraints`]), which set what they vary.
fn protocol_low_run(
    kind: OptionKind,
    steps: usize,
    additional_ltl: bool,
    seed: u64,
    profile: wisemove_options::Profile,
) -> LowRun {
    LowRun {
        steps,
        additional_ltl,
        seed,
        ..LowRun::fresh(kind, profile)
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_relay_names_its_stage_and_thins_out_its_counts() {
        let seen = std::sync::Mutex::new(Vec::new());
        let log = wisemove_rl::progress::from_fn(|e| {
            if let Event::Advanced {
                work, unit, done, ..
            } = e
            {
                seen.lock()
                    .unwrap()
                    .push(format!("{work} {done} {}", unit.name()));
            }
        });
        let relay = Relay {
            stage: "table2/with/Stop/trial-0",
            progress: &log,
        };
        for (unit, total) in [(Unit::Steps, 600), (Unit::Episodes, 25)] {
            for done in 1..=total {
                relay.event(Event::Advanced {
                    work: "",
                    unit,
                    done,
                    total,
                });
            }
        }
        relay.event(Event::Checkpoint { step: 600 });
        let stage = "table2/with/Stop/trial-0";
        let want: Vec<String> = ["250 steps", "500 steps", "600 steps"]
            .into_iter()
            .chain(["10 episodes", "20 episodes", "25 episodes"])
            .map(|s| format!("{stage} {s}"))
            .collect();
        assert_eq!(seen.into_inner().unwrap(), want);
    }

    #[test]
    fn stage_seeds_differ_by_place_and_are_stable() {
        let a = stage_seed(0, &[2, 1, 1, 0]);
        assert_eq!(a, stage_seed(0, &[2, 1, 1, 0]));
        assert_ne!(a, stage_seed(0, &[2, 1, 1, 1]));
        assert_ne!(a, stage_seed(0, &[2, 1, 0, 0]));
        assert_ne!(a, stage_seed(1, &[2, 1, 1, 0]));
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
