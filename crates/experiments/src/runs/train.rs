//! Training a run: `train low` with its validations and the policy it keeps
//! ([`train_low`]), `train high` ([`train_high`]).

use std::path::Path;

use serde::{Deserialize, Serialize};
use wisemove_options::config::{HighLevelEntry, OptionEntry};
use wisemove_options::{
    Hierarchy, HierarchyConfig, OptionEnv, OptionKind, OptionLibrary, OptionParams, PolicyRef,
};
use wisemove_rl::greedy::evaluate_ddpg;
use wisemove_rl::metrics::Metrics;
use wisemove_rl::{train_ddpg, train_dqn, Event, NoProgress, Progress, TrainSettings, Unit};
use wisemove_worlds::Scenario;

use super::folder::read_json;
use super::{write_json, HighRun, LowRun, RunError, RunSummary, HIERARCHY_FILE, POLICY_FILE};
use crate::driving::{HighLevelEnv, OptionContinuousEnv};
use crate::evaluate::{evaluate_hierarchy, EvalPlan};
use crate::export::{export_ddpg_policy, export_dqn_policy};

/// The seed from which validation episodes draw their seeds.
pub const VALIDATION_SEED: u64 = 0x7A11_DA7E_5EED_0001;

/// The file in a `train low` run directory recording its validations.
pub const SELECTION_FILE: &str = "selection.json";

/// One validation of a `train low` run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    /// Environment steps trained when validated.
    pub step: usize,
    /// Success rate of the greedy policy on the validation episodes, 0–1.
    pub success: f32,
}

/// `selection.json`: every validation so far and the one whose policy is kept.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionRecord {
    /// The validations, in order.
    pub validations: Vec<Validation>,
    /// The kept policy's validation (`None` before the first).
    pub kept: Option<Validation>,
}

/// The steps at which a run of `steps` steps is validated: `validations` evenly
/// spaced points, the last one `steps`; just `[steps]` without validation.
pub fn validation_points(steps: usize, validations: usize) -> Vec<usize> {
    if validations == 0 {
        return vec![steps];
    }
    let mut points: Vec<usize> = (1..=validations).map(|k| k * steps / validations).collect();
    points.dedup();
    points.retain(|&p| p > 0);
    if points.is_empty() {
        points.push(steps);
    }
    points
}

/// Progress over a run trained in stages: every stage's steps are reported of
/// the run's total; every other event passes as it is.
struct Staged<'a> {
    inner: &'a dyn Progress,
    total: usize,
}

impl Progress for Staged<'_> {
    fn event(&self, event: Event<'_>) {
        self.inner.event(match event {
            Event::Advanced {
                work,
                unit: Unit::Steps,
                done,
                ..
            } => Event::Advanced {
                work,
                unit: Unit::Steps,
                done,
                total: self.total as u64,
            },
            e => e,
        });
    }
}

/// Success rate over the last episodes that define one, as the metrics report it.
pub fn last_success(metrics: &Metrics) -> Option<f32> {
    metrics.episodes.iter().rev().find_map(|e| e.success_rate)
}

/// The programmed hierarchy on `run`'s scenario, specification (without one, its
/// world's) and additional-LTL switch, with the option parameters `params`.
fn programmed_with(run: &LowRun, params: OptionParams) -> HierarchyConfig {
    HierarchyConfig {
        scenario: run.scenario(),
        additional_ltl: run.additional_ltl,
        spec: run.spec.clone(),
        params,
        ..HierarchyConfig::programmed()
    }
}

/// The success rate (0–1) of the programmed hierarchy with `agent`'s actor as
/// `kind`'s policy, over `run.selection.episodes` whole episodes on validation
/// seeds, on one thread (a run is one job of a parallel reproduction).
fn validate_in_hierarchy(
    run: &LowRun,
    params: &OptionParams,
    kind: OptionKind,
    scenario: &Scenario,
    agent: &wisemove_rl::Ddpg,
) -> Result<f32, RunError> {
    let fail = |message: String| RunError::Validate {
        what: kind.to_string(),
        message,
    };
    let policy = crate::export::ddpg_low_level(agent, kind);
    let config = programmed_with(run, params.clone());
    let mut hierarchy = Hierarchy::build(&config).map_err(|e| fail(e.to_string()))?;
    hierarchy.low[kind.index()] = Some(Box::new(policy));
    let mut plan = EvalPlan::new(run.selection.episodes as u64, VALIDATION_SEED, 1);
    plan.batch = plan.episodes.clamp(1, 100);
    let report = evaluate_hierarchy(&hierarchy, scenario, &plan, &NoProgress)
        .map_err(|e| fail(e.to_string()))?;
    Ok((report.outcomes.success / 100.0) as f32)
}

/// Trains the `train low` run `run` in `dir` (resuming from its checkpoint if
/// `resume`), validating it as [`Selection`](super::Selection) says and keeping the selected policy,
/// then writes the metrics and `hierarchy.json`.
pub fn train_low(
    dir: &Path,
    run: &LowRun,
    resume: bool,
    checkpoint_every: usize,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    let kind = OptionKind::from_name(&run.option)?;
    run.check_profile()?;
    let scenario = run.scenario();
    let params = run.params.clone().unwrap_or_default();
    let spec = run.options_spec(&scenario)?;
    // the run's profile decides the reward the learner sees (and its validations)
    let library = OptionLibrary::with_spec(spec, params.clone(), run.additional_ltl)
        .map_err(|e| RunError::Env {
            kind,
            source: e.into(),
        })?
        .with_profile(run.profile);
    let env = OptionEnv::with_library(kind, scenario.clone(), library)
        .map_err(|source| RunError::Env { kind, source })?;
    let mut validation_env = OptionContinuousEnv::new(env.clone());
    let mut task = OptionContinuousEnv::new(env);
    let selection_path = dir.join(SELECTION_FILE);
    let mut record: SelectionRecord = if resume && selection_path.is_file() {
        read_json(dir, SELECTION_FILE)?
    } else {
        SelectionRecord::default()
    };
    let policy = dir.join(POLICY_FILE);
    let progress = Staged {
        inner: progress,
        total: run.steps,
    };
    // the run trained to `total` steps, resuming its checkpoint if `resume`
    let mut train_to = |total: usize, resume: bool| {
        let opts = TrainSettings {
            total_steps: total,
            seed: run.seed,
            checkpoint_dir: Some(dir.join("checkpoint")),
            checkpoint_every,
            halt_after_checkpoint_at: None,
            schedule_steps: Some(run.steps),
        };
        train_ddpg(&mut task, &run.config, &opts, resume, &progress).map_err(|source| {
            RunError::Train {
                what: format!("training {kind}"),
                source,
            }
        })
    };
    let mut resume = resume;
    let mut trained = None;
    for point in validation_points(run.steps, run.selection.validations) {
        if record.validations.iter().any(|v| v.step >= point) {
            continue;
        }
        let stage = train_to(point, resume)?;
        resume = true;
        let keep = if run.selection.validations == 0 {
            None
        } else {
            let success = if run.selection.in_hierarchy {
                validate_in_hierarchy(run, &params, kind, &scenario, &stage.agent)?
            } else {
                evaluate_ddpg(
                    &stage.agent,
                    &mut validation_env,
                    run.selection.episodes,
                    VALIDATION_SEED,
                )
                .map_err(|source| RunError::Train {
                    what: format!("validating {kind}"),
                    source,
                })?
                .success_rate
                .unwrap_or(0.0)
            };
            let v = Validation {
                step: stage.steps,
                success,
            };
            record.validations.push(v);
            Some(v)
        };
        // the later policy wins a tie: it has trained longer
        if keep.is_none_or(|v| record.kept.is_none_or(|k| v.success >= k.success)) {
            export_ddpg_policy(&stage.agent, kind, &policy)?;
            record.kept = keep;
        }
        if keep.is_some() {
            write_json(&selection_path, &record)?;
        }
        trained = Some(stage);
    }
    // a resumed run whose every point is validated: the metrics are the checkpoint's
    let trained = match trained {
        Some(t) => t,
        None => train_to(run.steps, true)?,
    };
    crate::plot::write_metrics(&trained.metrics, dir).map_err(|source| RunError::Metrics {
        dir: dir.to_path_buf(),
        source,
    })?;
    let mut config = programmed_with(run, params);
    config.profile = run.profile;
    *config.options.slot_mut(kind) = Some(OptionEntry {
        policy: PolicyRef::Learned(POLICY_FILE.into()),
    });
    let hierarchy = dir.join(HIERARCHY_FILE);
    write_json(&hierarchy, &config)?;
    Ok(RunSummary {
        steps: trained.steps,
        episodes: trained.metrics.episodes.len(),
        last_success: last_success(&trained.metrics),
        policy,
        hierarchy,
        kept: record.kept,
    })
}

/// Absolute paths for the learned entries (they were resolved against the source
/// file's folder, which may be relative to the working directory).
pub fn absolute_policies(config: &mut HierarchyConfig) -> Result<(), RunError> {
    for (what, policy) in config.policies_mut() {
        if let PolicyRef::Learned(w) = policy {
            *w = std::fs::canonicalize(&*w).map_err(|source| RunError::Canonicalize {
                what,
                path: w.clone(),
                source,
            })?;
        }
    }
    Ok(())
}

/// Trains the `train high` run `run` in `dir` over `hierarchy` (built from
/// `config`, the file `run.hierarchy`) on its scenario with the run's
/// `terminate_on`, resuming if `resume`; then writes the policy, the metrics and
/// `hierarchy.json` (the given hierarchy with the learned high level and absolute
/// policy paths).
pub fn train_high(
    dir: &Path,
    run: &HighRun,
    mut config: HierarchyConfig,
    hierarchy: Hierarchy,
    resume: bool,
    checkpoint_every: usize,
    progress: &dyn Progress,
) -> Result<RunSummary, RunError> {
    if let Some(t) = run.terminate_on {
        config.scenario.terminate_on = t;
    }
    let mut env = HighLevelEnv::new(hierarchy, config.scenario.clone())?;
    let opts = TrainSettings {
        total_steps: run.steps,
        seed: run.seed,
        checkpoint_dir: Some(dir.join("checkpoint")),
        checkpoint_every,
        halt_after_checkpoint_at: None,
        schedule_steps: None,
    };
    let trained = train_dqn(&mut env, &run.config, &opts, resume, progress).map_err(|source| {
        RunError::Train {
            what: "training the high-level policy".into(),
            source,
        }
    })?;
    let policy = dir.join(POLICY_FILE);
    export_dqn_policy(&trained.agent, &policy)?;
    crate::plot::write_metrics(&trained.metrics, dir).map_err(|source| RunError::Metrics {
        dir: dir.to_path_buf(),
        source,
    })?;
    absolute_policies(&mut config)?;
    config.high_level = HighLevelEntry {
        policy: PolicyRef::Learned(POLICY_FILE.into()),
    };
    let path = dir.join(HIERARCHY_FILE);
    write_json(&path, &config)?;
    Ok(RunSummary {
        steps: trained.steps,
        episodes: trained.metrics.episodes.len(),
        last_success: last_success(&trained.metrics),
        policy,
        hierarchy: path,
        kept: None,
    })
}
