//! Table 3 (see the module docs of [`super`]): five learned low-level policies
//! and a learned high level over them, evaluated without and with MCTS, and each
//! learned option alone in the programmed hierarchy.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wisemove_options::config::{HighLevelEntry, OptionEntry};
use wisemove_options::{
    Hierarchy, HierarchyConfig, MctsParams, OptionKind, PlannerConfig, Planning, PolicyRef,
};
use wisemove_rl::{Event, Progress};
use wisemove_worlds::{PredictionModel, Scenario, WorldKind};

use super::{
    low_stage, mean_std_text, ordered_map, plan_error, pool, prepare_dir, read_json,
    remove_checkpoint, resumable, stage_seed, write_records, Relay, ReproduceError, Resources,
};
use crate::evaluate::{
    evaluate_hierarchy_records, evaluate_hierarchy_with, BatchStats, EvalPlan, HierarchyReport,
};
use crate::runs::{
    self, write_json, HighRun, LowRun, Selection, HIERARCHY_FILE, POLICY_FILE, RUN_FILE,
};

/// The paper's Table 3 without MCTS: (mean, std) % of success, LTL violation and
/// collision (the paper reports no timeouts).
pub const PAPER_TABLE3_WITHOUT_MCTS: [(f64, f64); 3] = [(92.0, 2.0), (5.40, 1.9), (2.60, 1.6)];
/// The paper's Table 3 with MCTS.
pub const PAPER_TABLE3_WITH_MCTS: [(f64, f64); 3] = [(98.5, 1.5), (0.9, 0.9), (0.6, 0.8)];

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
    /// options specification ([`HierarchyConfig::programmed_on`]). Default
    /// `simple_intersection`: a plan file without this field is of that world, and
    /// a plan of that world is written without it.
    #[serde(default, skip_serializing_if = "is_paper_world")]
    pub world: WorldKind,
    /// The scenario trained and evaluated on, inline (a scenario file's JSON, of
    /// `world`); `None` (the default, not written): `world`'s default scenario.
    /// A stress scenario here retrains every option and the high level under it
    /// (its perception, say).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "wisemove_worlds::scenario::as_overrides::option"
    )]
    pub scenario: Option<Scenario>,
}

impl Table3Plan {
    /// The programmed hierarchy on the plan's world and scenario (the spec is the
    /// world's shipped one).
    fn programmed(&self) -> HierarchyConfig {
        HierarchyConfig {
            scenario: self.scenario_or_default(),
            ..HierarchyConfig::programmed()
        }
    }

    /// The scenario trained and evaluated on: the plan's own, or its world's
    /// defaults.
    fn scenario_or_default(&self) -> Scenario {
        self.scenario
            .clone()
            .unwrap_or_else(|| Scenario::for_world(self.world))
    }
}

/// Whether `world` is the default one, the paper's all-way stop (not written).
fn is_paper_world(world: &WorldKind) -> bool {
    *world == WorldKind::default()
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
            world: WorldKind::default(),
            scenario: None,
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
    #[serde(default, skip_serializing_if = "is_paper_world")]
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
        let world = if is_paper_world(&self.world) {
            String::new()
        } else {
            format!(
                " on the {} world (the paper's rows are its all-way stop's)",
                self.world
            )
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

/// A hierarchy of the five options with learned policies at
/// `<prefix>/<Option>/policy.safetensors` and the given high level.
fn learned_options(prefix: &str, high_level: PolicyRef, plan: &Table3Plan) -> HierarchyConfig {
    let mut config = plan.programmed();
    for kind in OptionKind::ALL {
        *config.options.slot_mut(kind) = Some(OptionEntry {
            policy: PolicyRef::Learned(format!("{prefix}/{kind}/{POLICY_FILE}").into()),
        });
    }
    config.high_level = HighLevelEntry { policy: high_level };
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
    progress: &dyn Progress,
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
    progress.event(Event::Planned {
        work: "table3",
        parts: 8 + OptionKind::ALL.len() as u64,
    });
    let t3 = dir.join("table3");
    pool.install(|| {
        OptionKind::ALL
            .par_iter()
            .with_max_len(1)
            .map(|kind| {
                let stage = format!("table3/low/{kind}");
                let run = LowRun {
                    steps: plan.steps_low,
                    seed: stage_seed(plan.seed, &[3, kind.index() as u64]),
                    // the plan's scenario (none: the default world's defaults); the
                    // spec is then the world's shipped one
                    scenario: Some(plan.scenario_or_default()).filter(|s| !s.is_default()),
                    selection: plan.selection.clone(),
                    ..LowRun::fresh(*kind, wisemove_options::Profile::Shaped)
                };
                if low_stage(&dir.join(&stage), &stage, &run, exec, progress)? {
                    progress.event(Event::Cached { work: &stage });
                }
                Ok(())
            })
            .collect::<Result<Vec<()>, ReproduceError>>()
    })?;

    let options_file = t3.join("options.json");
    write_json(
        &options_file,
        &learned_options("low", PolicyRef::Programmed, plan),
    )?;
    let high_dir = t3.join("high");
    let stage = "table3/high";
    if high_dir.join(HIERARCHY_FILE).is_file() && high_dir.join(POLICY_FILE).is_file() {
        progress.event(Event::Cached { work: stage });
    } else {
        let run = HighRun {
            hierarchy: std::fs::canonicalize(&options_file).map_err(|e| ReproduceError::Read {
                path: options_file.clone(),
                why: e.to_string(),
            })?,
            steps: plan.steps_high,
            seed: stage_seed(plan.seed, &[3, 100]),
            config: crate::runs::high_dqn_config(),
            terminate_on: None,
        };
        let resume = resumable(&high_dir);
        if !resume {
            write_json(&high_dir.join(RUN_FILE), &run)?;
        }
        let config = HierarchyConfig::load(&options_file)?;
        let hierarchy = Hierarchy::build(&config)?;
        let relay = Relay::training(stage, progress, run.steps);
        runs::train_high(
            &high_dir,
            &run,
            config,
            hierarchy,
            resume,
            exec.checkpoint_every_high,
            &relay,
        )?;
        remove_checkpoint(&high_dir)?;
    }

    // the reference paper's setting: MCTS simulates the true world (`oracle`),
    // written into the hierarchy so that evaluating the file gives Table 3's row
    let planner = PlannerConfig::Mcts(MctsParams {
        iterations: plan.mcts_iterations,
        model: PredictionModel::Oracle,
        ..MctsParams::default()
    });
    let hierarchy_file = dir.join(HIERARCHY_FILE);
    let mut written = learned_options(
        "table3/low",
        PolicyRef::Learned(format!("table3/high/{POLICY_FILE}").into()),
        plan,
    );
    written.planner = planner.clone();
    write_json(&hierarchy_file, &written)?;
    let config = HierarchyConfig::load(&hierarchy_file)?;
    let scenario = config.scenario.clone();
    let hierarchy = Hierarchy::build(&config)?;
    let eval_plan = EvalPlan::new(plan.episodes, plan.seed, exec.jobs);
    let mut reports = Vec::new();
    for (name, planner) in [
        ("without-mcts", PlannerConfig::None),
        ("with-mcts", planner),
    ] {
        let stage = format!("table3/eval-{name}");
        let path = t3.join(format!("eval-{name}.json"));
        if path.is_file() {
            progress.event(Event::Cached { work: &stage });
            reports.push(read_json::<HierarchyReport>(&path)?);
            continue;
        }
        let e = evaluate_hierarchy_records(
            &hierarchy,
            &scenario,
            &eval_plan,
            &planner.clone().into(),
            &Relay {
                stage: &stage,
                progress,
            },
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
        let mut config = plan.programmed();
        *config.options.slot_mut(kind) = Some(OptionEntry {
            policy: PolicyRef::Learned(format!("../low/{kind}/{POLICY_FILE}").into()),
        });
        write_json(&config_path, &config)?;
        let r = if path.is_file() {
            progress.event(Event::Cached { work: &stage });
            read_json::<HierarchyReport>(&path)?
        } else {
            let config = HierarchyConfig::load(&config_path)?;
            let hierarchy = Hierarchy::build(&config)?;
            let r = evaluate_hierarchy_with(
                &hierarchy,
                &scenario,
                &eval_plan,
                &Planning::default(),
                &Relay {
                    stage: &stage,
                    progress,
                },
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
        without_mcts: without.batch_stats,
        with_mcts: with.batch_stats,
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
