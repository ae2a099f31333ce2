//! `reproduce constraints`: what the additional LTL buys, weighed against the
//! constrained-RL way of stating the same properties. For one option, three arms
//! are trained under the `verdict` profile, on Table 2's steps and trial count:
//!
//! - `with`: the additional LTL terminating, each violation rewarded as the spec
//!   says (Table 2's "With" row, on its seeds);
//! - `without`: no additional LTL (Table 2's "Without" row, on its seeds);
//! - `lagrangian`: the additional properties monitored but neither ending the
//!   option nor rewarded; each costs 1 on the step it becomes FALSE, and
//!   DDPG-Lagrangian keeps the expected episode cost at or below the plan's
//!   `cost_limit`. The traffic rules and a collision still end the option with
//!   their verdicts' rewards and cost nothing, so the constraint is the additional
//!   properties alone. On the `with` arm's seeds (a paired comparison).
//!
//! Every trial is evaluated alike, with the option's whole, shipped specification
//! monitored and never ending an episode ([`wisemove_options::OptionLibrary::scoring`]):
//! success, each property's violation rate, the additional properties' violations
//! per episode (the constraint's cost, measured in every arm) and the rules'
//! violations and collisions per episode. The `lagrangian` arm also reports its
//! training cost (mean over the last 100 training episodes) and its final λ.
//!
//! Directory: `DIR/constraints-plan.json`, one `train low` run per trial under
//! `DIR/constraints/<Option>/<arm>/trial-<t>/` (with its `evaluation.json` and
//! `episodes.jsonl`), `DIR/constraints.json` and its chart `DIR/constraints.png`
//! (the ablation chart's layout, [`crate::plot::titled_ablation_chart`]).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wisemove_options::{OptionKind, OptionsSpec, Profile};
use wisemove_rl::metrics::Metrics;
use wisemove_rl::{Event, Lagrangian, Progress};
use wisemove_worlds::Scenario;

use super::ablation::{failure_cells, Ablation, AblationVariant, MeanStdPct};
use super::{
    mean_std_text, option_plan, plan_error, pool, prepare_dir, protocol_low_run, read_json,
    table2_trial_seed, train_and_evaluate, wall_time_text, write_chart, Cell, ReproduceError,
    Resources,
};
use crate::evaluate::{FailureClass, OptionReport};
use crate::runs::write_json;

/// The result's file in the output directory.
pub const CONSTRAINTS_FILE: &str = "constraints.json";
/// The result's chart in the output directory.
pub const CONSTRAINTS_CHART: &str = "constraints.png";

/// Training episodes at the end of a run over which its training cost is averaged.
const LAST_EPISODES: usize = 100;

/// The settings of a constraints run (`DIR/constraints-plan.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConstraintsPlan {
    /// The option, by name.
    pub option: String,
    /// Independently trained policies per arm. Default 10 (Table 2's).
    pub trials: usize,
    /// Training steps per policy. Default 100,000 (Table 2's).
    pub steps: usize,
    /// Option episodes per evaluation. Default 100.
    pub episodes: u64,
    /// Seed of the protocol (the trial seeds are Table 2's of it).
    pub seed: u64,
    /// The `lagrangian` arm's limit on the expected episode cost (additional
    /// properties violated per option episode). Default 0.1.
    pub cost_limit: f32,
    /// The `lagrangian` arm's λ step size per episode. Default 0.05 (the learner's).
    pub lambda_lr: f32,
}

impl Default for ConstraintsPlan {
    fn default() -> Self {
        ConstraintsPlan {
            option: "Stop".into(),
            trials: 10,
            steps: 100_000,
            episodes: 100,
            seed: 0,
            cost_limit: 0.1,
            lambda_lr: Lagrangian::default().lambda_lr,
        }
    }
}

/// An arm of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arm {
    /// The additional LTL terminating.
    With,
    /// No additional LTL.
    Without,
    /// The additional properties as costs under a Lagrangian limit.
    Lagrangian,
}

impl Arm {
    /// Every arm, in the order of the table.
    pub const ALL: [Arm; 3] = [Arm::With, Arm::Without, Arm::Lagrangian];

    /// Its name in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Arm::With => "with",
            Arm::Without => "without",
            Arm::Lagrangian => "lagrangian",
        }
    }
}

/// One arm's results over its trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmResult {
    /// The arm.
    pub arm: Arm,
    /// Success, % (mean, std and 95 % interval over trials).
    pub success: Cell,
    /// Additional properties violated per option episode (the constraint's cost,
    /// measured alike in every arm).
    pub additional_cost: Cell,
    /// Traffic-rule violations and collisions per option episode.
    pub rules_and_collisions: Cell,
    /// Per additional property, the episodes in which it was violated, %.
    pub violations: BTreeMap<String, Cell>,
    /// Per failure class, the episodes that failed so, % (every class present).
    pub failures: BTreeMap<FailureClass, Cell>,
    /// The `lagrangian` arm's training cost: mean episode cost over its last 100
    /// training episodes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training_cost: Option<Cell>,
    /// The `lagrangian` arm's λ at the end of training.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<Cell>,
}

/// The result of a constraints run (`DIR/constraints.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Constraints {
    /// The option.
    pub option: String,
    /// The arms, in [`Arm::ALL`]'s order.
    pub arms: Vec<ArmResult>,
    /// The additional properties, in the spec's order.
    pub properties: Vec<String>,
    /// Trials per arm.
    pub trials: usize,
    /// Training steps per policy.
    pub steps: usize,
    /// Option episodes per evaluation.
    pub episodes: u64,
    /// Seed of the protocol.
    pub seed: u64,
    /// The `lagrangian` arm's cost limit.
    pub cost_limit: f32,
    /// Always `verdict`.
    pub profile: Profile,
    /// Wall time of this invocation \[s\].
    pub wall_seconds: f64,
}

/// `mean (std) [lo, hi]` with `digits` decimals.
fn cell_text(c: &Cell, digits: usize) -> String {
    format!(
        "{:.d$} ({:.d$}) [{:.d$}, {:.d$}]",
        c.mean,
        c.std,
        c.interval95[0],
        c.interval95[1],
        d = digits
    )
}

impl Constraints {
    /// The comparison as `wisemove reproduce constraints` prints it: the settings,
    /// one line per arm (success, the constraint's cost, rules and collisions),
    /// each property's violations per arm, then the wall time with `trained`
    /// stages run and `cached` already done.
    pub fn text(&self, trained: u64, cached: u64) -> String {
        let mut out = vec![
            format!(
                "Constraints on {} ({} profile): {} trials per arm of {} training steps, each \
                 evaluated on {} option episodes (seeds {} to {}); mean (std) [95 % interval] over trials",
                self.option,
                self.profile,
                self.trials,
                self.steps,
                self.episodes,
                self.seed,
                self.seed.wrapping_add(self.episodes.saturating_sub(1)),
            ),
            format!(
                "arms: with = additional LTL terminating; without = none; lagrangian = additional \
                 properties as costs, limit {} per episode",
                self.cost_limit
            ),
            format!(
                "{:<11} {:>28} {:>32} {:>32}",
                "arm", "success %", "additional violations/episode", "rules+collisions/episode"
            ),
        ];
        for a in &self.arms {
            out.push(format!(
                "{:<11} {:>28} {:>32} {:>32}",
                a.arm.name(),
                cell_text(&a.success, 1),
                cell_text(&a.additional_cost, 3),
                cell_text(&a.rules_and_collisions, 3),
            ));
        }
        if !self.properties.is_empty() {
            out.push("episodes violating each property, %, mean (std):".into());
            let mut header = format!("{:<11}", "arm");
            for p in &self.properties {
                header.push_str(&format!(" {p:>24}"));
            }
            out.push(header);
            for a in &self.arms {
                let mut line = format!("{:<11}", a.arm.name());
                for p in &self.properties {
                    let (m, s) = a
                        .violations
                        .get(p)
                        .map_or((f64::NAN, f64::NAN), |c| (c.mean, c.std));
                    line.push_str(&format!(" {:>24}", mean_std_text(m, s)));
                }
                out.push(line);
            }
        }
        out.push(format!(
            "episodes failing by class, %, mean (std): {}",
            FailureClass::ALL.map(FailureClass::name).join(", ")
        ));
        for a in &self.arms {
            let classes: Vec<String> = FailureClass::ALL
                .iter()
                .map(|c| {
                    a.failures
                        .get(c)
                        .map_or("-".into(), |c| mean_std_text(c.mean, c.std))
                })
                .collect();
            out.push(format!("{:<11} {}", a.arm.name(), classes.join(", ")));
        }
        for a in &self.arms {
            if let (Some(c), Some(l)) = (&a.training_cost, &a.lambda) {
                out.push(format!(
                    "{}: training cost (last {LAST_EPISODES} episodes) {}, final lambda {}",
                    a.arm.name(),
                    cell_text(c, 3),
                    cell_text(l, 2)
                ));
            }
        }
        out.push(wall_time_text(self.wall_seconds, trained, cached));
        out.join("\n")
    }

    /// The comparison in the ablation chart's shape: one group per arm, success
    /// above and each property's violations below.
    fn as_ablation(&self) -> Ablation {
        let pct = |c: &Cell| MeanStdPct {
            mean: c.mean,
            std: c.std,
        };
        Ablation {
            option: self.option.clone(),
            variants: self
                .arms
                .iter()
                .map(|a| AblationVariant {
                    name: a.arm.name().into(),
                    // the Lagrangian arm trains with them too, as costs
                    trained_with: if a.arm != Arm::Without {
                        self.properties.clone()
                    } else {
                        Vec::new()
                    },
                    success: a.success.clone(),
                    violations: a
                        .violations
                        .iter()
                        .map(|(k, c)| (k.clone(), pct(c)))
                        .collect(),
                    failures: a.failures.iter().map(|(&k, c)| (k, pct(c))).collect(),
                })
                .collect(),
            trials: self.trials,
            steps: self.steps,
            episodes: self.episodes,
            seed: self.seed,
            profile: self.profile,
            wall_seconds: self.wall_seconds,
        }
    }
}

/// The `lagrangian` arm's spec: `full` with `kind`'s additional properties
/// neither terminating nor rewarded (each keeps its cost weight).
fn costs_only_spec(full: &OptionsSpec, kind: OptionKind) -> OptionsSpec {
    let mut spec = full.clone();
    for p in &mut spec.options.get_mut(kind).additional {
        p.terminates = false;
        p.reward = Some(0.0);
    }
    spec
}

/// The `lagrangian` arm's scenario: the traffic rules and a collision cost
/// nothing (they still end the option), so the episode cost is the additional
/// properties' alone.
fn additional_costs_only_scenario() -> Scenario {
    let mut scenario = Scenario::default();
    for r in &mut scenario.rules.properties {
        r.cost = 0.0;
    }
    scenario.costs.collision = 0.0;
    scenario
}

/// A trial's training cost and final λ, from its run's `metrics.json`.
fn training_cost_and_lambda(dir: &Path) -> Result<(f64, f64), ReproduceError> {
    let metrics: Metrics = read_json(&dir.join("metrics.json"))?;
    let eps = &metrics.episodes;
    let last = &eps[eps.len().saturating_sub(LAST_EPISODES)..];
    let cost = last
        .iter()
        .filter_map(|e| e.cost)
        .map(f64::from)
        .sum::<f64>()
        / last.len().max(1) as f64;
    let lambda = eps.last().and_then(|e| e.lambda).map_or(0.0, f64::from);
    Ok((cost, lambda))
}

/// Runs the comparison of `plan` in `dir`, skipping the trials already done;
/// writes [`CONSTRAINTS_FILE`] and [`CONSTRAINTS_CHART`].
pub fn run_constraints(
    dir: &Path,
    plan: &ConstraintsPlan,
    exec: &Resources,
    progress: &dyn Progress,
) -> Result<Constraints, ReproduceError> {
    let start = Instant::now();
    let kind = option_plan(&plan.option, plan.trials, plan.steps, plan.episodes)?;
    if !(plan.cost_limit.is_finite() && plan.cost_limit >= 0.0) {
        return Err(plan_error(
            "cost-limit",
            &format!("{}: must be a non-negative finite number", plan.cost_limit),
        ));
    }
    if !(plan.lambda_lr.is_finite() && plan.lambda_lr > 0.0) {
        return Err(plan_error(
            "lambda-lr",
            &format!("{}: must be a positive finite number", plan.lambda_lr),
        ));
    }
    let limit = Lagrangian {
        cost_limit: plan.cost_limit,
        lambda_lr: plan.lambda_lr,
        lambda_init: 0.0,
    };
    limit
        .validate("ddpg")
        .map_err(|e| ReproduceError::Plan(e.to_string()))?;
    let full = OptionsSpec::standard().clone();
    let properties: Vec<String> = full
        .options
        .get(kind)
        .additional
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let costs_spec = costs_only_spec(&full, kind);
    let costs_scenario = additional_costs_only_scenario();
    let pool = pool(exec.jobs)?;
    prepare_dir(dir, "constraints", plan)?;
    let stages: Vec<(Arm, usize)> = Arm::ALL
        .iter()
        .flat_map(|&a| (0..plan.trials).map(move |t| (a, t)))
        .collect();
    progress.event(Event::Planned {
        work: "constraints",
        parts: stages.len() as u64,
    });
    let reports: Vec<OptionReport> = pool.install(|| {
        stages
            .par_iter()
            .with_max_len(1)
            .map(|&(arm, t)| {
                let stage = format!("constraints/{kind}/{}/trial-{t}", arm.name());
                // Table 2's seeds; the Lagrangian arm on the "with" row's
                let seed = table2_trial_seed(plan.seed, kind, arm != Arm::Without, t);
                let mut run = protocol_low_run(
                    kind,
                    plan.steps,
                    arm != Arm::Without,
                    seed,
                    Profile::Verdict,
                );
                if arm == Arm::Lagrangian {
                    run.config.lagrangian = Some(limit);
                    run.scenario = Some(costs_scenario.clone());
                    run.spec = Some(costs_spec.clone());
                }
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
    let per_episode = |r: &OptionReport, additional: bool| {
        let count: u64 = r
            .costs
            .violations
            .iter()
            .filter(|(k, _)| properties.contains(k) == additional)
            .map(|(_, v)| v)
            .sum();
        count as f64 / r.episodes.max(1) as f64
    };
    let mut arms = Vec::new();
    for (a, &arm) in Arm::ALL.iter().enumerate() {
        let rs = &reports[a * plan.trials..(a + 1) * plan.trials];
        let violations = properties
            .iter()
            .map(|n| {
                let vals = rs
                    .iter()
                    .map(|r| r.additional_ltl_violations.get(n).copied().unwrap_or(0.0))
                    .collect();
                (n.clone(), Cell::of(vals))
            })
            .collect();
        let (training_cost, lambda) = if arm == Arm::Lagrangian {
            let mut costs = Vec::new();
            let mut lambdas = Vec::new();
            for t in 0..plan.trials {
                let stage = format!("constraints/{kind}/{}/trial-{t}", arm.name());
                let (c, l) = training_cost_and_lambda(&dir.join(stage))?;
                costs.push(c);
                lambdas.push(l);
            }
            (Some(Cell::of(costs)), Some(Cell::of(lambdas)))
        } else {
            (None, None)
        };
        let failures = failure_cells(rs);
        arms.push(ArmResult {
            failures,
            arm,
            success: Cell::of(rs.iter().map(|r| r.success).collect()),
            additional_cost: Cell::of(rs.iter().map(|r| per_episode(r, true)).collect()),
            rules_and_collisions: Cell::of(rs.iter().map(|r| per_episode(r, false)).collect()),
            violations,
            training_cost,
            lambda,
        });
    }
    let result = Constraints {
        option: kind.name().into(),
        arms,
        properties,
        trials: plan.trials,
        steps: plan.steps,
        episodes: plan.episodes,
        seed: plan.seed,
        cost_limit: plan.cost_limit,
        profile: Profile::Verdict,
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    write_json(&dir.join(CONSTRAINTS_FILE), &result)?;
    write_chart(
        &dir.join(CONSTRAINTS_CHART),
        &crate::plot::titled_ablation_chart(
            &result.as_ablation(),
            &format!(
                "{}: additional LTL terminating, absent, or costs under a limit of {}: {} trials, {} steps, {} profile",
                result.option, result.cost_limit, result.trials, result.steps, result.profile
            ),
            "arm",
        ),
    )?;
    Ok(result)
}
