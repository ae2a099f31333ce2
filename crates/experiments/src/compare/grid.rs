//! The grid of a comparison: what takes part ([`Entrant`], [`ScenarioSpec`],
//! [`ComparePlan`]), its checks, and the rows and groups [`grid`] builds from them.

use serde::{Deserialize, Serialize};
use wisemove_options::{
    Hierarchy, HierarchyConfig, HierarchyError, MctsParams, PlannerConfig, Planning, PolicyRef,
    ShieldConfig,
};
use wisemove_planning::planner::Overrides;
use wisemove_planning::Planner;
use wisemove_worlds::{PredictionModel, Scenario, WorldKind};

use crate::evaluate::EvalError;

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
    pub(super) policies: &'a Hierarchy,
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
    pub(super) fn of(&self, world: WorldKind) -> (&Hierarchy, &Hierarchy) {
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
