//! The decider a hierarchy file's planning asks for: [`Planner`], the high-level
//! policy or [`Mcts`] choosing, with the [`OptionShield`] over the choice when it is
//! on.

use wisemove_options::hierarchy::Decide;
use wisemove_options::{
    Hierarchy, HierarchyError, NotAvailable, OptionKind, OptionMask, PlannerConfig, Planning,
    ShieldConfig,
};
use wisemove_worlds::trace::{Decision, ShieldRecord};
use wisemove_worlds::{Action, PredictionModel, World};

use crate::mcts::{Mcts, MctsError};
use crate::shield::{OptionShield, ShieldError};

/// An unusable planner or shield parameter; it names the block and the field.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    /// A `planner` field.
    #[error(transparent)]
    Mcts(#[from] MctsError),
    /// A `shield` field.
    #[error(transparent)]
    Shield(#[from] ShieldError),
}

/// Who chooses each option of an episode: the hierarchy's high-level policy or
/// Monte Carlo tree search, among the options the shield (when on) leaves.
///
/// With a shield, the decider sees only the allowed options; a decision the shield
/// changed anything about is recorded with its [`wisemove_worlds::trace::ShieldRecord`].
/// Cloning gives an independent planner (each evaluation thread has its own).
#[derive(Clone, Debug, Default)]
pub struct Planner {
    mcts: Option<Mcts>,
    shield: Option<OptionShield>,
}

impl Planner {
    /// The planner of `planning` for a hierarchy with the `options`; every
    /// parameter is checked first.
    pub fn new(planning: &Planning, options: OptionMask) -> Result<Planner, PlanError> {
        let mcts = match &planning.planner {
            PlannerConfig::None => None,
            PlannerConfig::Mcts(params) => Some(Mcts::new(params.clone())?),
        };
        let shield = match &planning.shield {
            ShieldConfig::None => None,
            ShieldConfig::Option(params) => Some(OptionShield::new(params.clone(), options)?),
        };
        Ok(Planner { mcts, shield })
    }

    /// Every check [`Planner::new`] makes of `planning` for a hierarchy with the
    /// `options`, without building the planner (each evaluation thread builds its
    /// own).
    pub fn check(planning: &Planning, options: OptionMask) -> Result<(), PlanError> {
        if let PlannerConfig::Mcts(params) = &planning.planner {
            Mcts::check_settings(params)?;
        }
        if let ShieldConfig::Option(params) = &planning.shield {
            OptionShield::check_settings(params, options)?;
        }
        Ok(())
    }

    /// The planner that only shields: whoever decides chooses among the options
    /// `shield` allows, and each option's actions pass its action check. (The
    /// default planner neither searches nor shields.)
    pub fn shielding(shield: OptionShield) -> Planner {
        Planner {
            mcts: None,
            shield: Some(shield),
        }
    }

    /// The options of `available` the shield allows on `world` (all of them
    /// without a shield), with the shield's record of the check.
    pub fn allowed(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionMask, Option<ShieldRecord>), HierarchyError> {
        match &mut self.shield {
            Some(shield) => {
                let check = shield.check(hierarchy, world, available)?;
                Ok((check.allowed, check.record()))
            }
            None => Ok((available, None)),
        }
    }

    /// Whether it searches (MCTS): its decisions record root visit counts.
    pub fn searches(&self) -> bool {
        self.mcts.is_some()
    }

    /// Whether a shield is on.
    pub fn shielded(&self) -> bool {
        self.shield.is_some()
    }
}

impl Decide for Planner {
    fn start_episode(&mut self, seed: u64) {
        if let Some(m) = &mut self.mcts {
            m.seed(seed);
        }
        if let Some(s) = &mut self.shield {
            s.seed(seed);
        }
    }

    fn guard_action(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        kind: OptionKind,
        action: Action,
    ) -> Result<(Action, bool), HierarchyError> {
        match &mut self.shield {
            Some(shield) => shield.guard_action(hierarchy, world, kind, action),
            None => Ok((action, false)),
        }
    }

    fn decide(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<(OptionKind, Option<Decision>), HierarchyError> {
        let (allowed, record) = self.allowed(hierarchy, world, available)?;
        let (kind, decision) = match &mut self.mcts {
            Some(mcts) => {
                let r = mcts.search(hierarchy, world, allowed)?;
                (r.chosen, Some(r.decision()))
            }
            None => {
                let kind = hierarchy
                    .high
                    .choose(world, allowed, world.observation().as_slice());
                (kind, None)
            }
        };
        if !allowed.contains(kind) {
            return Err(NotAvailable(kind).into());
        }
        let decision = match record {
            Some(shield) => {
                let mut d = decision.unwrap_or_else(|| Decision {
                    chosen: kind.name().to_string(),
                    visits: Default::default(),
                    model: None,
                    shield: None,
                });
                d.shield = Some(shield);
                Some(d)
            }
            None => decision,
        };
        Ok((kind, decision))
    }
}

/// Overrides of a hierarchy file's planning, as a command line (`--mcts-*`,
/// `--shield`/`--no-shield`) or Python keyword arguments give them. The one
/// definition of how they combine with the file: `iterations` on a file without
/// MCTS starts from the default MCTS; `depth` or `exploration` alone need an MCTS
/// planner in the file; `shield` is a [`ShieldOverride`] (on: the file's shield,
/// or the default option shield if it has none; off; or a block of its own);
/// `model` sets the prediction model of the MCTS planner and of the shield, where
/// each is on (a `believed_scenario` of the file is kept for a rebuilding model and
/// dropped for `oracle`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// MCTS simulations per decision (0: no search).
    pub iterations: Option<u32>,
    /// MCTS options per simulated path.
    pub depth: Option<u32>,
    /// MCTS PUCT exploration constant.
    pub exploration: Option<f64>,
    /// The shield on, off or replaced.
    pub shield: Option<ShieldOverride>,
    /// The prediction model of the planner and the shield.
    pub model: Option<PredictionModel>,
}

/// How [`Overrides`] sets the shield.
#[derive(Clone, Debug, PartialEq)]
pub enum ShieldOverride {
    /// The file's shield, or the default option shield if it has none
    /// (`--shield`, `shield=True`).
    On,
    /// No shield (`--no-shield`, `shield=False`).
    Off,
    /// This shield instead of the file's (Python's `shield={...}`).
    Block(ShieldConfig),
}

/// Which override an [`OverrideError`] blames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Override {
    /// [`Overrides::iterations`].
    Iterations,
    /// [`Overrides::depth`].
    Depth,
    /// [`Overrides::exploration`].
    Exploration,
}

/// Overrides that do not fit the file, or a value out of range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OverrideError {
    /// An override's own value is out of range (the adapter names its flag or
    /// keyword).
    #[error("{message}")]
    Value {
        /// The override.
        which: Override,
        /// What is wrong.
        message: String,
    },
    /// `depth` or `exploration` without MCTS in the file or `iterations`.
    #[error("the hierarchy has no MCTS planner; give the MCTS iterations too")]
    NoMcts,
    /// The file's own planning is unusable.
    #[error(transparent)]
    File(#[from] PlanError),
}

impl Overrides {
    /// Whether any override is given.
    pub fn is_set(&self) -> bool {
        *self != Overrides::default()
    }

    /// The file's planning with these overrides, checked against a hierarchy with
    /// the `options` (see the type's docs).
    pub fn apply(&self, file: &Planning, options: OptionMask) -> Result<Planning, OverrideError> {
        let mut planner = match (&file.planner, self.iterations) {
            (PlannerConfig::Mcts(_), _) => file.planner.clone(),
            (PlannerConfig::None, Some(_)) => PlannerConfig::default_mcts(),
            (PlannerConfig::None, None) => {
                if self.depth.is_some() || self.exploration.is_some() {
                    return Err(OverrideError::NoMcts);
                }
                PlannerConfig::None
            }
        };
        if let PlannerConfig::Mcts(m) = &mut planner {
            m.iterations = self.iterations.unwrap_or(m.iterations);
            m.max_depth = self.depth.unwrap_or(m.max_depth);
            m.exploration = self.exploration.unwrap_or(m.exploration);
        }
        let mut shield = match (&self.shield, &file.shield) {
            (None, s) => s.clone(),
            (Some(ShieldOverride::Off), _) => ShieldConfig::None,
            (Some(ShieldOverride::On), ShieldConfig::None) => ShieldConfig::default_option(),
            (Some(ShieldOverride::On), s) => s.clone(),
            (Some(ShieldOverride::Block(block)), _) => block.clone(),
        };
        if let Some(model) = self.model {
            if let PlannerConfig::Mcts(m) = &mut planner {
                m.model = model;
                if !model.rebuilds() {
                    m.believed_scenario = None;
                }
            }
            if let ShieldConfig::Option(o) = &mut shield {
                o.model = model;
                if !model.rebuilds() {
                    o.believed_scenario = None;
                }
            }
        }
        let planning = Planning { planner, shield };
        match Planner::check(&planning, options) {
            Ok(()) => Ok(planning),
            Err(PlanError::Mcts(e)) => {
                let which = match e.field {
                    "iterations" if self.iterations.is_some() => Some(Override::Iterations),
                    "max_depth" if self.depth.is_some() => Some(Override::Depth),
                    "exploration" if self.exploration.is_some() => Some(Override::Exploration),
                    _ => None,
                };
                Err(match which {
                    Some(which) => OverrideError::Value {
                        which,
                        message: e.message,
                    },
                    None => PlanError::Mcts(e).into(),
                })
            }
            Err(e) => Err(e.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wisemove_options::{MctsParams, OptionShieldParams};

    #[test]
    fn overrides_combine_with_the_file_and_blame_what_they_set() {
        let none = Planning::default();
        let all = OptionMask::ALL;
        let p = Overrides::default().apply(&none, all).unwrap();
        assert_eq!(p, none);
        let p = Overrides {
            iterations: Some(7),
            shield: Some(ShieldOverride::On),
            ..Overrides::default()
        }
        .apply(&none, all)
        .unwrap();
        assert!(
            matches!(&p.planner, PlannerConfig::Mcts(m) if m.iterations == 7 && m.max_depth == 5)
        );
        assert_eq!(p.shield, ShieldConfig::default_option());
        let off = Overrides {
            shield: Some(ShieldOverride::Off),
            ..Overrides::default()
        }
        .apply(&p, all)
        .unwrap();
        assert_eq!(off.shield, ShieldConfig::None);
        assert!(off.planner == p.planner);
        let e = Overrides {
            depth: Some(3),
            ..Overrides::default()
        }
        .apply(&none, all)
        .unwrap_err();
        assert_eq!(e, OverrideError::NoMcts);
        let e = Overrides {
            iterations: Some(3),
            depth: Some(0),
            ..Overrides::default()
        }
        .apply(&none, all)
        .unwrap_err();
        assert!(
            matches!(
                e,
                OverrideError::Value {
                    which: Override::Depth,
                    ..
                }
            ),
            "{e:?}"
        );
        // a bad value from the file is the file's error
        let bad_file = Planning {
            planner: PlannerConfig::Mcts(MctsParams {
                gamma: 2.0,
                ..MctsParams::default()
            }),
            shield: ShieldConfig::None,
        };
        let e = Overrides::default().apply(&bad_file, all).unwrap_err();
        assert!(e.to_string().starts_with("planner.gamma"), "{e}");
        // the shield's fallback must be an option of the hierarchy
        let stopless = all.without(OptionKind::Stop);
        let e = Overrides {
            shield: Some(ShieldOverride::On),
            ..Overrides::default()
        }
        .apply(&none, stopless)
        .unwrap_err();
        assert!(
            e.to_string().starts_with("shield.fallback: Stop is not"),
            "{e}"
        );
        let wait = Planning {
            planner: PlannerConfig::None,
            shield: ShieldConfig::Option(OptionShieldParams {
                fallback: OptionKind::Wait,
                ..OptionShieldParams::default()
            }),
        };
        assert!(Overrides::default().apply(&wait, stopless).is_ok());
    }
}
