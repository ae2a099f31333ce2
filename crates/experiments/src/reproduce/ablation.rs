//! `reproduce ablation`: the per-property analysis the paper left for future work.
//! For one option, its policy is trained with all its additional properties, with
//! each one removed in turn, and with none, under the plan's profile (`verdict` by
//! default, so a property acts on the learner only through its verdict), the same
//! trial seeds for every variant (a paired comparison). Every trial is evaluated
//! with the option's whole specification monitored (the plan's, by default the
//! shipped one: [`wisemove_options::OptionLibrary::scoring`]), so each property's
//! violation rate is measured in every variant, removed or not.
//!
//! Directory: `DIR/ablation-plan.json`, one `train low` run per trial under
//! `DIR/ablation/<Option>/<variant>/trial-<t>/` (with its `evaluation.json` and
//! `episodes.jsonl`),
//! `DIR/ablation.json` and its bar chart `DIR/ablation.png`
//! ([`crate::plot::ablation_chart`]).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wisemove_options::{OptionParams, OptionsSpec, Profile};
use wisemove_rl::{Event, Progress};

use super::{
    mean_std_text, option_plan, pool, prepare_dir, protocol_low_run, table2_trial_seed,
    train_and_evaluate, wall_time_text, write_chart, Cell, ReproduceError, Resources,
};
use crate::evaluate::{FailureClass, OptionReport};
use crate::runs::{write_json, LowRun};

/// The result's file in the output directory.
pub const ABLATION_FILE: &str = "ablation.json";
/// The result's bar chart in the output directory.
pub const ABLATION_CHART: &str = "ablation.png";

/// The settings of an ablation run (`DIR/ablation-plan.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AblationPlan {
    /// The option, by name.
    pub option: String,
    /// Independently trained policies per variant. Default 3.
    pub trials: usize,
    /// Training steps per policy. Default 100,000.
    pub steps: usize,
    /// Option episodes per evaluation. Default 100.
    pub episodes: u64,
    /// Seed of the protocol (the trial seeds are Table 2's "with" seeds of it).
    pub seed: u64,
    /// The training profile of every trial. Default `verdict` (a plan file
    /// without it reads so).
    #[serde(default = "verdict")]
    pub profile: Profile,
    /// The options specification whose additional properties are ablated, and
    /// which scores every variant; the shipped one when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<OptionsSpec>,
    /// The options' constants every trial trains and is scored with; the
    /// defaults when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<OptionParams>,
}

fn verdict() -> Profile {
    Profile::Verdict
}

impl Default for AblationPlan {
    fn default() -> Self {
        AblationPlan {
            option: "KeepLane".into(),
            trials: 3,
            steps: 100_000,
            episodes: 100,
            seed: 0,
            profile: Profile::Verdict,
            spec: None,
            params: None,
        }
    }
}

/// Mean (std) over a variant's trials of a percentage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanStdPct {
    /// Mean, %.
    pub mean: f64,
    /// Population standard deviation, %.
    pub std: f64,
}

/// One variant of the ablation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AblationVariant {
    /// `all`, `without <property>` or `none`.
    pub name: String,
    /// The additional properties the variant trained with.
    pub trained_with: Vec<String>,
    /// Success over the trials.
    pub success: Cell,
    /// Per property of the shipped spec, the episodes in which it was violated.
    pub violations: BTreeMap<String, MeanStdPct>,
    /// Per failure class, the episodes that failed so, % (every class present;
    /// a results file without this field reads as none).
    #[serde(default)]
    pub failures: BTreeMap<FailureClass, MeanStdPct>,
}

/// The result of an ablation (`DIR/ablation.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ablation {
    /// The option.
    pub option: String,
    /// The variants, `all` first, `none` last.
    pub variants: Vec<AblationVariant>,
    /// Trials per variant.
    pub trials: usize,
    /// Training steps per policy.
    pub steps: usize,
    /// Option episodes per evaluation.
    pub episodes: u64,
    /// Seed of the protocol.
    pub seed: u64,
    /// Always `verdict`.
    pub profile: Profile,
    /// Wall time of this invocation \[s\].
    pub wall_seconds: f64,
}

impl Ablation {
    /// The ablation as `wisemove reproduce ablation` prints it: the settings, then
    /// per variant its success and each property's violations, mean (std), then the
    /// wall time with `trained` stages run and `cached` already done.
    pub fn text(&self, trained: u64, cached: u64) -> String {
        let mut out = vec![format!(
            "Ablation of {}'s additional LTL ({} profile): % success and % of episodes violating each \
             property (monitored in every variant), mean (std) over {} trials of {} option episodes \
             (seeds {} to {}), {} training steps each",
            self.option,
            self.profile,
            self.trials,
            self.episodes,
            self.seed,
            self.seed.wrapping_add(self.episodes.saturating_sub(1)),
            self.steps
        )];
        let props: Vec<&String> = self
            .variants
            .first()
            .map(|v| v.violations.keys().collect())
            .unwrap_or_default();
        let width = self
            .variants
            .iter()
            .map(|v| v.name.len())
            .max()
            .unwrap_or(7)
            .max(7);
        let mut header = format!("{:<width$} {:>14}", "variant", "success");
        for p in &props {
            header.push_str(&format!(" {p:>24}"));
        }
        out.push(header);
        for v in &self.variants {
            let mut line = format!(
                "{:<width$} {:>14}",
                v.name,
                mean_std_text(v.success.mean, v.success.std)
            );
            for p in &props {
                let m = v
                    .violations
                    .get(*p)
                    .map_or((f64::NAN, f64::NAN), |m| (m.mean, m.std));
                line.push_str(&format!(" {:>24}", mean_std_text(m.0, m.1)));
            }
            out.push(line);
        }
        out.push(format!(
            "episodes failing by class, %, mean (std): {}",
            FailureClass::ALL.map(FailureClass::name).join(", ")
        ));
        for v in &self.variants {
            let classes: Vec<String> = FailureClass::ALL
                .iter()
                .map(|c| {
                    v.failures
                        .get(c)
                        .map_or("-".into(), |m| mean_std_text(m.mean, m.std))
                })
                .collect();
            out.push(format!("{:<width$} {}", v.name, classes.join(", ")));
        }
        out.push(wall_time_text(self.wall_seconds, trained, cached));
        out.join("\n")
    }
}

/// Runs the ablation of `plan` in `dir`, skipping the trials already done; writes
/// [`ABLATION_FILE`] and [`ABLATION_CHART`].
pub fn run_ablation(
    dir: &Path,
    plan: &AblationPlan,
    exec: &Resources,
    progress: &dyn Progress,
) -> Result<Ablation, ReproduceError> {
    let start = Instant::now();
    let kind = option_plan(&plan.option, plan.trials, plan.steps, plan.episodes)?;
    let full = plan
        .spec
        .clone()
        .unwrap_or_else(|| OptionsSpec::standard().clone());
    let names: Vec<String> = full
        .options
        .get(kind)
        .additional
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let mut variants: Vec<(String, Vec<String>)> = vec![("all".into(), names.clone())];
    for n in &names {
        variants.push((
            format!("without {n}"),
            names.iter().filter(|m| *m != n).cloned().collect(),
        ));
    }
    variants.push(("none".into(), Vec::new()));
    let pool = pool(exec.jobs)?;
    prepare_dir(dir, "ablation", plan)?;
    let stages: Vec<(usize, usize)> = (0..variants.len())
        .flat_map(|v| (0..plan.trials).map(move |t| (v, t)))
        .collect();
    progress.event(Event::Planned {
        work: "ablation",
        parts: stages.len() as u64,
    });
    let reports: Vec<OptionReport> = pool.install(|| {
        stages
            .par_iter()
            .with_max_len(1)
            .map(|&(v, t)| {
                let (variant, kept) = &variants[v];
                let mut spec = full.clone();
                spec.options
                    .get_mut(kind)
                    .additional
                    .retain(|p| kept.contains(&p.name));
                let slug = variant.replace(' ', "-");
                let stage = format!("ablation/{kind}/{slug}/trial-{t}");
                let run = LowRun {
                    spec: Some(spec),
                    params: plan.params.clone(),
                    ..protocol_low_run(
                        kind,
                        plan.steps,
                        true,
                        table2_trial_seed(plan.seed, kind, true, t),
                        plan.profile,
                    )
                };
                train_and_evaluate(
                    &dir.join(&stage),
                    &stage,
                    &run,
                    plan.episodes,
                    plan.seed,
                    Some(&full),
                    exec,
                    progress,
                )
            })
            .collect::<Result<Vec<_>, _>>()
    })?;
    let variants = variants
        .iter()
        .enumerate()
        .map(|(v, (name, kept))| {
            let rs = &reports[v * plan.trials..(v + 1) * plan.trials];
            let violations = names
                .iter()
                .map(|n| {
                    let vals: Vec<f64> = rs
                        .iter()
                        .map(|r| r.additional_ltl_violations.get(n).copied().unwrap_or(0.0))
                        .collect();
                    let c = Cell::of(vals);
                    (
                        n.clone(),
                        MeanStdPct {
                            mean: c.mean,
                            std: c.std,
                        },
                    )
                })
                .collect();
            AblationVariant {
                name: name.clone(),
                trained_with: kept.clone(),
                success: Cell::of(rs.iter().map(|r| r.success).collect()),
                violations,
                failures: failure_shares(rs),
            }
        })
        .collect();
    let result = Ablation {
        option: kind.name().into(),
        variants,
        trials: plan.trials,
        steps: plan.steps,
        episodes: plan.episodes,
        seed: plan.seed,
        profile: plan.profile,
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    write_json(&dir.join(ABLATION_FILE), &result)?;
    write_chart(
        &dir.join(ABLATION_CHART),
        &crate::plot::ablation_chart(&result),
    )?;
    Ok(result)
}

/// Per failure class, the episodes of each of `reports` that failed so, %, as a
/// cell over them.
pub(super) fn failure_cells(reports: &[OptionReport]) -> BTreeMap<FailureClass, Cell> {
    FailureClass::ALL
        .iter()
        .map(|&c| {
            let vals = reports
                .iter()
                .map(|r| {
                    let n = r.failures.get(&c).copied().unwrap_or(0);
                    100.0 * n as f64 / r.episodes.max(1) as f64
                })
                .collect();
            (c, Cell::of(vals))
        })
        .collect()
}

/// Per failure class, the mean (std) over `reports` of the episodes that failed
/// so, %.
fn failure_shares(reports: &[OptionReport]) -> BTreeMap<FailureClass, MeanStdPct> {
    failure_cells(reports)
        .into_iter()
        .map(|(c, cell)| {
            (
                c,
                MeanStdPct {
                    mean: cell.mean,
                    std: cell.std,
                },
            )
        })
        .collect()
}
